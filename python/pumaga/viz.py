"""Optional 3-D viewer on meshcat (``pip install pumaga[viz]``).

:class:`Viewer` shows a robot's collision capsules (with their radii), the obstacles of a
:class:`pumaga.Scene` and the tool path in a live meshcat viewer (a browser tab served by
``meshcat.Visualizer()``), and plays a :class:`pumaga.Result` in real time;
:func:`to_html` writes the same scene with an autoplaying animation of the result as one
self-contained HTML page (meshcat's three.js viewer inlined: no server, no network).

Units are SI and radians. Importing :mod:`pumaga` does not import meshcat; this module
does, when it is imported.
"""

from __future__ import annotations

import base64
import html
import json
import os
import pathlib
import tempfile
import time
import warnings
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

try:
    with warnings.catch_warnings():  # meshcat's server module imports a deprecated zmq API
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
    import meshcat.geometry as g
    import meshcat.transformations as tf
    import umsgpack  # a dependency of meshcat
    from meshcat.animation import Animation
except ImportError as e:  # pragma: no cover - exercised only without meshcat
    raise ImportError("pumaga.viz needs meshcat: pip install 'pumaga[viz]'") from e

__all__ = ["Viewer", "to_html", "ROBOT_COLOR", "OBSTACLE_COLOR", "PATH_COLOR"]

#: Colours (0xRRGGBB) of the robot's capsules, the obstacles and the tool path (those of
#: :mod:`pumaga.plot`: tab:blue, tab:red, black).
ROBOT_COLOR = 0x1F77B4
OBSTACLE_COLOR = 0xD62728
PATH_COLOR = 0x000000
#: Top and bottom colours of the page's background gradient (RGB in [0, 1]).
BACKGROUND = ([1.0, 1.0, 1.0], [0.82, 0.84, 0.87])

#: Path of the viewer's tree under which pumaga draws: <prefix>/robot/capsule_<k>/{a,b,body},
#: <prefix>/obstacles/obstacle_<i>, <prefix>/tool_path.
PREFIX = "pumaga"


def _bundle_path() -> pathlib.Path:
    """meshcat's three.js viewer bundle (shipped in the meshcat package)."""
    return pathlib.Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"


class _Recorder:
    """A meshcat window that records the commands (lowered dicts) instead of sending them."""

    def __init__(self) -> None:
        self.commands: List[Dict[str, Any]] = []

    def send(self, command: Any) -> None:
        self.commands.append(command.lower())


def _recording_visualizer() -> Any:
    return meshcat.Visualizer(window=_Recorder())


# --- geometry -------------------------------------------------------------------------------


def _frame_y_to(axis: Any) -> np.ndarray:
    """A rotation (3, 3) taking the y axis (three.js' cylinder axis) to the unit `axis`."""
    w = np.asarray(axis, float)
    helper = np.array([1.0, 0, 0]) if abs(w[0]) < 0.9 else np.array([0, 0, 1.0])
    x = np.cross(w, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, w)
    return np.column_stack([x, w, z])


def _cylinder_pose(a: Any, b: Any) -> Tuple[np.ndarray, np.ndarray, float]:
    """Position, rotation and length of a unit-height cylinder stretched from a to b."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length = float(np.linalg.norm(d))
    rot = _frame_y_to(d / length) if length > 1e-12 else np.eye(3)
    return (a + b) / 2, rot, length


def _matrix(pos: Any, rot: Any = None, scale: Any = None) -> np.ndarray:
    m = np.eye(4)
    r = np.eye(3) if rot is None else np.asarray(rot, float)
    s = np.ones(3) if scale is None else np.asarray(scale, float)
    m[:3, :3] = r * s
    m[:3, 3] = pos
    return m


def _cylinder_matrix(a: Any, b: Any) -> np.ndarray:
    pos, rot, length = _cylinder_pose(a, b)
    return _matrix(pos, rot, [1.0, max(length, 1e-9), 1.0])


def _slab(corners: Any, half_thickness: float) -> Tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a planar polygon thickened by ± half_thickness."""
    c = np.asarray(corners, float)
    n = np.cross(c[1] - c[0], c[2] - c[0])
    n = n / np.linalg.norm(n) if np.linalg.norm(n) > 0 else np.array([0, 0, 1.0])
    h = max(float(half_thickness), 1e-4)
    k = len(c)
    v = np.vstack([c + h * n, c - h * n])
    tris = [[0, i, i + 1] for i in range(1, k - 1)]
    tris += [[k, k + i + 1, k + i] for i in range(1, k - 1)]
    for i in range(k):
        j = (i + 1) % k
        tris += [[i, j, k + j], [i, k + j, k + i]]
    return v, np.array(tris)


