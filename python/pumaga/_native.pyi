"""Type stubs of the pumaga._native extension module (Rust, built by maturin).

Units: SI and radians. Array arguments accept anything numpy.asarray turns into floats.
"""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]

class PlanningError(Exception):
    """A planner found no valid plan (no collision-free path, limits not met, ...)."""

class Closest(TypedDict):
    distance: float
    segment: Optional[int]
    segment_points: Optional[Tuple[str, str]]
    obstacle: Optional[int]
    on_robot: Optional[FloatArray]
    on_obstacle: Optional[FloatArray]

class MotionCheck(TypedDict):
    free: bool
    steps: int
    min_clearance: float
    blocked_at: Optional[float]
    step_limit: bool

class Limits(TypedDict):
    velocity: Optional[FloatArray]
    acceleration: Optional[FloatArray]
    jerk: Optional[FloatArray]
    torque: Optional[FloatArray]
    power: Optional[FloatArray]
    energy: Optional[float]

class Robot:
    """A robot model (immutable). Units: SI and radians."""

    @staticmethod
    def puma560() -> "Robot":
        """The Puma 560 of the thesis' Appendix A (Tables A.1–A.4), capsule radius 0.05 m."""
    @staticmethod
    def from_urdf(
        path: PathLike,
        base_link: Optional[str] = None,
        tip_link: Optional[str] = None,
        skip_meshes: bool = False,
    ) -> "Robot":
        """Imports the serial chain base_link → tip_link of a URDF file."""
    @staticmethod
    def from_file(path: PathLike) -> "Robot":
        """Loads a pumaga robot file (TOML or JSON)."""
    def save(self, path: PathLike) -> None:
        """Saves the model as a pumaga robot file (.toml or .json)."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int:
        """Number of joints."""
    @property
    def joint_limits(self) -> FloatArray:
        """(dof, 2) array of (min, max) joint positions."""
    @property
    def limits(self) -> Limits:
        """Velocity, acceleration, jerk, torque, power limits of the model (None if absent)."""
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
    def gravity(self) -> FloatArray:
        """World gravity acceleration (3,), m/s²."""
    @property
    def has_closed_form_ik(self) -> bool:
        """True when ik() uses the Puma closed form."""
    def fk(self, q: ArrayLike) -> FloatArray:
        """Tool pose (4, 4) at q (dof,)."""
    def frames(self, q: ArrayLike) -> FloatArray:
        """World frames of base and links, (dof + 1, 4, 4)."""
    def points(self, q: ArrayLike) -> Dict[str, FloatArray]:
        """World positions (3,) of the named points."""
    def jacobian(self, q: ArrayLike, point: str = "tool") -> FloatArray:
        """(3, dof) Jacobian of a named point, or (6, dof) geometric tool Jacobian for "tool"."""
    def ik(self, pose: ArrayLike, q_ref: Optional[ArrayLike] = None) -> FloatArray:
        """IK solutions (k, dof) within the limits, nearest to q_ref first; ValueError if none."""
    def rnea(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike,
        gravity: Union[bool, ArrayLike, None] = True,
    ) -> FloatArray:
        """Inverse dynamics τ = M q̈ + C q̇ + g, (dof,)."""
    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """Joint-space mass matrix (dof, dof)."""
    def gravity_torques(self, q: ArrayLike) -> FloatArray:
        """Gravity torques g(q), (dof,)."""
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float: ...
    def potential_energy(self, q: ArrayLike) -> float: ...
    def self_clearance(self, q: ArrayLike) -> float:
        """Smallest clearance among the model's self-collision pairs, m."""
    def within_limits(self, q: ArrayLike) -> bool: ...

class Scene:
    """Obstacles. Indices follow spheres, capsules, plates, boxes, meshes, convex hulls."""

    def __init__(
        self,
        spheres: Union[ArrayLike, Sequence[Mapping[str, Any]], None] = None,
        capsules: Union[ArrayLike, Sequence[Mapping[str, Any]], None] = None,
        plates: Optional[Sequence[Mapping[str, Any]]] = None,
        boxes: Optional[Sequence[Mapping[str, Any]]] = None,
        meshes: Optional[Sequence[Mapping[str, Any]]] = None,
        convex_hulls: Optional[Sequence[Mapping[str, Any]]] = None,
    ) -> None: ...
    @property
    def obstacles(self) -> List[Dict[str, Any]]:
        """Obstacles as dicts with a "type" key."""
    def clearance(self, robot: Robot, q: ArrayLike) -> float:
        """Smallest robot–obstacle clearance at q, m (inf for an empty scene)."""
    def closest(self, robot: Robot, q: ArrayLike) -> Closest: ...
    def motion_is_free(
        self,
        robot: Robot,
        qa: ArrayLike,
        qb: ArrayLike,
        tolerance: float = 1e-6,
        self_collision: bool = True,
    ) -> bool:
        """Conservative check of the joint-linear motion qa → qb."""
    def check_motion(
        self,
        robot: Robot,
        qa: ArrayLike,
        qb: ArrayLike,
        tolerance: float = 1e-6,
        self_collision: bool = True,
    ) -> MotionCheck: ...
    def __len__(self) -> int: ...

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
    def robot(self) -> Robot: ...
    @property
    def scene(self) -> Scene: ...
    @property
    def start(self) -> FloatArray: ...
    @property
    def goal(self) -> FloatArray: ...
    @property
    def limits(self) -> Limits: ...
    @property
    def self_collision(self) -> bool: ...
    @property
    def knots(self) -> Optional[FloatArray]: ...
    @property
    def intervals(self) -> Optional[FloatArray]: ...
    @property
    def planner(self) -> Dict[str, Any]: ...

def load_scenario(path: PathLike) -> Scenario:
    """Reads and validates a scenario file (scenarios/README.md)."""

def _test_panic() -> None: ...
