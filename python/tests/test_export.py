"""Export to a robot stack: joint names, the state at any time, exact controller periods,
ROS JointTrajectory fields, CSV and YAML files, results read back from JSON."""

import csv
import json

import numpy as np
import pytest

import pumaga

FAST_TIMING = {
    "samples_per_segment": 2,
    "ga": {"max_generations": 10},
    "refine_evaluations": 500,
    "topp_bound": False,
}


@pytest.fixture(scope="module")
def e1(repo):
    return pumaga.load_scenario(repo / "scenarios/thesis/example1_none.toml")


@pytest.fixture(scope="module")
def spline(e1):
    return pumaga.plan(e1, method="indirect", timing=FAST_TIMING)


@pytest.fixture(scope="module")
def topp(e1):
    return pumaga.plan(e1, method="indirect", timing={"interpolation": "topp"})


@pytest.fixture(scope="module")
def path(e1):
    return pumaga.plan(e1, method="path")


def test_joint_names(repo, e1, spline):
    assert pumaga.Robot.puma560().joint_names == [f"joint{i}" for i in range(1, 7)]
    assert e1.robot.joint_names == spline.joint_names
    ur5 = pumaga.Robot.from_urdf(
        str(repo / "crates/core/tests/data/ur5_primitives.urdf"), tip_link="tool0")
    assert ur5.joint_names == [
        "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
        "wrist_1_joint", "wrist_2_joint", "wrist_3_joint",
    ]


@pytest.mark.parametrize("dt", [0.008, 0.01, 0.001, 0.0333])
def test_sample_steps_exactly_dt_and_ends_at_t_e(spline, dt):
    s = spline.sample(dt)
    t, te = s["t"], spline.metrics["t_e"]
    steps = np.diff(t)
    np.testing.assert_allclose(steps[:-1], dt, rtol=0, atol=1e-12)
    assert 0 < steps[-1] <= dt * (1 + 1e-9)
    np.testing.assert_array_equal(t[:-1], np.arange(len(t) - 1) * dt)
    assert t[-1] == te
    np.testing.assert_allclose(s["q"][-1], spline.q[-1], atol=1e-9)


@pytest.mark.parametrize("which", ["spline", "topp"])
def test_evaluate_matches_samples_and_finite_differences(request, e1, which):
    r = request.getfixturevalue(which)
    te = r.metrics["t_e"]
    s = r.sample(0.01)
    e = r.evaluate(s["t"])
    for k in ("t", "q", "qd", "qdd", "tau", "power"):
        np.testing.assert_array_equal(e[k], s[k])
    # A number gives one state.
    one = r.evaluate(te / 3)
    assert one["q"].shape == (6,) and one["t"] == te / 3
    # Central differences.
    h = 1e-6
    ts = np.linspace(0.05, 0.95, 7) * te
    a, b, m = r.evaluate(ts - h), r.evaluate(ts + h), r.evaluate(ts)
    np.testing.assert_allclose((b["q"] - a["q"]) / (2 * h), m["qd"], atol=1e-5)
    np.testing.assert_allclose((b["qd"] - a["qd"]) / (2 * h), m["qdd"], atol=2e-3)
    # Torques by inverse dynamics.
    np.testing.assert_allclose(m["tau"][2], e1.robot.rnea(m["q"][2], m["qd"][2], m["qdd"][2]),
                               rtol=1e-9, atol=1e-9)
    # Ends: start and goal, at rest.
    ends = r.evaluate([0.0, te])
    np.testing.assert_allclose(ends["q"], r.q[[0, -1]], atol=1e-9)
    np.testing.assert_allclose(ends["qd"], 0, atol=1e-9)


def test_evaluate_errors(spline, path):
    te = spline.metrics["t_e"]
    with pytest.raises(ValueError, match=r"`t\[1\]`"):
        spline.evaluate([0.0, te * 1.01])
    with pytest.raises(ValueError, match="`t`"):
        spline.evaluate(-0.1)
    with pytest.raises(ValueError, match="`t`"):
        spline.evaluate([[0.0, 0.1]])
    with pytest.raises(ValueError, match="`t`"):
        spline.evaluate("soon")
    with pytest.raises(ValueError, match="untimed"):
        path.evaluate(0.0)
    with pytest.raises(ValueError, match="untimed"):
        path.to_joint_trajectory()


