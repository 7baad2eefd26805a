"""pumaga.plan, pumaga.time_optimal and pumaga.Result: planning a scenario or a
robot/start/goal/scene, determinism, sampling against inverse dynamics, JSON, every error
path, progress callbacks, the GIL and Ctrl-C."""

import json
import math
import os
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import pumaga

# A quick timing configuration for the indirect method (the search is short; the result is
# still verified against every limit on a dense grid).
FAST_TIMING = {
    "samples_per_segment": 2,
    "ga": {"max_generations": 10},
    "refine_evaluations": 500,
    "topp_bound": False,
}


def names(arg):
    """The error message names the argument in backquotes."""
    return re.escape(f"`{arg}`")


@pytest.fixture(scope="module")
def e1(repo):
    return pumaga.load_scenario(repo / "scenarios/thesis/example1_none.toml")


@pytest.fixture(scope="module")
def e1_sphere(repo):
    return pumaga.load_scenario(repo / "scenarios/thesis/example1_sphere1.toml")


@pytest.fixture(scope="module")
def tse_wang(repo):
    return pumaga.load_scenario(repo / "scenarios/thesis/tse_wang.toml")


@pytest.fixture(scope="module")
def path_result(e1_sphere):
    return pumaga.plan(e1_sphere)


@pytest.fixture(scope="module")
def indirect_result(e1):
    return pumaga.plan(e1, method="indirect", timing=FAST_TIMING)


def polyline_lengths(robot, q, step=0.005):
    """d_s and d_e (eq. 3.6) of the joint-linear path through q, written independently:
    each step is cut into equal pieces so that no significant point moves more than `step`."""
    sig = robot.significant_points
    ds = de = 0.0
    for qa, qb in zip(q[:-1], q[1:]):
        pa, pb = robot.points(qa), robot.points(qb)
        chord = max(np.linalg.norm(pb[p] - pa[p]) for p in sig)
        # Curvature: sample finely enough, then measure.
        m = max(1, int(math.ceil(4 * chord / step)))
        prev = pa
        for k in range(1, m + 1):
            cur = robot.points(qa + (qb - qa) * k / m)
            ds += sum(np.linalg.norm(cur[p] - prev[p]) for p in sig)
            de += np.linalg.norm(cur[sig[-1]] - prev[sig[-1]])
            prev = cur
    return ds, de


# --- plan: path -----------------------------------------------------------------------


def test_plan_scenario_path(e1_sphere, path_result):
    r = path_result
    assert isinstance(r, pumaga.Result)
    assert r.solved and not r.interrupted and r.reason is None
    assert r.method == "path" and r.seed == e1_sphere.seed
    assert r.t is None and r.duration is None and r.interpolation is None
    n = r.metrics["n_configs"]
    assert r.q.shape == (n, 6) and n >= 2
    np.testing.assert_array_equal(r.q[0], e1_sphere.start)
    np.testing.assert_array_equal(r.q[-1], e1_sphere.goal)
    v = r.verification
    assert v["passed"] and v["collision_free"] and v["within_joint_limits"]
    assert v["endpoints_match"] and v["motion_check_steps"] >= n - 1
    robot, scene = e1_sphere.robot, e1_sphere.scene
    for q in r.q:
        assert robot.within_limits(q)
        # The reported minimum clearance is a lower bound of the clearance at every config.
        assert scene.clearance(robot, q) >= r.metrics["min_clearance"] - 1e-9
    for qa, qb in zip(r.q[:-1], r.q[1:]):
        assert scene.motion_is_free(robot, qa, qb)
    assert r.metrics["min_clearance"] > 0
    # d_s, d_e against an independent measurement of the same path.
    ds, de = polyline_lengths(robot, r.q)
    assert r.metrics["d_s"] == pytest.approx(ds, rel=2e-3)
    assert r.metrics["d_e"] == pytest.approx(de, rel=2e-3)
    # Thesis Table 3.3 (1 sphere): 3.8029 m; the off-grid refinement does better, but not
    # below the straight-line bound of DESIGN.md (3.6605 m, no obstacle reached).
    assert 3.66 < r.metrics["d_s"] < 3.85
    assert r.metrics["t_c"] > 0 and r.metrics["t_e"] is None
    # Convergence: one array per generation, one value per island, never worse.
    h = r.history
    assert len(h) >= 2 and all(x.shape == h[0].shape for x in h)
    best = [x.min() for x in h]
    assert all(b1 <= b0 + 1e-12 for b0, b1 in zip(best[:-1], best[1:]))
    assert "path" in repr(r) and "solved" in repr(r)


