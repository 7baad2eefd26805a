"""pumaga: collision-free paths and minimum-time trajectories for industrial robot arms
with genetic algorithms (Abu-Dakka 2011), with a Rust core.

Units are SI and radians throughout; arrays go in and come out as numpy float64 arrays.

- :class:`Robot` — a robot model: ``Robot.puma560()``, ``Robot.from_urdf(path)``,
  ``Robot.from_file(path)``; forward kinematics (``fk``, ``frames``, ``points``),
  ``jacobian``, ``ik``, dynamics (``rnea``, ``mass_matrix``, ``gravity_torques``).
- :class:`Scene` — obstacles (spheres, capsules, plates, boxes, meshes, convex hulls) and
  collision queries (``clearance``, ``closest``, ``motion_is_free``).
- :class:`PlanningProblem` — a validated planning problem (robot, scene, start, goal, limits), the
  input of the planners.
- :func:`load_scenario` — a scenario file as a :class:`Scenario` (robot, scene, start,
  goal, limits, planner parameters; ``scenario.problem`` is its :class:`PlanningProblem`).
- :func:`plan` — plans a scenario, a problem or robot + start + goal + scene with any
  method ("path", "indirect", "timing", ...) and returns a :class:`Result` (``.q``, ``.t``,
  ``.metrics``, ``.verification``, ``.sample(dt)``, ``.evaluate(t)``, ``.to_json()``).
- Export to a robot stack: ``Result.to_joint_trajectory(dt)`` (the fields of ROS
  ``trajectory_msgs/JointTrajectory``), ``.to_csv(path, dt)``, ``.to_yaml(path, dt)``;
  ``Robot.joint_names``; :func:`load_result` / ``Result.from_json`` read a result back.
- :func:`plan_batch` — many problems at once: on the local cores, any
  ``concurrent.futures.Executor``, a Ray cluster (``executor="ray"``) or a Dask
  ``distributed.Client``; every object pickles, results come back in order.
- :func:`time_optimal` — minimum-time timing of a sequence of knots under limits.
- :class:`PlanningError` — raised by the planners when they find no valid plan.
- :mod:`pumaga.plot` — optional matplotlib helpers (``pip install pumaga[plot]``).
- :mod:`pumaga.viz` — optional 3-D viewer on meshcat (``pip install pumaga[viz]``):
  ``Viewer(robot, scene)`` (``display(q)``, ``show_path(result)``, ``play(result)``) and
  ``to_html(path, robot, result, scene)``, a self-contained HTML page that plays the motion;
  ``python -m pumaga.view result.json scenario.toml -o motion.html`` from the shell.

Errors: invalid input raises ``ValueError`` naming the argument; a missing file raises
``FileNotFoundError``; an internal error raises ``RuntimeError`` (never a Rust panic).
Planning releases the GIL; Ctrl-C stops a running plan with ``KeyboardInterrupt``.
"""

from ._native import (
    PlanningError,
    PlanningProblem,
    Result,
    Robot,
    Scenario,
    Scene,
    ValidityChecker,
    __version__,
    load_result,
    load_scenario,
    mbm_problems,
    plan,
    time_optimal,
)
from .batch import plan_batch

__all__ = [
    "PlanningError",
    "PlanningProblem",
    "Result",
    "Robot",
    "Scenario",
    "Scene",
    "ValidityChecker",
    "__version__",
    "load_result",
    "load_scenario",
    "mbm_problems",
    "plan",
    "plan_batch",
    "time_optimal",
]