def _hull_triangles(p: np.ndarray) -> Optional[np.ndarray]:
    """Triangles of the convex hull of points p (n, 3): scipy's, else a brute force for small
    n; None when neither is possible."""
    try:
        from scipy.spatial import ConvexHull  # type: ignore[import-untyped]

        return np.asarray(ConvexHull(p).simplices)
    except Exception:  # noqa: BLE001 - no scipy, or a degenerate hull
        pass
    n = len(p)
    if n < 4 or n > 48:
        return None
    tris = []
    scale = max(float(np.ptp(p, axis=0).max()), 1e-12)
    for i in range(n):
        for j in range(i + 1, n):
            for k in range(j + 1, n):
                nrm = np.cross(p[j] - p[i], p[k] - p[i])
                if np.linalg.norm(nrm) < 1e-12 * scale**2:
                    continue
                s = (p - p[i]) @ nrm
                tol = 1e-9 * scale * np.linalg.norm(nrm)
                if (s <= tol).all() or (s >= -tol).all():
                    tris.append([i, j, k])
    return np.array(tris) if tris else None


def _obstacle_points(o: Dict[str, Any]) -> List[np.ndarray]:
    """Points bounding one obstacle (centres grown by radii, corners, vertices)."""
    pts: List[np.ndarray] = []
    r = float(o.get("radius", 0.0))
    for k in ("center", "a", "b"):
        if k in o:
            c = np.asarray(o[k], float)
            pts += [c - r, c + r]
    if o["type"] == "box":
        s = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        rot = np.asarray(o["rotation"], float)
        pts += list(np.asarray(o["center"], float) + (s * o["half_extents"]) @ rot.T)
    for k in ("corners", "vertices", "points"):
        if k in o:
            pts += list(np.asarray(o[k], float))
    return pts


def _scene_points(scene: Any) -> List[np.ndarray]:
    return [] if scene is None else [p for o in scene.obstacles for p in _obstacle_points(o)]


# --- motion sampling ------------------------------------------------------------------------


#: Seconds an untimed path lasts when no rate is given.
PATH_SECONDS = 4.0


def _motion(result: Any, fps: float,
            rate: Optional[float]) -> Tuple[np.ndarray, np.ndarray]:
    """Times (n,) in seconds and configurations (n, dof) of a result sampled at fps: a timed
    result by its own time (the last sample at t_e exactly), an untimed path at ``rate``
    configurations per second (default: PATH_SECONDS in all), joint-linearly between them."""
    if fps <= 0:
        raise ValueError("`fps`: must be > 0")
    q = np.asarray(result.q, float)
    if len(q) == 0:
        raise ValueError("`result`: no configurations to show")
    te = result.duration
    if te is not None:
        times = np.arange(0.0, te, 1.0 / fps)
        if len(times) == 0 or te - times[-1] > 1e-9:
            times = np.append(times, te)
        times[-1] = te
        return times, np.asarray(result.evaluate(times)["q"], float)
    if len(q) == 1:
        return np.zeros(1), q
    if rate is None:
        rate = (len(q) - 1) / PATH_SECONDS
    if rate <= 0:
        raise ValueError("`rate`: must be > 0")
    total = (len(q) - 1) / rate
    times = np.arange(0.0, total, 1.0 / fps)
    if total - times[-1] > 1e-9:
        times = np.append(times, total)
    s = times * rate
    i = np.minimum(s.astype(int), len(q) - 2)
    f = (s - i)[:, None]
    return times, q[i] * (1 - f) + q[i + 1] * f


# --- the viewer -----------------------------------------------------------------------------


