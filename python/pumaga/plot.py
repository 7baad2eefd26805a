"""Optional matplotlib helpers (``pip install pumaga[plot]``).

Importing :mod:`pumaga` does not import matplotlib; this module does, when it is imported.
"""

from __future__ import annotations

from typing import Any, Iterable, Optional, Sequence

import numpy as np

try:
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # type: ignore[import-untyped]
except ImportError as e:  # pragma: no cover - exercised only without matplotlib
    raise ImportError(
        "pumaga.plot needs matplotlib: pip install 'pumaga[plot]'"
    ) from e

__all__ = ["animate", "plot_convergence", "plot_profiles", "plot_robot", "plot_scene"]

#: Colours of the start and goal configurations, the ones between, and the obstacles.
START_COLOR = "tab:green"
GOAL_COLOR = "tab:orange"
ROBOT_COLOR = "tab:blue"
OBSTACLE_COLOR = "tab:red"


def _sphere_mesh(center: Any, radius: float, n: int = 16) -> Any:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n // 2 + 1))
    x = center[0] + radius * np.cos(u) * np.sin(v)
    y = center[1] + radius * np.sin(u) * np.sin(v)
    z = center[2] + radius * np.cos(v)
    return x, y, z


def _capsule_mesh(a: Any, b: Any, radius: float, n: int = 16) -> Any:
    """Surface of a capsule: a cylinder between a and b (its caps are drawn as spheres)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    axis = b - a
    length = np.linalg.norm(axis)
    if length < 1e-12:
        return None
    w = axis / length
    helper = np.array([1.0, 0, 0]) if abs(w[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(w, helper)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    th, t = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, 1, 2))
    pts = (
        a[:, None, None]
        + axis[:, None, None] * t
        + radius * (u[:, None, None] * np.cos(th) + v[:, None, None] * np.sin(th))
    )
    return pts[0], pts[1], pts[2]


def _box_faces(center: Any, half: Any, rot: Any) -> Any:
    s = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    c = np.asarray(center) + (s * np.asarray(half)) @ np.asarray(rot).T
    idx = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    return [c[list(f)] for f in idx]


def _new_axes(ax: Any) -> Any:
    if ax is None:
        fig = plt.figure(figsize=(7, 6))
        # Draw order as added (robot after obstacles stays in front of them).
        ax = fig.add_subplot(projection="3d", computed_zorder=False)
    return ax


def _scene_points(scene: Any) -> Any:
    """Points bounding every obstacle (centres grown by radii, corners, vertices)."""
    pts = []
    for o in scene.obstacles:
        r = o.get("radius", 0.0)
        for k in ("center", "a", "b"):
            if k in o:
                c = np.asarray(o[k], float)
                pts.extend([c - r, c + r])
        if o["type"] == "box":
            pts.extend(_box_corners(o["center"], o["half_extents"], o["rotation"]))
        for k in ("corners", "vertices", "points"):
            if k in o:
                pts.extend(np.asarray(o[k], float))
    return np.array(pts).reshape(-1, 3)


def _finish_axes(ax: Any, pts: Any) -> None:
    """Equal scale on the three axes around `pts` (a cube looks like a cube), labelled axes."""
    pts = np.asarray(pts, float).reshape(-1, 3)
    if len(pts):
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        mid, half = (lo + hi) / 2, max((hi - lo).max() / 2 * 1.05, 1e-3)
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def plot_scene(scene: Any, ax: Any = None, color: str = OBSTACLE_COLOR,
               alpha: float = 0.2) -> Any:
    """Draws the obstacles of a :class:`pumaga.Scene` (spheres, capsules, cylinders, plates,
    boxes, meshes, convex hulls as their points) on a 3-D axes with equal scale and labelled
    axes; returns the axes."""
    new_axes = ax is None
    ax = _new_axes(ax)
    for o in scene.obstacles:
        kind = o["type"]
        if kind == "sphere":
            ax.plot_surface(*_sphere_mesh(o["center"], o["radius"]), color=color, alpha=alpha,
                            linewidth=0)
        elif kind == "capsule":
            cyl = _capsule_mesh(o["a"], o["b"], o["radius"])
            if cyl is not None:
                ax.plot_surface(*cyl, color=color, alpha=alpha, linewidth=0)
            for end in (o["a"], o["b"]):
                ax.plot_surface(*_sphere_mesh(end, o["radius"]), color=color, alpha=alpha,
                                linewidth=0)
        elif kind == "plate":
            ax.add_collection3d(
                Poly3DCollection([np.asarray(o["corners"])], facecolor=color, alpha=alpha,
                                 edgecolor="k")
            )
        elif kind == "box":
            ax.add_collection3d(
                Poly3DCollection(_box_faces(o["center"], o["half_extents"], o["rotation"]),
                                 facecolor=color, alpha=alpha, edgecolor="k")
            )
        elif kind == "mesh":
            v = np.asarray(o["vertices"])
            ax.add_collection3d(
                Poly3DCollection([v[t] for t in np.asarray(o["triangles"])], facecolor=color,
                                 alpha=alpha, edgecolor="none")
            )
        elif kind == "cylinder":
            cyl = _capsule_mesh(o["a"], o["b"], o["radius"])
            if cyl is not None:
                ax.plot_surface(*cyl, color=color, alpha=alpha, linewidth=0)
        elif kind == "convex_hull":
            p = np.asarray(o["points"])
            ax.scatter(p[:, 0], p[:, 1], p[:, 2], color=color)
    if len(scene.obstacles):
        # One legend entry for every obstacle.
        ax.plot([], [], [], color=color, linewidth=6, alpha=0.5, label="obstacles")
    if new_axes:
        _finish_axes(ax, _scene_points(scene))
    return ax


def _box_corners(center: Any, half: Any, rot: Any) -> Any:
    s = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return np.asarray(center) + (s * np.asarray(half)) @ np.asarray(rot).T


def _draw_capsules(ax: Any, robot: Any, pts: Any, color: str, alpha: float, n: int = 12,
                   role: str = "robot") -> None:
    """The robot's collision capsules at one configuration, with their radii (surfaces whose
    `gid` is `role`)."""
    for a, b, r in robot.segments:
        cyl = _capsule_mesh(pts[a], pts[b], r, n)
        if cyl is not None:
            ax.plot_surface(*cyl, color=color, alpha=alpha, linewidth=0, shade=True, gid=role)
        for end in (pts[a], pts[b]):
            ax.plot_surface(*_sphere_mesh(end, r, n), color=color, alpha=alpha, linewidth=0,
                            shade=True, gid=role)


def plot_robot(
    robot: Any,
    q_list: Iterable[Sequence[float]],
    scene: Any = None,
    ax: Optional[Any] = None,
    color: str = ROBOT_COLOR,
    path_color: str = "k",
    every: int = 1,
    start_color: str = START_COLOR,
    goal_color: str = GOAL_COLOR,
) -> Any:
    """3-D view of the robot's collision capsules (with their radii) at the configurations of
    ``q_list``: the first in ``start_color``, the last in ``goal_color``, every ``every``-th
    one between them faint in ``color``; the obstacles of ``scene`` behind them, the tool
    point's path over all configurations, a legend, equal scale and labelled axes. Returns
    the matplotlib 3-D axes."""
    qs = [np.asarray(q, float) for q in q_list]
    if not qs:
        raise ValueError("`q_list`: needs at least one configuration")
    ax = _new_axes(ax)
    if scene is not None:
        plot_scene(scene, ax=ax)
    tool = np.array([robot.fk(q)[:3, 3] for q in qs])
    all_pts = [tool]
    last = len(qs) - 1
    step = max(int(every), 1)
    for i, q in enumerate(qs):
        if i not in (0, last) and i % step:
            continue
        pts = robot.points(q)
        all_pts.append(np.array(list(pts.values())))
        if i == last and last > 0:
            _draw_capsules(ax, robot, pts, goal_color, 0.9, role="goal")
        elif i == 0:
            _draw_capsules(ax, robot, pts, start_color, 0.9, role="start")
        else:
            _draw_capsules(ax, robot, pts, color, 0.25, role="between")
    for c, label in ((start_color, "start"), (goal_color, "goal")):
        ax.plot([], [], [], color=c, linewidth=6, label=label)
    if last > 1:
        ax.plot([], [], [], color=color, linewidth=6, alpha=0.4, label="between")
    ax.plot(tool[:, 0], tool[:, 1], tool[:, 2], color=path_color, linewidth=1.5,
            label="tool path")
    pts = np.vstack(all_pts)
    # The capsules' radii and the obstacles inside the view.
    rmax = max((r for _, _, r in robot.segments), default=0.0)
    pts = np.vstack([pts - rmax, pts + rmax])
    if scene is not None and len(scene.obstacles):
        pts = np.vstack([pts, _scene_points(scene)])
    _finish_axes(ax, pts)
    ax.legend(loc="upper left", fontsize="small")
    return ax


def _limit(limits: Any, key: str) -> Any:
    if limits is None:
        return None
    v = limits.get(key) if hasattr(limits, "get") else None
    return None if v is None else np.asarray(v, float)


def plot_profiles(result: Any, limits: Any = None, dt: Optional[float] = None) -> Any:
    """Joint profiles of a timed :class:`pumaga.Result` as the CLI draws them: q, q̇, q̈, τ and
    power against time, one line per joint, the limits (a dict as ``Scenario.limits``, or a
    Scenario / PlanningProblem) as dashed ± lines in each joint's colour. ``dt``: sampling
    step (default t_e / 1000). Returns the figure; ValueError for an untimed result."""
    te = result.duration
    if te is None:
        raise ValueError("`result`: untimed (plot_profiles needs a timed result)")
    if limits is not None and not hasattr(limits, "get"):
        limits = limits.limits
    s = result.sample(dt if dt is not None else te / 1000)
    rows = [("q", "q [rad]", None), ("qd", "q̇ [rad/s]", "velocity"),
            ("qdd", "q̈ [rad/s²]", "acceleration"), ("tau", "τ [N·m]", "torque"),
            ("power", "P [W]", "power")]
    rows = [r for r in rows if s[r[0]] is not None]
    fig, axes = plt.subplots(len(rows), 1, figsize=(8, 2.0 * len(rows)), sharex=True)
    names = result.joint_names
    for ax, (key, label, lim_key) in zip(np.atleast_1d(axes), rows):
        lim = _limit(limits, lim_key) if lim_key else None
        for j in range(s[key].shape[1]):
            line, = ax.plot(s["t"], s[key][:, j], linewidth=1.2, label=names[j])
            if lim is not None:
                for sign in (1, -1):
                    ax.axhline(sign * lim[j], color=line.get_color(), linestyle="--",
                               linewidth=0.7)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes = np.atleast_1d(axes)
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(loc="upper right", fontsize="x-small", ncol=min(len(names), 7))
    axes[0].set_title(f"{result.method}: t_e = {te:.4f} s")
    fig.tight_layout()
    return fig


def plot_convergence(result: Any, ax: Optional[Any] = None) -> Any:
    """GA convergence of a :class:`pumaga.Result` (the thesis' Graph 3.8): the best objective
    of each island per generation (faint) and the best over all islands. Returns the axes;
    ValueError when the result has no GA history."""
    h = result.history
    if not len(h):
        raise ValueError("`result`: no GA history (the method ran no GA generations)")
    width = max(len(r) for r in h)
    m = np.full((len(h), width), np.nan)
    for i, r in enumerate(h):
        m[i, : len(r)] = r
    m[~np.isfinite(m)] = np.nan
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    gens = np.arange(len(h))
    for k in range(width):
        ax.plot(gens, m[:, k], linewidth=0.8, alpha=0.4)
    ax.plot(gens, np.nanmin(m, axis=1), color="k", linewidth=2, label="best")
    timed = result.method in ("timing", "trajectory")
    ax.set_ylabel("best total time [s]" if timed else "best d_s [m]")
    ax.set_xlabel("generation")
    ax.grid(alpha=0.3)
    ax.legend()
    return ax


def animate(result: Any, robot: Any, path: Any, scene: Any = None, fps: int = 25,
            speed: float = 1.0) -> Any:
    """Writes an animation of a timed :class:`pumaga.Result` (or, untimed, its
    configurations one per frame) to ``path``: GIF by Pillow (bundled with matplotlib), MP4
    when ffmpeg is installed. The robot's capsules move in real time at ``speed`` × t_e,
    the tool path is drawn and the start and goal stay in their colours. Returns the path."""
    import matplotlib.animation as animation
    import pathlib

    path = pathlib.Path(path)
    if result.duration is not None:
        n = max(2, int(np.ceil(result.duration / speed * fps)) + 1)
        times = np.linspace(0.0, result.duration, n)
        qs = result.evaluate(times)["q"]
    else:
        qs = np.asarray(result.q)
        times = None
    if len(qs) == 0:
        raise ValueError("`result`: no configurations to animate")
    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    tool = np.array([robot.fk(q)[:3, 3] for q in qs])
    rmax = max((r for _, _, r in robot.segments), default=0.0)
    every = [np.array(list(robot.points(q).values())) for q in (qs[0], qs[-1])]
    view = np.vstack(every + [tool])
    view = np.vstack([view - rmax, view + rmax] + ([_scene_points(scene)] if scene else []))
    ends = [robot.points(qs[0]), robot.points(qs[-1])]

    def frame(k: int) -> Any:
        ax.clear()
        if scene is not None:
            plot_scene(scene, ax=ax)
        _draw_capsules(ax, robot, ends[0], START_COLOR, 0.3, 8)
        _draw_capsules(ax, robot, ends[1], GOAL_COLOR, 0.3, 8)
        _draw_capsules(ax, robot, robot.points(qs[k]), ROBOT_COLOR, 0.95, 10)
        ax.plot(tool[:, 0], tool[:, 1], tool[:, 2], color="k", linewidth=1)
        ax.plot(tool[: k + 1, 0], tool[: k + 1, 1], tool[: k + 1, 2], color="m", linewidth=2)
        _finish_axes(ax, view)
        ax.set_title(f"t = {times[k]:.2f} s" if times is not None else f"configuration {k}")
        return (ax,)

    anim = animation.FuncAnimation(fig, frame, frames=len(qs), interval=1000 / fps)
    if path.suffix.lower() == ".mp4":
        anim.save(str(path), writer=animation.FFMpegWriter(fps=fps))
    else:
        anim.save(str(path), writer=animation.PillowWriter(fps=fps))
    plt.close(fig)
    return path
