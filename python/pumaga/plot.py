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

__all__ = ["plot_robot", "plot_scene"]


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
        fig = plt.figure()
        ax = fig.add_subplot(projection="3d")
    return ax


def plot_scene(scene: Any, ax: Any = None, color: str = "tab:red", alpha: float = 0.3) -> Any:
    """Draws the obstacles of a :class:`pumaga.Scene` (spheres, capsules, plates, boxes,
    meshes, convex hulls as their points) on a 3-D axes; returns the axes."""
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
        elif kind == "convex_hull":
            p = np.asarray(o["points"])
            ax.scatter(p[:, 0], p[:, 1], p[:, 2], color=color)
    return ax


def plot_robot(
    robot: Any,
    q_list: Iterable[Sequence[float]],
    scene: Any = None,
    ax: Optional[Any] = None,
    color: str = "tab:blue",
    path_color: str = "k",
    every: int = 1,
) -> Any:
    """3-D view of the robot's capsule axes at each configuration of ``q_list`` (every
    ``every``-th one drawn, first and last always), the obstacles of ``scene`` and the path
    of the tool point over all configurations. Returns the matplotlib 3-D axes."""
    qs = [np.asarray(q, float) for q in q_list]
    if not qs:
        raise ValueError("`q_list`: needs at least one configuration")
    ax = _new_axes(ax)
    if scene is not None:
        plot_scene(scene, ax=ax)
    segments = robot.segments
    tool_pts = []
    all_pts = []
    last = len(qs) - 1
    for i, q in enumerate(qs):
        pts = robot.points(q)
        tool_pts.append(robot.fk(q)[:3, 3])
        all_pts.extend(pts.values())
        if i % max(every, 1) and i != last:
            continue
        shade = 0.25 + 0.75 * (i / last if last else 1.0)
        for a, b, _r in segments:
            pa, pb = pts[a], pts[b]
            ax.plot([pa[0], pb[0]], [pa[1], pb[1]], [pa[2], pb[2]], color=color, alpha=shade,
                    linewidth=3)
    tool = np.array(tool_pts)
    ax.plot(tool[:, 0], tool[:, 1], tool[:, 2], color=path_color, linewidth=1, label="tool path")
    # Equal aspect ratio around everything drawn.
    pts = np.vstack([np.array(all_pts), tool])
    if scene is not None:
        for o in scene.obstacles:
            for k in ("center", "a", "b"):
                if k in o:
                    pts = np.vstack([pts, np.asarray(o[k])[None, :]])
            for k in ("corners", "vertices", "points"):
                if k in o:
                    pts = np.vstack([pts, np.asarray(o[k])])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2, max((hi - lo).max() / 2, 1e-3)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    return ax
