"""The meshcat viewer (pumaga.viz), its static HTML page and `python -m pumaga.view`; the page
is opened in a headless Chromium (WebGL by SwiftShader) where one is installed."""

import importlib.util
import json
import os
import re
import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest

import pumaga

if importlib.util.find_spec("meshcat") is None:  # pragma: no cover - without meshcat
    pytest.skip("meshcat is not installed (pip install 'pumaga[viz]'): viewer not tested",
                allow_module_level=True)

from pumaga import viz  # noqa: E402

QA = np.radians([59.09, -145.38, 13.03, 1.13, 31.68, 0])
QB = np.radians([-34.65, -169.14, 58.56, 0, 15.78, 0])
LIMITS = {"velocity": np.full(6, 1.5), "acceleration": np.full(6, 3.0)}


@pytest.fixture(scope="module")
def robot():
    return pumaga.Robot.puma560()


@pytest.fixture(scope="module")
def scene():
    # One obstacle of every kind, all out of the arm's way of QA -> QB.
    return pumaga.Scene(
        spheres=[[-0.85, -0.40, 0.50, 0.15]],
        capsules=[[0.6, -0.8, 0.0, 0.6, -0.8, 0.5, 0.05]],
        plates=[{"corners": [[-1, 1, 0], [-1, 1.4, 0], [-1, 1.4, 0.4], [-1, 1, 0.4]]}],
        boxes=[{"center": [0.8, 0.8, -0.3], "half_extents": [0.1, 0.1, 0.1]}],
        meshes=[{"vertices": [[1, -1, 1], [1.2, -1, 1], [1, -0.8, 1], [1, -1, 1.2]],
                 "triangles": [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]}],
        convex_hulls=[{"points": [[-1, -1, -0.5], [-0.8, -1, -0.5], [-1, -0.8, -0.5],
                                  [-1, -1, -0.3], [-0.9, -0.9, -0.4]]}],
    )


@pytest.fixture(scope="module")
def timed(robot):
    knots = [QA + s * (QB - QA) for s in np.linspace(0, 1, 5)]
    return pumaga.time_optimal(knots, LIMITS, robot=robot)


@pytest.fixture(scope="module")
def path_result(robot):
    sc = pumaga.Scene(spheres=[[-0.85, -0.40, 0.50, 0.15]])
    return pumaga.plan(robot, QA, QB, sc, method="path", seed=0)


def _groups(cmds, under):
    """Names of the groups directly under `under` that get a set_object."""
    prefix = f"/meshcat/{viz.PREFIX}/{under}/"
    return {c["path"][len(prefix):].split("/")[0] for c in cmds
            if c["type"] == "set_object" and c["path"].startswith(prefix)}


def _animation(cmds):
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1
    return anims[0]


def test_import_pumaga_does_not_load_meshcat():
    code = "import sys, pumaga; pumaga.Robot.puma560(); print('meshcat' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_html_is_self_contained(tmp_path, robot, scene, timed):
    out = viz.to_html(tmp_path / "motion.html", robot, timed, scene=scene)
    assert out == tmp_path / "motion.html"
    text = out.read_text(encoding="utf-8")
    # No script, style or image loaded from anywhere: no src= / href= at all, no fetch.
    assert not re.search(r"<script[^>]*\bsrc\s*=", text, re.I)
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text, re.I)
    assert "fetch(" not in text.split("<script>")[-1]
    # meshcat's three.js viewer bundle, inlined.
    bundle = viz._bundle_path().read_text(encoding="utf-8")
    assert len(bundle) > 100_000 and bundle in text
    assert "new MeshCat.Viewer(" in text
    # Atomic write: nothing left beside the page.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.html"]