class Viewer:
    """A meshcat view of a robot's collision capsules and a scene's obstacles, in the style
    of Pinocchio's MeshcatVisualizer.

    ``vis``: a ``meshcat.Visualizer`` (default: a new one, which starts a meshcat server and
    prints its URL; open it in a browser). The robot is drawn at the middle of its joint
    limits until :meth:`display` moves it."""

    def __init__(self, robot: Any, scene: Any = None, vis: Any = None, *,
                 robot_color: int = ROBOT_COLOR, obstacle_color: int = OBSTACLE_COLOR,
                 obstacle_opacity: float = 0.75, path_color: int = PATH_COLOR) -> None:
        self.robot = robot
        self.scene = scene
        self.vis = meshcat.Visualizer() if vis is None else vis
        self.robot_color = robot_color
        self.obstacle_color = obstacle_color
        self.obstacle_opacity = obstacle_opacity
        self.path_color = path_color
        self._load(self.vis)
        self.display(np.asarray(robot.joint_limits, float).mean(axis=1))

    # Tree paths (relative to the visualizer).
    @staticmethod
    def capsule_path(k: int) -> str:
        """Tree path of the robot's k-th collision capsule (a group: ends a, b and body)."""
        return f"{PREFIX}/robot/capsule_{k}"

    @staticmethod
    def obstacle_path(i: int) -> str:
        """Tree path of the scene's i-th obstacle."""
        return f"{PREFIX}/obstacles/obstacle_{i}"

    def _load(self, vis: Any) -> None:
        """Background, the obstacles and the robot's capsule geometry (poses set later)."""
        vis["/Background"].set_property("top_color", BACKGROUND[0])
        vis["/Background"].set_property("bottom_color", BACKGROUND[1])
        vis["/Axes"].set_property("visible", False)
        mat = g.MeshPhongMaterial(color=self.robot_color)
        for k, (_, _, r) in enumerate(self.robot.segments):
            node = vis[self.capsule_path(k)]
            node["a"].set_object(g.Sphere(r), mat)
            node["b"].set_object(g.Sphere(r), mat)
            node["body"].set_object(g.Cylinder(1.0, r), mat)
        if self.scene is not None:
            for i, o in enumerate(self.scene.obstacles):
                self._draw_obstacle(vis[self.obstacle_path(i)], o)

    def _draw_obstacle(self, node: Any, o: Dict[str, Any]) -> None:
        mat = g.MeshPhongMaterial(color=self.obstacle_color, opacity=self.obstacle_opacity)
        kind = o["type"]
        if kind == "sphere":
            node.set_object(g.Sphere(float(o["radius"])), mat)
            node.set_transform(tf.translation_matrix(np.asarray(o["center"], float)))
        elif kind in ("capsule", "cylisphere"):
            r = float(o["radius"])
            node["a"].set_object(g.Sphere(r), mat)
            node["a"].set_transform(tf.translation_matrix(np.asarray(o["a"], float)))
            node["b"].set_object(g.Sphere(r), mat)
            node["b"].set_transform(tf.translation_matrix(np.asarray(o["b"], float)))
            node["body"].set_object(g.Cylinder(1.0, r), mat)
            node["body"].set_transform(_cylinder_matrix(o["a"], o["b"]))
        elif kind == "cylinder":
            node.set_object(g.Cylinder(1.0, float(o["radius"])), mat)
            node.set_transform(_cylinder_matrix(o["a"], o["b"]))
        elif kind == "box":
            node.set_object(g.Box(list(2 * np.asarray(o["half_extents"], float))), mat)
            node.set_transform(_matrix(o["center"], o["rotation"]))
        elif kind == "plate":
            v, t = _slab(o["corners"], float(o.get("half_thickness", 0.0)))
            node.set_object(g.TriangularMeshGeometry(v, t), mat)
        elif kind == "mesh":
            node.set_object(g.TriangularMeshGeometry(np.asarray(o["vertices"], float),
                                                     np.asarray(o["triangles"])), mat)
        elif kind == "convex_hull":
            p = np.asarray(o["points"], float)
            tris = _hull_triangles(p)
            if tris is not None:
                node.set_object(g.TriangularMeshGeometry(p, tris), mat)
            else:
                node.set_object(g.PointCloud(p.T, np.tile([[1.0], [0], [0]], len(p)),
                                             size=0.02))
        else:  # a type this module does not know: its bounding points
            pts = np.array(_obstacle_points(o), float)
            if len(pts):
                node.set_object(g.PointCloud(pts.T, np.ones((3, len(pts))), size=0.02))

    def _capsule_ends(self, q: Any) -> List[Tuple[np.ndarray, np.ndarray]]:
        pts = self.robot.points(q)
        return [(np.asarray(pts[a], float), np.asarray(pts[b], float))
                for a, b, _ in self.robot.segments]

    def display(self, q: Any) -> None:
        """Moves the robot's capsules to configuration q (dof,), radians."""
        self._display(self.vis, q)

    def _display(self, vis: Any, q: Any) -> None:
        for k, (a, b) in enumerate(self._capsule_ends(q)):
            node = vis[self.capsule_path(k)]
            node["a"].set_transform(tf.translation_matrix(a))
            node["b"].set_transform(tf.translation_matrix(b))
            node["body"].set_transform(_cylinder_matrix(a, b))

    def show_path(self, result: Any, fps: float = 30.0,
                  rate: Optional[float] = None) -> np.ndarray:
        """Draws the tool path of a result (the tool positions at the samples of
        :meth:`play`) as a line; returns those positions (n, 3), m."""
        _, qs = _motion(result, fps, rate)
        return self._show_path(self.vis, qs)

    def _show_path(self, vis: Any, qs: np.ndarray) -> np.ndarray:
        tool = np.array([np.asarray(self.robot.fk(q), float)[:3, 3] for q in qs])
        if len(tool) >= 2:
            vis[f"{PREFIX}/tool_path"].set_object(
                g.Line(g.PointsGeometry(tool.T), g.LineBasicMaterial(color=self.path_color,
                                                                     linewidth=2)))
        return tool

    def play(self, result: Any, speed: float = 1.0, fps: float = 30.0,
             rate: Optional[float] = None) -> None:
        """Plays a result in the live viewer in real time (``speed`` × real time): a timed
        result by its own time, an untimed path at ``rate`` configurations per second
        (joint-linear between them; default: the whole path in PATH_SECONDS = 4 s), sampled
        at ``fps`` frames per second."""
        if speed <= 0:
            raise ValueError("`speed`: must be > 0")
        times, qs = _motion(result, fps, rate)
        t0 = time.perf_counter()
        for t, q in zip(times, qs):
            wait = t / speed - (time.perf_counter() - t0)
            if wait > 0:
                time.sleep(wait)
            self.display(q)

    def set_camera(self, position: Any) -> None:
        """Puts the live viewer's camera at world `position` (3,), m, looking at the world
        origin (where meshcat's orbit controls turn)."""
        self._set_camera(self.vis, np.zeros(3), position)

    @staticmethod
    def _set_camera(vis: Any, target: Any, position: Any) -> None:
        # meshcat turns its z-up scene into three.js' y-up world, in which the camera (under
        # /Cameras/default/rotated) and its orbit controls live: (x, y, z) -> (x, z, -y).
        # The controls look at `target`; only the page (to_html) can set it, the live viewer
        # looks at the origin.
        e = np.asarray(position, float)
        vis["/Cameras/default"].set_transform(np.eye(4))
        vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(e[0]), float(e[2]), float(-e[1])])

    def _auto_camera(self, vis: Any, qs: Sequence[Any]) -> np.ndarray:
        """A camera that sees the obstacles and the robot at the configurations qs; returns
        the point it looks at."""
        pts = _scene_points(self.scene)
        rmax = max((r for _, _, r in self.robot.segments), default=0.0)
        for q in qs:
            for a, b in self._capsule_ends(q):
                pts += [a - rmax, a + rmax, b - rmax, b + rmax]
        p = np.array(pts, float).reshape(-1, 3)
        lo, hi = p.min(axis=0), p.max(axis=0)
        centre, radius = (lo + hi) / 2, max(np.linalg.norm(hi - lo) / 2, 0.1)
        # 75° vertical field of view: the bounding sphere fits at radius / sin(37.5°).
        direction = np.array([1.0, -0.8, 0.55])
        direction /= np.linalg.norm(direction)
        self._set_camera(vis, centre, centre + 0.9 * radius / np.sin(np.radians(37.5))
                         * direction)
        return centre

    def animation(self, result: Any, fps: float = 30.0, rate: Optional[float] = None) -> Any:
        """The motion of a result as a ``meshcat.animation.Animation`` (keyframes at fps,
        frame numbers = time × fps); see :meth:`play` for the timing."""
        times, qs = _motion(result, fps, rate)
        return self._animation(self.vis, times, qs, fps)

    def _animation(self, vis: Any, times: np.ndarray, qs: np.ndarray, fps: float) -> Any:
        anim = Animation(default_framerate=fps)
        for t, q in zip(times, qs):
            with anim.at_frame(vis, float(t * fps)) as frame:
                for k, (a, b) in enumerate(self._capsule_ends(q)):
                    node = frame[self.capsule_path(k)]
                    node["a"].set_property("position", "vector3", [float(x) for x in a])
                    node["b"].set_property("position", "vector3", [float(x) for x in b])
                    pos, rot, length = _cylinder_pose(a, b)
                    m = _matrix(pos, rot)
                    body = node["body"]
                    body.set_transform(m)
                    body.set_property("scale", "vector3", [1.0, max(length, 1e-9), 1.0])
        return anim

    def commands(self, result: Any = None, fps: float = 30.0, rate: Optional[float] = None,
                 loop: bool = True) -> List[Dict[str, Any]]:
        """The meshcat commands (lowered dicts) of :meth:`to_html`'s page."""
        return self._page(result, fps, rate, loop)[0]

    def _page(self, result: Any, fps: float, rate: Optional[float],
              loop: bool) -> Tuple[List[Dict[str, Any]], np.ndarray]:
        """The page's commands and the point its camera looks at."""
        vis = _recording_visualizer()
        self._load(vis)
        if result is None:
            q0 = np.asarray(self.robot.joint_limits, float).mean(axis=1)
            self._display(vis, q0)
            target = self._auto_camera(vis, [q0])
        else:
            times, qs = _motion(result, fps, rate)
            self._display(vis, qs[0])
            self._show_path(vis, qs)
            target = self._auto_camera(vis, qs[:: max(1, len(qs) // 20)])
            if len(times) > 1:
                anim = self._animation(vis, times, qs, fps)
                # Played once, the viewer keeps the last pose (clampWhenFinished).
                vis.set_animation(anim, play=True, repetitions=2**31 - 1 if loop else 1)
        return vis.window.commands, target

    def to_html(self, path: Any, result: Any = None, fps: float = 30.0,
                rate: Optional[float] = None, loop: bool = True,
                title: Optional[str] = None) -> pathlib.Path:
        """Writes a self-contained HTML page (meshcat's viewer inlined, no server, no
        network) with the obstacles, the robot and, given a result, its tool path and an
        autoplaying animation (``loop``: repeated) of the motion; ``page.html#t=1.5`` opens
        it paused at t = 1.5 s. See :meth:`play` for ``fps`` and ``rate``. Written
        atomically; returns the path."""
        cmds, target = self._page(result, fps, rate, loop)
        if title is None:
            title = f"pumaga: {self.robot.name}"
            if result is not None:
                title += (f", {result.method}, t_e = {result.duration:.3f} s"
                          if result.duration is not None
                          else f", {result.method}, {len(result.q)} configurations")
        return _write_page(path, cmds, title, target)


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#pumaga-title {{ position: absolute; left: 8px; top: 6px; font: 14px sans-serif;
  color: #222; pointer-events: none; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="pumaga-title">{title}</div>
<script>
{bundle}
</script>
<script id="pumaga-commands" type="application/json">{commands}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var cmds = JSON.parse(document.getElementById("pumaga-commands").textContent);
  for (var i = 0; i < cmds.length; i++) {{
    var s = atob(cmds[i]), b = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) b[j] = s.charCodeAt(j);
    viewer.handle_command_bytearray(b);
  }}
  var c = {target};  // z-up world -> three.js' y-up world
  viewer.controls.target.set(c[0], c[2], -c[1]);
  viewer.controls.update();
  // motion.html#t=1.5: the motion paused at t = 1.5 s.
  var m = /[#&]t=([0-9.eE+-]+)/.exec(location.hash);
  if (m && viewer.animator.actions.length) {{
    viewer.animator.pause();
    viewer.animator.seek(parseFloat(m[1]));
  }}
  if (viewer.gui) viewer.gui.close();
}})();
</script>
</body>
</html>
"""


def _write_page(path: Any, commands: List[Dict[str, Any]], title: str,
                target: Any = (0.0, 0.0, 0.0)) -> pathlib.Path:
    path = pathlib.Path(path)
    bundle = _bundle_path().read_text(encoding="utf-8")
    packed = [base64.b64encode(umsgpack.packb(c)).decode("ascii") for c in commands]
    text = _PAGE.format(title=html.escape(title), bundle=bundle, commands=json.dumps(packed),
                        target=json.dumps([float(x) for x in target]))
    directory = path.parent if str(path.parent) else pathlib.Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def to_html(path: Any, robot: Any, result: Any = None, scene: Any = None, fps: float = 30.0,
            rate: Optional[float] = None, loop: bool = True,
            title: Optional[str] = None) -> pathlib.Path:
    """Writes a self-contained HTML page of ``robot``'s capsules, ``scene``'s obstacles and,
    given a :class:`pumaga.Result`, its tool path and an autoplaying animation: a timed
    result in real time (keyframes every 1/fps s, the last at t_e), an untimed path at
    ``rate`` configurations per second (default: in 4 s); ``loop``: repeated. No meshcat
    server is started; the file is written atomically. Returns the path."""
    viewer = Viewer(robot, scene, vis=_recording_visualizer())
    return viewer.to_html(path, result, fps=fps, rate=rate, loop=loop, title=title)


def decode_page(path: Any) -> List[Dict[str, Any]]:
    """The meshcat commands embedded in a page written by :func:`to_html` (for tests and
    inspection)."""
    text = pathlib.Path(path).read_text(encoding="utf-8")
    start = text.index('<script id="pumaga-commands" type="application/json">')
    start = text.index(">", start) + 1
    end = text.index("</script>", start)
    return [umsgpack.unpackb(base64.b64decode(s)) for s in json.loads(text[start:end])]