def test_to_joint_trajectory_has_the_ros_fields(spline):
    jt = spline.to_joint_trajectory(dt=0.008)
    assert jt["joint_names"] == spline.joint_names
    s = spline.sample(0.008)
    assert len(jt["points"]) == len(s["t"])
    for k in (0, 5, len(s["t"]) - 1):
        p = jt["points"][k]
        assert set(p) == {"positions", "velocities", "accelerations", "effort",
                          "time_from_start"}
        np.testing.assert_array_equal(p["positions"], s["q"][k])
        np.testing.assert_array_equal(p["velocities"], s["qd"][k])
        np.testing.assert_array_equal(p["accelerations"], s["qdd"][k])
        np.testing.assert_array_equal(p["effort"], s["tau"][k])
        d = p["time_from_start"]
        assert isinstance(d["sec"], int) and 0 <= d["nanosec"] < 10**9
        assert d["sec"] + d["nanosec"] * 1e-9 == pytest.approx(s["t"][k], abs=1e-9)
    assert jt["points"][1]["time_from_start"] == {"sec": 0, "nanosec": 8_000_000}
    json.dumps(jt)  # plain Python values
    names = [f"arm_{i}" for i in range(6)]
    assert spline.to_joint_trajectory(joint_names=names)["joint_names"] == names
    with pytest.raises(ValueError, match="joint_names"):
        spline.to_joint_trajectory(joint_names=["a"])
    with pytest.raises(ValueError, match="`dt`"):
        spline.to_joint_trajectory(dt=0)


def test_to_csv_and_to_yaml_files(spline, tmp_path):
    f = tmp_path / "trajectory.csv"
    spline.to_csv(f, dt=0.01)
    with open(f) as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    assert header[:2] == ["t", "q1"] and header[-1] == "power6" and len(header) == 31
    data = np.array(rows[1:], dtype=float)
    s = spline.sample(0.01)
    np.testing.assert_allclose(data[:, 0], s["t"], atol=1e-9)
    np.testing.assert_allclose(data[:, 1:7], s["q"], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(data[:, 19:25], s["tau"], rtol=1e-8, atol=1e-9)
    y = tmp_path / "trajectory.yaml"
    spline.to_yaml(y, dt=0.01)
    lines = y.read_text().splitlines()
    assert lines[0] == "joint_names: [" + ", ".join(f'"joint{i}"' for i in range(1, 7)) + "]"
    assert lines[1] == "points:"
    assert len(lines) == 2 + 5 * len(s["t"])
    assert lines[2].startswith("  - positions: [")
    assert lines[6] == "    time_from_start: {sec: 0, nanosec: 0}"
    assert lines[11] == "    time_from_start: {sec: 0, nanosec: 10000000}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trajectory.csv", "trajectory.yaml"]


@pytest.mark.parametrize("which", ["spline", "topp", "path"])
def test_results_read_back_from_json(request, e1, which, tmp_path):
    r = request.getfixturevalue(which)
    back = pumaga.Result.from_json(r.to_json(), robot=e1.robot)
    assert back.method == r.method and back.solved == r.solved
    np.testing.assert_array_equal(back.q, r.q)
    for k in ("d_s", "d_e", "t_e", "min_clearance", "n_configs"):
        assert back.metrics[k] == pytest.approx(r.metrics[k])
    assert back.verification == r.verification
    f = tmp_path / "result.json"
    f.write_text(r.to_json())
    loaded = pumaga.load_result(f, robot=e1.robot)
    assert loaded.to_json() == r.to_json()
    if r.t is None:
        return
    a, b = r.sample(0.01), loaded.sample(0.01)
    for k in ("t", "q", "qd", "qdd", "tau"):
        np.testing.assert_allclose(b[k], a[k], rtol=1e-9, atol=1e-9)
    # Without the robot: kinematic only.
    k = pumaga.load_result(f)
    assert k.sample(0.01)["tau"] is None
    np.testing.assert_allclose(k.sample(0.01)["q"], a["q"], rtol=1e-9, atol=1e-9)


def test_load_result_errors(tmp_path, e1, spline):
    with pytest.raises(FileNotFoundError):
        pumaga.load_result(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="bad.json"):
        pumaga.load_result(bad)
    bad.write_text('{"method": "teleport"}')
    with pytest.raises(ValueError, match="bad.json"):
        pumaga.load_result(bad)
    # A robot with another number of joints than the result.
    two = json.dumps({**json.loads(spline.to_json()), "q": [[0.0, 0.0], [0.1, 0.1]]})
    with pytest.raises(ValueError, match="`robot`"):
        pumaga.Result.from_json(two, robot=e1.robot)