def test_page_has_one_object_per_capsule_and_obstacle(tmp_path, robot, scene, timed):
    out = viz.to_html(tmp_path / "m.html", robot, timed, scene=scene)
    cmds = viz.decode_page(out)
    assert _groups(cmds, "robot") == {f"capsule_{k}" for k in range(len(robot.segments))}
    assert _groups(cmds, "obstacles") == {f"obstacle_{i}" for i in range(len(scene))}
    assert len(scene) == 6
    # Each capsule: two end spheres of its radius and a cylinder of its radius.
    objects = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    for k, (_, _, r) in enumerate(robot.segments):
        base = f"/meshcat/{viz.PREFIX}/robot/capsule_{k}"
        for end in ("a", "b"):
            (geom,) = objects[f"{base}/{end}"]["geometries"]
            assert geom["type"] == "SphereGeometry" and geom["radius"] == pytest.approx(r)
            assert objects[f"{base}/{end}"]["materials"][0]["color"] == viz.ROBOT_COLOR
        (geom,) = objects[f"{base}/body"]["geometries"]
        assert geom["type"] == "CylinderGeometry" and geom["radiusTop"] == pytest.approx(r)
    # The obstacles in their colour; the sphere where the scene has it.
    obst = f"/meshcat/{viz.PREFIX}/obstacles/obstacle_0"
    assert objects[obst]["geometries"][0]["radius"] == pytest.approx(0.15)
    assert objects[obst]["materials"][0]["color"] == viz.OBSTACLE_COLOR
    m = next(c for c in cmds if c["type"] == "set_transform" and c["path"] == obst)["matrix"]
    np.testing.assert_allclose(np.reshape(m, (4, 4)).T[:3, 3], [-0.85, -0.40, 0.50])
    # The tool path: a line through the tool positions, from the start to the goal.
    line = objects[f"/meshcat/{viz.PREFIX}/tool_path"]
    assert line["object"]["type"] == "Line"
    pos = np.frombuffer(line["geometries"][0]["data"]["attributes"]["position"]["array"].data,
                        np.float32).reshape(-1, 3)
    np.testing.assert_allclose(pos[0], robot.fk(QA)[:3, 3], atol=1e-5)
    np.testing.assert_allclose(pos[-1], robot.fk(QB)[:3, 3], atol=1e-5)


def test_animation_times_match_the_result(tmp_path, robot, timed, path_result):
    te = timed.duration
    assert te > 0.3
    anim = _animation(viz.decode_page(viz.to_html(tmp_path / "t.html", robot, timed, fps=25)))
    assert anim["options"]["play"] is True
    clips = anim["animations"]
    # A clip per moving node: the two ends and the body of every capsule.
    assert len(clips) == 3 * len(robot.segments)
    for c in clips:
        times = [k["time"] / c["clip"]["fps"] for t in c["clip"]["tracks"] for k in t["keys"]]
        assert min(times) == 0 and max(times) == pytest.approx(te, rel=1e-12)
        steps = np.diff(sorted(set(times)))
        assert np.all(steps <= 1 / 25 + 1e-9)
    # The end of capsule 0 is where the robot puts it at t = 0 and t_e.
    a, _, _ = robot.segments[0]
    clip = next(c for c in clips if c["path"].endswith("robot/capsule_0/a"))["clip"]
    (track,) = [t for t in clip["tracks"] if t["name"] == ".position"]
    np.testing.assert_allclose(track["keys"][0]["value"], robot.points(QA)[a], atol=1e-9)
    np.testing.assert_allclose(track["keys"][-1]["value"], robot.points(QB)[a], atol=1e-9)
    # An untimed path: its configurations at `rate` per second.
    n = len(path_result.q)
    anim = _animation(viz.decode_page(
        viz.to_html(tmp_path / "p.html", robot, path_result, rate=20.0, fps=30)))
    ends = [k["time"] / c["clip"]["fps"] for c in anim["animations"]
            for t in c["clip"]["tracks"] for k in t["keys"]]
    assert max(ends) == pytest.approx((n - 1) / 20.0)
    # Default: the whole path in PATH_SECONDS.
    anim = _animation(viz.decode_page(viz.to_html(tmp_path / "p.html", robot, path_result)))
    ends = [k["time"] / c["clip"]["fps"] for c in anim["animations"]
            for t in c["clip"]["tracks"] for k in t["keys"]]
    assert max(ends) == pytest.approx(viz.PATH_SECONDS)


