"""Type stubs of the pumaga._native extension module (Rust, built by maturin).

Units: SI and radians. Array arguments accept anything numpy.asarray turns into floats.
"""

import os
from typing import (
    Any,
    Callable,
    Dict,
    List,
    Mapping,
    Optional,
    Sequence,
    Tuple,
    TypedDict,
    Union,
    final,
)

import numpy as np
import numpy.typing as npt

__all__ = [
    "PlanningError",
    "PlanningProblem",
    "Result",
    "Robot",
    "Scenario",
    "Scene",
    "ValidityChecker",
    "load_result",
    "load_scenario",
    "mbm_problems",
    "plan",
    "time_optimal",
    "_test_panic",
    "_unpickle",
    "__version__",
]

__version__: str

_ArrayLike = npt.ArrayLike
_FloatArray = npt.NDArray[np.float64]
_PathLike = Union[str, "os.PathLike[str]"]

class PlanningError(Exception):
    """A planner found no valid plan (no collision-free path, limits not met, ...).

    ``err.result`` holds the unsolved :class:`Result` when the planner returned one."""

    result: "Result"

class _Closest(TypedDict):
    distance: float
    segment: Optional[int]
    segment_points: Optional[Tuple[str, str]]
    obstacle: Optional[int]
    on_robot: Optional[_FloatArray]
    on_obstacle: Optional[_FloatArray]

class _MotionCheck(TypedDict):
    free: bool
    steps: int
    min_clearance: float
    blocked_at: Optional[float]
    step_limit: bool

class _Limits(TypedDict):
    velocity: Optional[_FloatArray]
    acceleration: Optional[_FloatArray]
    jerk: Optional[_FloatArray]
    torque: Optional[_FloatArray]
    power: Optional[_FloatArray]
    energy: Optional[float]
    clearance: Optional[float]