def test_plan_robot_form_equals_scenario(e1_sphere, path_result):
    s = e1_sphere
    r = pumaga.plan(s.robot, s.start, s.goal, s.scene, method="path", limits=s.limits,
                    seed=s.seed, **s.planner)
    np.testing.assert_array_equal(r.q, path_result.q)
    # And through a PlanningProblem.
    p = pumaga.PlanningProblem(s.robot, s.start, s.goal, s.scene)
    r2 = pumaga.plan(p, **s.planner)
    np.testing.assert_array_equal(r2.q, path_result.q)


def test_plan_determinism_seed_and_threads(e1):
    a = pumaga.plan(e1, seed=3, threads=1)
    b = pumaga.plan(e1, seed=3, threads=2)
    c = pumaga.plan(e1, seed=3)
    assert a.threads == 1 and b.threads == 2
    for r in (b, c):
        np.testing.assert_array_equal(r.q, a.q)
        assert r.metrics["d_s"] == a.metrics["d_s"]
        assert len(r.history) == len(a.history)
        for x, y in zip(r.history, a.history):
            np.testing.assert_array_equal(x, y)
    d = pumaga.plan(e1, seed=4)
    assert d.q.shape != a.q.shape or not np.array_equal(d.q, a.q)


def test_plan_params_override_scenario(e1):
    r = pumaga.plan(e1, path={"ga": {"max_generations": 5, "stall_generations": 100}})
    # Initial population + 5 generations.
    assert len(r.history) == 6
    assert r.solved


# --- plan: indirect and sampling -----------------------------------------------------


def test_plan_indirect(e1, indirect_result):
    r = indirect_result
    assert r.solved and r.method == "indirect"
    assert r.interpolation == "clamped_cubic"
    n = r.metrics["n_configs"]
    assert r.q.shape == (n, 6) and r.t.shape == (n,)
    assert r.t[0] == 0 and np.all(np.diff(r.t) > 0)
    assert r.metrics["t_e"] == pytest.approx(r.t[-1], rel=1e-12) == r.duration
    v = r.verification
    assert v["passed"] and v["limits"]["torque"]
    ratio = r.metrics["peak_torque_ratio"]
    assert ratio.shape == (6,) and np.all(ratio <= 1 + 1e-9) and ratio.max() > 0.5
    np.testing.assert_array_equal(r.q[0], e1.start)
    np.testing.assert_array_equal(r.q[-1], e1.goal)
    # Deterministic by seed, for any thread count (path GA and time-optimizer GA).
    r1 = pumaga.plan(e1, method="indirect", timing=FAST_TIMING, threads=1)
    assert r1.threads == 1
    np.testing.assert_array_equal(r1.q, r.q)
    np.testing.assert_array_equal(r1.t, r.t)