def test_bad_input_keeps_the_old_page(tmp_path, robot):
    out = tmp_path / "m.html"
    viz.to_html(out, robot)
    before = out.read_bytes()
    empty = pumaga.Result.from_json(json.dumps({**json.loads(_path_json(robot)), "q": []}))
    with pytest.raises(ValueError, match="result"):
        viz.to_html(out, robot, empty)
    with pytest.raises(ValueError, match="fps"):
        viz.to_html(out, robot, fps=0, result=pumaga.Result.from_json(_path_json(robot)))
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.html"]


def _path_json(robot):
    return pumaga.plan(robot, QA, QB, method="path", seed=0).to_json()


def test_viewer_display_and_play_send_the_capsule_poses(robot, scene, timed):
    vis = viz._recording_visualizer()
    v = viz.Viewer(robot, scene, vis=vis)
    vis.window.commands.clear()
    v.display(QB)
    tf = {c["path"]: np.reshape(c["matrix"], (4, 4)).T for c in vis.window.commands}
    pts = robot.points(QB)
    for k, (a, b, _) in enumerate(robot.segments):
        base = f"/meshcat/{viz.PREFIX}/robot/capsule_{k}"
        np.testing.assert_allclose(tf[f"{base}/a"][:3, 3], pts[a], atol=1e-12)
        np.testing.assert_allclose(tf[f"{base}/b"][:3, 3], pts[b], atol=1e-12)
        body = tf[f"{base}/body"]
        np.testing.assert_allclose(body[:3, 3], (pts[a] + pts[b]) / 2, atol=1e-12)
        # The unit cylinder's axis (y) stretched from a to b.
        np.testing.assert_allclose(np.abs(body[:3, 1] @ (pts[b] - pts[a])),
                                   np.linalg.norm(pts[b] - pts[a]) ** 2, atol=1e-9)
    vis.window.commands.clear()
    v.play(timed, speed=50.0, fps=20)
    frames = sum(c["path"].endswith("capsule_0/a") for c in vis.window.commands)
    assert frames == int(np.ceil(timed.duration * 20 - 1e-9)) + 1
    last = [c for c in vis.window.commands if c["path"].endswith("capsule_0/a")][-1]
    np.testing.assert_allclose(np.reshape(last["matrix"], (4, 4)).T[:3, 3],
                               pts[robot.segments[0][0]], atol=1e-9)
    tool = v.show_path(timed)
    np.testing.assert_allclose(tool[-1], robot.fk(QB)[:3, 3], atol=1e-12)


# --- python -m pumaga.view ------------------------------------------------------------------


def _view(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "pumaga.view", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=120)


def test_view_cli_writes_the_page(tmp_path, repo, robot):
    scenario = repo / "scenarios" / "thesis" / "example1_sphere1.toml"
    sc = pumaga.load_scenario(scenario)
    res = pumaga.plan(sc.robot, sc.start, sc.goal, sc.scene, method="path", seed=0)
    (tmp_path / "result.json").write_text(res.to_json())
    out = tmp_path / "motion.html"
    p = _view(tmp_path / "result.json", scenario, "-o", out)
    assert p.returncode == 0, p.stderr
    cmds = viz.decode_page(out)
    assert _groups(cmds, "obstacles") == {"obstacle_0"}
    assert _groups(cmds, "robot") == {f"capsule_{k}" for k in range(len(robot.segments))}
    _animation(cmds)


def test_view_cli_rejects_bad_input_with_exit_code_2(tmp_path, repo):
    scenario = repo / "scenarios" / "thesis" / "example1_sphere1.toml"
    p = _view(tmp_path / "missing.json", scenario)
    assert p.returncode == 2 and "result file not found" in p.stderr
    (tmp_path / "bad.json").write_text("{not json")
    p = _view(tmp_path / "bad.json", scenario)
    assert p.returncode == 2 and "bad.json" in p.stderr
    p = _view(tmp_path / "bad.json", tmp_path / "nope.toml")
    assert p.returncode == 2 and "scenario file not found" in p.stderr
    assert not list(tmp_path.glob("*.html"))


# --- the page in a headless browser ---------------------------------------------------------


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        exe = shutil.which(name)
        if exe:
            return exe
    return None