@final
class Robot:
    """A robot model (immutable). Units: SI and radians."""

    @staticmethod
    def puma560() -> "Robot":
        """The Puma 560 of the thesis' Appendix A (Tables A.1–A.4), capsule radius 0.05 m."""
    @staticmethod
    def from_urdf(
        path: _PathLike,
        base_link: Optional[str] = None,
        tip_link: Optional[str] = None,
        skip_meshes: bool = False,
        srdf: Optional[_PathLike] = None,
        self_collision: bool = True,
    ) -> "Robot":
        """Imports the serial chain base_link → tip_link of a URDF file. Self-collision
        pairs: ``srdf``'s (a MoveIt SRDF whose disable_collisions decide), else the default
        pairs (links neither equal nor adjacent, apart at the zero configuration);
        ``self_collision=False``: none. A UserWarning when the robot has none unasked."""
    @staticmethod
    def from_file(path: _PathLike) -> "Robot":
        """Loads a pumaga robot file (TOML or JSON)."""
    def save(self, path: _PathLike) -> None:
        """Saves the model as a pumaga robot file (.toml or .json)."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int:
        """Number of joints."""
    @property
    def joint_limits(self) -> _FloatArray:
        """(dof, 2) array of (min, max) joint positions."""
    @property
    def limits(self) -> _Limits:
        """Velocity, acceleration, jerk, torque, power limits of the model (None if absent)."""
    @property
    def joint_names(self) -> List[str]:
        """Joint names in order (the URDF's; joint1 … for the built-in Puma)."""
    @property
    def joint_kinds(self) -> List[str]:
        """"revolute" or "prismatic" per joint."""
    @property
    def point_names(self) -> List[str]:
        """Names of the named points (Puma: g1..g4, l1..l4)."""
    @property
    def significant_points(self) -> List[str]:
        """Points whose motion the path length d_s sums (eq. 3.6); the last is the tool point."""
    @property
    def segments(self) -> List[Tuple[str, str, float]]:
        """Collision capsules: (point a, point b, radius)."""
    @property
    def gravity(self) -> _FloatArray:
        """World gravity acceleration (3,), m/s²."""
    @property
    def has_closed_form_ik(self) -> bool:
        """True when ik() uses the Puma closed form."""
    def fk(self, q: _ArrayLike) -> _FloatArray:
        """Tool pose (4, 4) at q (dof,); poses (N, 4, 4) for a batch q (N, dof)."""
    def frames(self, q: _ArrayLike) -> _FloatArray:
        """World frames of base and links, (dof + 1, 4, 4)."""
    def points(self, q: _ArrayLike) -> Dict[str, _FloatArray]:
        """World positions (3,) of the named points."""
    def jacobian(self, q: _ArrayLike, point: str = "tool") -> _FloatArray:
        """(3, dof) Jacobian of a named point, or (6, dof) geometric tool Jacobian for "tool"."""
    def ik(
        self, pose: _ArrayLike, q_ref: Optional[_ArrayLike] = None
    ) -> Union[_FloatArray, List[_FloatArray]]:
        """IK solutions (k, dof) within the limits, nearest to q_ref first; ValueError if none.
        For poses (N, 4, 4): a list of N such arrays (q_ref (dof,) or (N, dof))."""
    def rnea(
        self,
        q: _ArrayLike,
        qd: _ArrayLike,
        qdd: _ArrayLike,
        gravity: Union[bool, _ArrayLike, None] = None,
    ) -> _FloatArray:
        """Inverse dynamics τ = M q̈ + C q̇ + g, (dof,); (N, dof) for batches q, qd, qdd
        (N, dof). gravity: None/True = the model's, False = none, or a world acceleration
        (3,)."""
    def mass_matrix(self, q: _ArrayLike) -> _FloatArray:
        """Joint-space mass matrix (dof, dof)."""
    def gravity_torques(self, q: _ArrayLike) -> _FloatArray:
        """Gravity torques g(q), (dof,)."""
    def kinetic_energy(self, q: _ArrayLike, qd: _ArrayLike) -> float: ...
    def potential_energy(self, q: _ArrayLike) -> float: ...
    def self_clearance(self, q: _ArrayLike) -> float:
        """Smallest clearance among the model's self-collision pairs, m."""
    def within_limits(self, q: _ArrayLike) -> bool: ...

@final
class Scene:
    """Obstacles. Indices follow spheres, capsules, plates, boxes, meshes, convex hulls,
    cylinders (flat end caps: {"a", "b", "radius"})."""

    def __new__(
        cls,
        spheres: Union[_ArrayLike, Sequence[Mapping[str, Any]], None] = None,
        capsules: Union[_ArrayLike, Sequence[Mapping[str, Any]], None] = None,
        plates: Optional[Sequence[Mapping[str, Any]]] = None,
        boxes: Optional[Sequence[Mapping[str, Any]]] = None,
        meshes: Optional[Sequence[Mapping[str, Any]]] = None,
        convex_hulls: Optional[Sequence[Mapping[str, Any]]] = None,
        cylinders: Optional[Sequence[Mapping[str, Any]]] = None,
    ) -> "Scene": ...
    @property
    def obstacles(self) -> List[Dict[str, Any]]:
        """Obstacles as dicts with a "type" key."""
    def clearance(self, robot: Robot, q: _ArrayLike) -> Union[float, _FloatArray]:
        """Smallest robot–obstacle clearance at q, m (inf for an empty scene); an array (N,)
        for a batch q (N, dof)."""
    def closest(self, robot: Robot, q: _ArrayLike) -> _Closest: ...
    def motion_is_free(
        self,
        robot: Robot,
        qa: _ArrayLike,
        qb: _ArrayLike,
        tolerance: float = 1e-6,
        self_collision: bool = True,
    ) -> bool:
        """Conservative check of the joint-linear motion qa → qb."""
    def check_motion(
        self,
        robot: Robot,
        qa: _ArrayLike,
        qb: _ArrayLike,
        tolerance: float = 1e-6,
        self_collision: bool = True,
    ) -> _MotionCheck: ...
    def __len__(self) -> int: ...

@final
class PlanningProblem:
    """A validated planning problem: robot + scene + start + goal + limits."""

    def __new__(
        cls,
        robot: Robot,
        start: _ArrayLike,
        goal: _ArrayLike,
        scene: Optional[Scene] = None,
        limits: Optional[Mapping[str, Any]] = None,
        self_collision: bool = True,
    ) -> "PlanningProblem": ...
    @property
    def robot(self) -> Robot: ...
    @property
    def scene(self) -> Scene: ...
    @property
    def start(self) -> _FloatArray: ...
    @property
    def goal(self) -> _FloatArray: ...
    @property
    def limits(self) -> _Limits: ...
    @property
    def self_collision(self) -> bool: ...
    def check_configuration(self, q: _ArrayLike) -> None:
        """ValueError naming `q` unless q is within the limits and collision-free."""
    def validity_checker(self) -> "ValidityChecker":
        """The boolean checks the planners search with (configurations, joint-linear motions)."""

@final
class ValidityChecker:
    """Boolean validity checks of a problem's robot in its scene, as the planners search:
    made by `PlanningProblem.validity_checker()`."""

    def is_valid(self, q: _ArrayLike) -> bool:
        """Within the joint limits and clear of obstacles and self-collision pairs by > margin."""
    def motion_is_valid(self, qa: _ArrayLike, qb: _ArrayLike) -> bool:
        """Every configuration of the joint-linear motion valid (certified, conservative)."""
    @property
    def margin(self) -> float: ...
    @property
    def dof(self) -> int: ...

class _MbmEntry(TypedDict):
    set: str
    index: int
    vamp_valid: Optional[bool]
    problem: Optional[PlanningProblem]
    error: Optional[str]

def mbm_problems(
    robot: str,
    *,
    sets: Optional[Sequence[str]] = None,
    per_set: Optional[int] = None,
    cylinders: str = "exact",
    data_dir: Optional[_PathLike] = None,
) -> List[_MbmEntry]:
    """MotionBenchMaker problems (VAMP's export) of `panda` or `ur5` as planning problems."""

@final
class Scenario:
    """A loaded scenario file."""

    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def path(self) -> "os.PathLike[str]": ...
    @property
    def method(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def problem(self) -> PlanningProblem: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def scene(self) -> Scene: ...
    @property
    def start(self) -> _FloatArray: ...
    @property
    def goal(self) -> _FloatArray: ...
    @property
    def limits(self) -> _Limits: ...
    @property
    def self_collision(self) -> bool: ...
    @property
    def knots(self) -> Optional[_FloatArray]: ...
    @property
    def intervals(self) -> Optional[_FloatArray]: ...
    @property
    def planner(self) -> Dict[str, Any]: ...

def load_scenario(path: _PathLike) -> Scenario:
    """Reads and validates a scenario file (scenarios/README.md)."""

class _Metrics(TypedDict):
    d_s: Optional[float]
    d_e: Optional[float]
    t_c: float
    t_e: Optional[float]
    min_clearance: Optional[float]
    peak_torque_ratio: Optional[_FloatArray]
    t_topp: Optional[float]
    te_over_ttopp: Optional[float]
    n_configs: int

class _Verification(TypedDict):
    collision_free: Optional[bool]
    within_joint_limits: Optional[bool]
    endpoints_match: bool
    motion_check_steps: int
    limits: Dict[str, bool]
    passed: bool

class _Samples(TypedDict):
    t: _FloatArray
    q: _FloatArray
    qd: _FloatArray
    qdd: _FloatArray
    tau: Optional[_FloatArray]
    power: Optional[_FloatArray]

@final
class Result:
    """The result of :func:`plan` or :func:`time_optimal` (immutable)."""

    @property
    def q(self) -> _FloatArray:
        """Configurations (N, dof), radians; (0, dof) when no path was found."""
    @property
    def t(self) -> Optional[_FloatArray]:
        """Knot times (N,) of a timed result, seconds; None for a path."""
    @property
    def solved(self) -> bool:
        """True when a verified result is returned."""
    @property
    def interrupted(self) -> bool:
        """True when the run was cancelled (best verified result so far)."""
    @property
    def reason(self) -> Optional[str]:
        """Why the planner failed, or None."""
    @property
    def method(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def threads(self) -> int:
        """Worker threads used (the result does not depend on it)."""
    @property
    def interpolation(self) -> Optional[str]:
        """"clamped_cubic" (or "topp") for a timed result, None for a path."""
    @property
    def duration(self) -> Optional[float]:
        """t_e of a timed result, seconds."""
    @property
    def metrics(self) -> _Metrics:
        """d_s, d_e (eq. 3.6, m), t_c, t_e (s), min_clearance (m), peak_torque_ratio,
        t_topp, te_over_ttopp, n_configs."""
    @property
    def verification(self) -> _Verification:
        """Checks passed before the result was returned."""
    @property
    def history(self) -> List[_FloatArray]:
        """Per GA generation, the best objective of each island (Graph 3.8)."""
    @property
    def joint_names(self) -> List[str]:
        """Joint names of the robot (joint1 … for a result without one)."""
    def sample(self, dt: float) -> _Samples:
        """Samples a timed result every dt seconds exactly (t = 0, dt, 2 dt, …, the last at
        t_e): t, q, qd, qdd, tau (inverse dynamics), power. ValueError for a path or dt <= 0."""
    def evaluate(self, t: _ArrayLike) -> _Samples:
        """The state at time(s) t within [0, t_e]: (dof,) arrays for a number, (n, dof) for
        n times. ValueError for a path or a time outside the trajectory."""
    def to_joint_trajectory(
        self, dt: Optional[float] = None, joint_names: Optional[Sequence[str]] = None
    ) -> Dict[str, Any]:
        """The fields of a ROS trajectory_msgs/JointTrajectory sampled every dt seconds
        (default 0.01): joint_names, points (positions, velocities, accelerations, effort,
        time_from_start {sec, nanosec})."""
    def to_csv(self, path: _PathLike, dt: Optional[float] = None) -> None:
        """Writes the trajectory sampled every dt seconds (default 0.01) as the CLI's
        trajectory.csv, atomically."""
    def to_yaml(self, path: _PathLike, dt: Optional[float] = None) -> None:
        """Writes to_joint_trajectory(dt) as YAML, as the CLI's trajectory.yaml, atomically."""
    def to_json(self, indent: Optional[int] = 2) -> str:
        """JSON in the schema of the CLI's result.json."""
    @staticmethod
    def from_json(text: str, robot: Optional[Robot] = None) -> "Result":
        """Rebuilds a result (and its trajectory) from to_json() or result.json; with the
        robot planned with, torques too."""

def load_result(path: _PathLike, robot: Optional[Robot] = None) -> Result:
    """Reads a result.json as Result.from_json."""

def plan(
    target: Union[Robot, Scenario, PlanningProblem],
    start: Optional[_ArrayLike] = None,
    goal: Optional[_ArrayLike] = None,
    scene: Optional[Scene] = None,
    method: Optional[str] = None,
    *,
    limits: Union[Mapping[str, Any], PlanningProblem, Scenario, None] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    time_budget: Optional[float] = None,
    progress: Union[bool, Callable[[int, float], Any], None] = None,
    raise_on_failure: bool = True,
    self_collision: Optional[bool] = None,
    knots: Optional[_ArrayLike] = None,
    clearance: Optional[float] = None,
    **params: Mapping[str, Any],
) -> Result:
    """Plans a motion: ``plan(scenario)``, ``plan(problem)`` or
    ``plan(robot, start, goal, scene)``.

    method: "path" (§3.2, untimed), "indirect" (§3.3), "timing" (§3.4, times ``knots``),
    or any method this build adds (default: the scenario's, else "path"). limits: dict of
    velocity/acceleration/jerk/torque/power ((dof,) arrays) and energy (float). seed fixes
    the result; threads sizes the worker pool (same result for any value). progress: a
    callable(generation, best) called after every epoch of every GA phase (path d_s, or
    total time of the timing and trajectory GAs), or True to print those reports to stderr
    with their phase (at most one line a second).
    ``**params``: planner tables as dicts (``path={...}``, ``timing={...}``), merged over a
    scenario's ``[planner]``. Raises ValueError for bad input (naming the argument or key),
    PlanningError when no solution is found (unless raise_on_failure=False),
    KeyboardInterrupt on Ctrl-C. clearance: a margin (m) kept from every obstacle by
    search and verification (min_clearance >= clearance)."""

def time_optimal(
    q_knots: _ArrayLike,
    limits: Union[Mapping[str, Any], PlanningProblem, Scenario, None] = None,
    robot: Optional[Robot] = None,
    method: Optional[str] = None,
    seed: Optional[int] = None,
    *,
    threads: Optional[int] = None,
    time_budget: Optional[float] = None,
    raise_on_failure: bool = True,
    **params: Mapping[str, Any],
) -> Result:
    """Minimum-time timing of the clamped spline through q_knots (k, dof) under limits.

    method "spline-ga" (default): the GA time optimizer (§3.4); torque/power/energy limits
    need a robot. method "topp": TOPP-RA (needs a robot). ``timing={...}``: the time
    optimizer's parameters (``[planner.timing]``)."""

def _test_panic() -> None: ...
def _unpickle(kind: str, state: bytes) -> Any:
    """Rebuilds a pickled pumaga object (used by pickle)."""