def test_sample_agrees_with_rnea(e1, indirect_result):
    r, robot = indirect_result, e1.robot
    dt = 0.01
    s = r.sample(dt)
    te = r.metrics["t_e"]
    n = math.ceil(te / dt) + 1
    assert s["t"].shape == (n,)
    for k in ("q", "qd", "qdd", "tau", "power"):
        assert s[k].shape == (n, 6), k
    assert s["t"][0] == 0 and s["t"][-1] == pytest.approx(te, rel=1e-12)
    assert np.all(np.diff(s["t"]) <= dt + 1e-12)
    np.testing.assert_allclose(s["q"][0], e1.start, atol=1e-12)
    np.testing.assert_allclose(s["q"][-1], e1.goal, atol=1e-9)
    np.testing.assert_allclose(s["qd"][[0, -1]], 0, atol=1e-9)
    # The spline passes through the knots at the knot times.
    fine = r.sample(te / 4000)
    vmax = abs(fine["qd"]).max()
    for tk, qk in zip(r.t, r.q):
        i = np.argmin(abs(fine["t"] - tk))
        assert np.max(abs(fine["q"][i] - qk)) <= abs(fine["t"][i] - tk) * vmax + 1e-9
    # Torques are the inverse dynamics of the sampled motion; power = τ q̇.
    for k in range(0, n, max(1, n // 25)):
        tau = robot.rnea(s["q"][k], s["qd"][k], s["qdd"][k])
        np.testing.assert_allclose(s["tau"][k], tau, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(s["power"], s["tau"] * s["qd"], rtol=1e-12, atol=1e-12)
    limit = e1.limits["torque"]
    assert np.all(abs(s["tau"]) <= limit * (1 + 1e-6))
    # q̇ is the derivative of q (central differences on a fine grid).
    f = r.sample(te / 40000)
    h = f["t"][1] - f["t"][0]
    fd = (f["q"][2:] - f["q"][:-2]) / (2 * h)
    np.testing.assert_allclose(fd, f["qd"][1:-1], atol=1e-4 * max(1, abs(f["qd"]).max()))


def test_sample_errors(path_result, indirect_result):
    for dt in (0, -0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match=names("dt")):
            indirect_result.sample(dt)
    for dt in ("x", None):
        with pytest.raises(TypeError, match=names("dt")):
            indirect_result.sample(dt)
    with pytest.raises(ValueError, match=names("dt")):
        indirect_result.sample(1e-12)  # too many samples
    with pytest.raises(ValueError, match="untimed"):
        path_result.sample(0.01)


# --- JSON ------------------------------------------------------------------------------


def test_to_json_round_trip(e1_sphere, path_result, indirect_result):
    for r in (path_result, indirect_result):
        d = json.loads(r.to_json())
        keys = ["scenario", "method", "seed", "threads", "solved", "interrupted", "reason",
                "metrics", "q", "t", "interpolation", "verification", "history"]
        # A timed result also records the end conditions of its spline.
        assert list(d) == keys + (["ends"] if r.t is not None else [])
        np.testing.assert_array_equal(np.array(d["q"]), r.q)
        assert d["method"] == r.method and d["solved"] == r.solved
        for k in ("d_s", "d_e", "t_c", "n_configs"):
            assert d["metrics"][k] == r.metrics[k]
        assert len(d["history"]) == len(r.history)
        assert json.loads(r.to_json(indent=None)) == d
    d = json.loads(path_result.to_json())
    assert d["scenario"]["name"] == e1_sphere.name
    assert d["scenario"]["echo"]["method"] == "path"
    assert d["t"] is None
    di = json.loads(indirect_result.to_json())
    np.testing.assert_array_equal(np.array(di["t"]), indirect_result.t)
    # Not from a scenario: no "scenario" key.
    s = e1_sphere
    r = pumaga.plan(s.robot, s.start, s.goal, s.scene, path={"ga": {"max_generations": 3}})
    assert "scenario" not in json.loads(r.to_json())


# --- failure ---------------------------------------------------------------------------

# The grid GA alone (no joint-space front end), unable to create a single path.
NO_PATH = {"front_end": False, "max_create_steps": 1, "workspace": {"max_extensions": 0}}


def test_no_solution_raises_planning_error(e1):
    with pytest.raises(pumaga.PlanningError, match="no path could be built") as info:
        pumaga.plan(e1, path=NO_PATH)
    r = info.value.result
    assert isinstance(r, pumaga.Result) and not r.solved
    assert issubclass(pumaga.PlanningError, Exception)


def test_no_solution_without_raising(e1):
    r = pumaga.plan(e1, path=NO_PATH, raise_on_failure=False)
    assert not r.solved and not r.interrupted
    assert "no path could be built" in r.reason
    assert r.q.shape == (0, 6)
    assert "unsolved" in repr(r)
    assert json.loads(r.to_json())["solved"] is False


# --- error paths -----------------------------------------------------------------------


def test_bad_method(e1):
    with pytest.raises(ValueError, match=names("method") + ".*available: path"):
        pumaga.plan(e1, method="rrt")
    with pytest.raises(TypeError, match=names("method")):
        pumaga.plan(e1, method=3)


@pytest.mark.parametrize(
    "params, key",
    [
        ({"path": {"max_generation": 3}}, "path.max_generation"),
        ({"pth": {"ga": {}}}, "pth"),
        ({"path": {"ga": {"max_generations": 3.5}}}, "path.ga.max_generations"),
        ({"path": {"ga": {"max_generations": -1}}}, "path.ga.max_generations"),
        ({"timing": {"ends": "free"}}, "timing.ends"),
        ({"timing": {"ga": {"populaton_size": 3}}}, "timing.ga.populaton_size"),
        ({"path": {"ga": {"population_size": 0}}}, "path.population_size"),
        ({"timing": {"preset": "fast"}}, "timing.preset"),
    ],
)
def test_bad_planner_params(e1, params, key):
    with pytest.raises(ValueError, match=names(key)):
        pumaga.plan(e1, **params)


def test_planner_params_of_the_wrong_type(e1):
    with pytest.raises(TypeError, match=names("path.refine")):
        pumaga.plan(e1, path={"refine": object()})


def test_planner_params_accept_numpy_and_none(e1):
    r = pumaga.plan(e1, path={"ga": {"max_generations": np.int64(4), "stall_generations": None},
                              "other_direction_weight": np.float64(0.05)})
    assert len(r.history) == 5


@pytest.mark.parametrize(
    "limits, arg",
    [
        ({"velocty": [1] * 6}, "limits"),
        ({"torque": [1] * 5}, "limits.torque"),
        ({"torque": [1, 1, -1, 1, 1, 1]}, "limits.torque[2]"),
        ({"energy": "x"}, "limits.energy"),
        ([1, 2, 3], "limits"),
    ],
)
def test_bad_limits(e1, limits, arg):
    # Values out of range: ValueError; values of the wrong type (a list for the dict, a
    # string for a number): TypeError.
    error = TypeError if limits == [1, 2, 3] or "energy" in limits else ValueError
    with pytest.raises(error, match=names(arg)):
        pumaga.plan(e1, limits=limits)
    with pytest.raises(error, match=names(arg)):
        pumaga.plan(e1.robot, e1.start, e1.goal, limits=limits)


def test_bad_configurations(e1):
    robot, s, g = e1.robot, e1.start, e1.goal
    with pytest.raises(ValueError, match=names("start")):
        pumaga.plan(robot, s[:5], g)
    with pytest.raises(ValueError, match=names("goal")):
        pumaga.plan(robot, s, np.zeros(7))
    bad = s.copy()
    bad[2] = np.nan
    with pytest.raises(ValueError, match=names("start[2]")):
        pumaga.plan(robot, bad, g)
    out = g.copy()
    out[1] = 10.0
    with pytest.raises(ValueError, match=names("goal[1]") + ".*outside the limits"):
        pumaga.plan(robot, s, out)
    # An obstacle around the start's tool point.
    tool = robot.points(s)["g4"]
    scene = pumaga.Scene(spheres=[[*tool, 0.1]])
    with pytest.raises(ValueError, match=names("start")):
        pumaga.plan(robot, s, g, scene)
    with pytest.raises(ValueError, match=names("start")):
        pumaga.plan(robot, goal=g)
    with pytest.raises(TypeError, match=names("scene")):
        pumaga.plan(robot, s, g, scene=[[0, 0, 0, 1]])


def test_bad_run_arguments(e1):
    # Values of the right type out of range: ValueError; values of the wrong type: TypeError.
    for kw, arg, error in [
        ({"seed": -1}, "seed", ValueError),
        ({"seed": "1"}, "seed", TypeError),
        ({"seed": True}, "seed", TypeError),
        ({"threads": 0}, "threads", ValueError),
        ({"threads": 1.5}, "threads", TypeError),
        ({"time_budget": -1.0}, "time_budget", ValueError),
        ({"time_budget": float("nan")}, "time_budget", ValueError),
        ({"time_budget": "10 s"}, "time_budget", TypeError),
        ({"progress": "yes"}, "progress", TypeError),
        ({"limits": [1.0] * 6}, "limits", TypeError),
        ({"clearance": "wide"}, "clearance", TypeError),
        ({"knots": [[0, 0]]}, "knots", ValueError),
        ({"start": e1.start}, "start", ValueError),
    ]:
        with pytest.raises(error, match=names(arg)):
            pumaga.plan(e1, **kw)
    with pytest.raises(TypeError, match=names("target")):
        pumaga.plan("scenarios/default.toml")


def test_time_budget(e1):
    r = pumaga.plan(e1, time_budget=30.0)
    assert r.solved


# --- progress, GIL, Ctrl-C -------------------------------------------------------------


def test_progress_callable(e1):
    calls = []
    r = pumaga.plan(e1, progress=lambda g, best: calls.append((g, best)))
    assert calls and calls[0][0] == 0
    gens = [c[0] for c in calls]
    assert gens == sorted(gens) and gens[-1] == len(r.history) - 1
    bests = [c[1] for c in calls]
    assert all(b1 <= b0 for b0, b1 in zip(bests[:-1], bests[1:]))
    assert bests[-1] == pytest.approx(min(h.min() for h in r.history))


def test_progress_exception_stops_the_run(e1):
    class Stop(Exception):
        pass

    calls = []

    def cb(g, best):
        calls.append(g)
        if g >= 3:
            raise Stop("enough")

    t0 = time.perf_counter()
    with pytest.raises(Stop, match="enough") as info:
        pumaga.plan(e1, progress=cb, path={"ga": {"max_generations": 100000,
                                                  "stall_generations": 100000}})
    assert time.perf_counter() - t0 < 10
    assert calls[-1] == 3  # not called again after the exception
    assert info.value.result.interrupted


def test_progress_true_prints_to_stderr(e1, capsys):
    pumaga.plan(e1, progress=True)
    err = capsys.readouterr().err
    assert re.search(r"pumaga: path +generation +0 +best \d", err)


def test_gil_released_while_planning(e1):
    ticks = []
    done = threading.Event()

    def work():
        pumaga.plan(e1, path={"ga": {"max_generations": 300, "stall_generations": 1000}})
        done.set()

    th = threading.Thread(target=work)
    th.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0.005)
    th.join()
    # The main thread kept running Python code while the plan ran.
    assert len(ticks) >= 10


def sigint_when(script, scenario, cwd, ready):
    """Runs `script` (argv[1] = scenario) in a fresh interpreter, sends SIGINT once a line of
    its standard error satisfies `ready`, and returns (stdout, stderr, seconds to exit)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(script), str(scenario)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(cwd),
    )
    try:
        seen = []
        while True:
            line = proc.stderr.readline()
            assert line, "".join(seen)
            seen.append(line)
            if ready(line):
                break
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        elapsed = time.perf_counter() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "KeyboardInterrupt" in err, err
    assert "finished" not in out
    assert proc.returncode != 0
    print("SIGINT to exit", elapsed)
    return out, err, elapsed


def test_ctrl_c_raises_keyboard_interrupt(repo, tmp_path):
    script = """
        import sys, pumaga
        s = pumaga.load_scenario(sys.argv[1])
        try:
            pumaga.plan(s, method="path", progress=True,
                        path={"ga": {"max_generations": 10**6, "stall_generations": 10**6}})
        except KeyboardInterrupt as e:
            print("interrupted", e.result.interrupted, flush=True)
            raise
        print("finished", flush=True)
        """
    # The first progress line: the GA is running.
    out, _, elapsed = sigint_when(script, repo / "scenarios/thesis/example3.toml", tmp_path,
                                  lambda line: re.match(r"pumaga: \w+ +generation", line))
    assert "interrupted True" in out
    assert elapsed < 2.0, elapsed


def test_ctrl_c_in_the_time_optimizer_stops_within_a_second(tmp_path):
    """Ctrl-C after the path search, while `indirect` times the path: KeyboardInterrupt within
    a second or two, carrying the complete path with the timing found so far, interrupted."""
    scenario = tmp_path / "free.toml"
    scenario.write_text(textwrap.dedent(
        """
        name = "free"
        method = "indirect"
        seed = 0
        units = { angle = "deg", length = "m" }
        [robot]
        builtin = "puma560"
        [start]
        q = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]
        [goal]
        q = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]
        [planner.timing]
        interpolation = "clamped_cubic"   # the GA time optimizer (TOPP-RA takes no time)
        """
    ))
    script = """
        import sys, pumaga
        s = pumaga.load_scenario(sys.argv[1])
        try:
            pumaga.plan(s, progress=True,
                        timing={"ga": {"max_generations": 10**6, "stall_generations": 10**6}})
        except KeyboardInterrupt as e:
            r = e.result
            print("interrupted", r.interrupted, len(r.q), r.metrics["t_e"] > 0, flush=True)
            raise
        print("finished", flush=True)
        """
    out, _, elapsed = sigint_when(script, scenario, tmp_path,
                                  lambda line: line.startswith("pumaga: timing"))
    words = out.split()
    assert words[:2] == ["interrupted", "True"], out
    assert int(words[2]) >= 2 and words[3] == "True", out
    assert elapsed < 2.0, elapsed


# --- time_optimal ----------------------------------------------------------------------


def check_kinematic_limits(r, limits, rtol=1e-6):
    s = r.sample(r.metrics["t_e"] / 20000)
    assert np.all(abs(s["qd"]) <= limits["velocity"] * (1 + rtol))
    assert np.all(abs(s["qdd"]) <= limits["acceleration"] * (1 + rtol))
    h = s["t"][1] - s["t"][0]
    jerk = np.diff(s["qdd"], axis=0) / h
    assert np.all(abs(jerk) <= limits["jerk"] * (1 + 1e-3))
    # Some limit is active (minimum time).
    ratio = max(
        (abs(s["qd"]) / limits["velocity"]).max(),
        (abs(s["qdd"]) / limits["acceleration"]).max(),
        (abs(jerk) / limits["jerk"]).max(),
    )
    assert ratio > 0.99
    return s


def test_time_optimal_tse_wang(tse_wang):
    knots, limits = tse_wang.knots, tse_wang.limits
    assert knots.shape == (10, 6)
    r = pumaga.time_optimal(knots, limits)
    assert r.solved and r.method == "timing"
    np.testing.assert_array_equal(r.q, knots)
    te = r.metrics["t_e"]
    # Thesis Table 3.10: 17.706 s; a gradient NLP on the same spline finds 17.23 s (DESIGN.md).
    assert 17.2 < te <= 17.706
    assert r.t.shape == (10,) and r.t[-1] == pytest.approx(te)
    assert r.metrics["d_s"] is None and r.metrics["min_clearance"] is None
    v = r.verification
    assert v["limits"] == {"velocity": True, "acceleration": True, "jerk": True}
    assert v["passed"] and v["collision_free"] is None
    s = check_kinematic_limits(r, limits)
    assert s["tau"] is None and s["power"] is None
    np.testing.assert_allclose(s["q"][0], knots[0], atol=1e-12)
    np.testing.assert_allclose(s["q"][-1], knots[-1], atol=1e-9)
    assert json.loads(r.to_json())["verification"]["collision_free"] is None
    # With the robot: the same timing (kinematic limits only), verified and with torques.
    # The robot also bounds every joint's position range along the spline (a constraint the
    # knots alone do not have), so the optimum may differ in the last digits.
    rr = pumaga.time_optimal(knots, limits, robot=tse_wang.robot)
    assert rr.metrics["t_e"] == pytest.approx(te, rel=1e-5)
    qs = rr.sample(0.001)["q"]
    lim = tse_wang.robot.joint_limits
    assert np.all(qs >= lim[:, 0] - 1e-12) and np.all(qs <= lim[:, 1] + 1e-12)
    assert rr.verification["collision_free"] and rr.metrics["d_s"] > 0
    sr = rr.sample(0.05)
    k = len(sr["t"]) // 3
    np.testing.assert_allclose(sr["tau"][k], tse_wang.robot.rnea(sr["q"][k], sr["qd"][k],
                                                                  sr["qdd"][k]), rtol=1e-9)
    # The scenario (method "timing", with its robot) gives the same as with the robot.
    rs = pumaga.plan(tse_wang)
    assert rs.metrics["t_e"] == rr.metrics["t_e"]
    # Deterministic by seed, independent of threads.
    r1 = pumaga.time_optimal(knots, limits, seed=0, threads=1)
    assert r1.metrics["t_e"] == te


def test_time_optimal_zero_velocity_acceleration_ends(tse_wang):
    r = pumaga.time_optimal(tse_wang.knots, tse_wang.limits,
                            timing={"ends": "zero_velocity_acceleration"})
    assert r.solved
    s = check_kinematic_limits(r, tse_wang.limits)
    np.testing.assert_allclose(s["qdd"][[0, -1]], 0, atol=1e-9)
    np.testing.assert_allclose(s["qd"][[0, -1]], 0, atol=1e-9)


def test_time_optimal_errors(tse_wang):
    knots, limits = tse_wang.knots, tse_wang.limits
    with pytest.raises(ValueError, match=names("robot")):
        pumaga.time_optimal(knots, limits, method="topp")
    with pytest.raises(ValueError, match=names("method")):
        pumaga.time_optimal(knots, limits, method="nlp")
    with pytest.raises(ValueError, match=names("q_knots")):
        pumaga.time_optimal(knots[:1], limits)
    with pytest.raises(ValueError, match=names("q_knots")):
        pumaga.time_optimal(knots[:, :5], limits, robot=tse_wang.robot)
    with pytest.raises(ValueError, match=names("q_knots[3][1]")):
        k = knots.copy()
        k[3, 1] = np.nan
        pumaga.time_optimal(k, limits)
    with pytest.raises(ValueError, match=names("limits")):
        pumaga.time_optimal(knots)
    with pytest.raises(ValueError, match=names("robot")):
        pumaga.time_optimal(knots, {"torque": [100.0] * 6})
    with pytest.raises(ValueError, match=names("path")):
        pumaga.time_optimal(knots, limits, path={})
    with pytest.raises(ValueError, match=names("timing.refine_starts")):
        pumaga.time_optimal(knots, limits, timing={"refine_starts": "x"})
    with pytest.raises(TypeError, match=names("robot")):
        pumaga.time_optimal(knots, limits, robot="puma")


def test_time_optimal_topp_on_example1_line():
    """TOPP-RA of Example 1's joint-space straight line under the Puma's torque limits:
    0.868 s by an independent TOPP-RA implementation (DESIGN.md); the spline GA is slower."""
    robot = pumaga.Robot.puma560()
    start = np.radians([59.09, -145.38, 13.03, 1.13, 31.68, 0.0])
    goal = np.radians([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0])
    knots = np.linspace(start, goal, 5)
    r = pumaga.time_optimal(knots, robot=robot, method="topp")
    assert r.solved and r.interpolation == "topp"
    assert abs(r.metrics["t_e"] - 0.868) <= 0.02 * 0.868
    s = r.sample(0.002)
    limits = np.array([140, 180, 140, 80, 80, 40.0])
    assert np.all(np.abs(s["tau"]) <= limits * (1 + 1e-6))
    np.testing.assert_allclose(s["q"][0], start, atol=1e-9)
    np.testing.assert_allclose(s["q"][-1], goal, atol=1e-9)
    ga = pumaga.time_optimal(knots, robot=robot, method="spline-ga")
    assert ga.metrics["t_e"] >= r.metrics["t_e"] * (1 - 1e-3)


def test_rrt_connect_any_start_and_goal():
    robot = pumaga.Robot.puma560()
    start = np.radians([59.09, -145.38, 13.03, 1.13, 31.68, 0.0])
    goal = np.radians([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0])
    scene = pumaga.Scene(spheres=[[-0.85, -0.40, 0.50, 0.15]])
    r = pumaga.plan(robot, start, goal, scene, method="rrt_connect", seed=3, rrt={"attempts": 3})
    assert r.solved and r.method == "rrt_connect"
    assert r.verification["collision_free"]
    assert np.allclose(r.q[0], start) and np.allclose(r.q[-1], goal)
    assert 0.0 <= r.metrics["t_first"] <= r.metrics["t_c"]
    again = pumaga.plan(robot, start, goal, scene, method="rrt_connect", seed=3, rrt={"attempts": 3},
                        threads=1)
    assert np.array_equal(r.q, again.q)
    with pytest.raises(ValueError, match="rrt.attempts"):
        pumaga.plan(robot, start, goal, scene, method="rrt_connect", rrt={"attempts": 0})


# --- clearance margin ------------------------------------------------------------------


def test_clearance_margin_is_kept(repo):
    s = pumaga.load_scenario(repo / "scenarios/thesis/example1_cyl3.toml")
    robot, scene = s.robot, s.scene
    room = min(scene.clearance(robot, q) for q in (s.start, s.goal))
    room = min(room, 0.5 * min(robot.self_clearance(q) for q in (s.start, s.goal)))
    free = pumaga.plan(s, method="rrt_connect")
    margin = 0.6 * room
    for r in (pumaga.plan(s, method="rrt_connect", clearance=margin),
              pumaga.plan(s, method="rrt_connect", limits={**s.limits, "clearance": margin})):
        assert r.solved and r.metrics["min_clearance"] >= margin
        # Independently: the unpadded robot along the joint-linear path, densely sampled.
        least = min(scene.clearance(robot, a + u * (b - a))
                    for a, b in zip(r.q[:-1], r.q[1:]) for u in np.linspace(0, 1, 101))
        assert least >= margin - 1e-6, (least, margin)
    assert free.metrics["min_clearance"] < margin  # the margin changed the plan
    with pytest.raises(ValueError, match=names("clearance")):
        pumaga.plan(s, method="rrt_connect", clearance=2 * room)
    with pytest.raises(TypeError, match=names("clearance")):
        pumaga.plan(s, method="rrt_connect", clearance="wide")
    with pytest.raises(ValueError, match=names("limits.clearance")):
        pumaga.plan(s, method="rrt_connect", limits={"clearance": -1.0})