def _screenshots(exe, tmp_path, jobs, size=(480, 360)):
    """Screenshots (PNG paths) of pages (URLs) after their virtual-time budgets (ms), the
    browsers run in parallel, each tried twice. WebGL by SwiftShader (no GPU)."""

    def start(k, url, budget, attempt):
        png = tmp_path / f"shot{k}.png"
        cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
               "--enable-unsafe-swiftshader", "--hide-scrollbars", "--no-first-run",
               "--disable-extensions", "--disable-background-networking",
               f"--user-data-dir={tmp_path / f'profile{k}-{attempt}'}",
               f"--window-size={size[0]},{size[1]}", f"--virtual-time-budget={budget}",
               f"--screenshot={png}", url]
        return png, subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     start_new_session=True)

    procs = [start(k, url, budget, 0) for k, (url, budget) in enumerate(jobs)]
    shots = []
    for k, (png, proc) in enumerate(procs):
        for attempt in (1, 2):
            try:
                _, err = proc.communicate(timeout=25)
                break
            except subprocess.TimeoutExpired:
                # Headless Chromium now and then hangs instead of taking its screenshot.
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
                if attempt == 2:
                    pytest.fail(f"{png.name}: the browser did not finish in 25 s, twice")
                png, proc = start(k, *jobs[k], attempt)
        assert png.is_file(), f"no screenshot: {err.decode(errors='replace')[-2000:]}"
        shots.append(png)
    return shots


def _masks(png):
    """Pixels in the robot's colour (tab:blue) and in the obstacles' (tab:red)."""
    from PIL import Image

    hsv = np.asarray(Image.open(png).convert("RGB").convert("HSV"), float)
    h, s, v = hsv[..., 0] * 360 / 255, hsv[..., 1] / 255, hsv[..., 2] / 255
    vivid = (s > 0.45) & (v > 0.25)
    return vivid & (h > 190) & (h < 222), vivid & ((h < 12) | (h > 348))


def test_page_renders_robot_and_obstacles_and_moves_in_a_browser(tmp_path, robot, timed):
    exe = _chromium()
    if exe is None:
        pytest.skip("no chromium / chromium-browser / google-chrome on PATH: page not rendered "
                    "(apt-get install chromium)")
    sc = pumaga.Scene(spheres=[[-0.85, -0.40, 0.50, 0.15]])
    page = viz.to_html(tmp_path / "motion.html", robot, timed, scene=sc, loop=False)
    # The same page (camera, background, grid) without the robot, obstacles and motion.
    cmds, target = viz.Viewer(robot, sc, vis=viz._recording_visualizer())._page(
        timed, 30.0, None, False)
    bare = [c for c in cmds if not c["path"].startswith(f"/meshcat/{viz.PREFIX}")
            and c["type"] != "set_animation"]
    empty = viz._write_page(tmp_path / "empty.html", bare, "empty", target)
    # The start (the page opened paused at t = 0), and the page left to play for 3 s of
    # virtual time (the motion, played once, has ended: t_e < 2.5 s).
    assert timed.duration < 2.5
    early, late, background = _screenshots(
        exe, tmp_path, [(page.as_uri() + "#t=0", 400), (page.as_uri(), 3000),
                        (empty.as_uri(), 400)])
    blue0, red0 = _masks(background)
    assert blue0.sum() < 20 and red0.sum() < 20, "the bare page has robot/obstacle colours"
    blue1, red1 = _masks(early)
    blue2, red2 = _masks(late)
    assert blue1.sum() > 500, (f"robot not visible early ({blue1.sum()} px): WebGL did not "
                               f"render? see {early}")
    assert red1.sum() > 500, f"obstacle not visible ({red1.sum()} px), see {early}"
    assert blue2.sum() > 500 and red2.sum() > 500
    # The arm moved: its pixels differ, the obstacle stayed where it was.
    moved = (blue1 ^ blue2).sum() / max(blue1.sum(), blue2.sum())
    assert moved > 0.5, f"the arm did not move ({moved:.2f}), see {early}, {late}"
    assert (red1 ^ red2).sum() / red1.sum() < 0.2
    # The obstacle is to the left of the arm's start (x = -0.85 m, seen from +x -y).
    assert np.nonzero(red1)[1].mean() < np.nonzero(blue1)[1].mean()
