"""Pickling of every class (exact round trips) and the batch forms of fk, ik, rnea and
clearance, checked row by row against the single-configuration calls."""

import copy
import json
import pickle

import numpy as np
import pytest

import pumaga

DEG = np.pi / 180.0


def puma_configs(n, seed=0):
    """n configurations inside the middle half of the Puma's joint ranges."""
    lim = pumaga.Robot.puma560().joint_limits
    mid, half = lim.mean(axis=1), (lim[:, 1] - lim[:, 0]) / 4
    return np.random.default_rng(seed).uniform(mid - half, mid + half, (n, 6))


def without_times(result):
    d = json.loads(result.to_json())
    for k in ("t_c", "t_first"):
        d["metrics"].pop(k, None)
    d.pop("timings", None)
    return d


def test_robots_pickle_exactly(repo):
    ur5 = pumaga.Robot.from_urdf(repo / "robots/urdf/ur5_primitives.urdf", tip_link="tool0")
    for r in (pumaga.Robot.puma560(), ur5):
        for back in (pickle.loads(pickle.dumps(r)), copy.deepcopy(r)):
            assert repr(back) == repr(r)
            assert back.joint_names == r.joint_names and back.segments == r.segments
            np.testing.assert_array_equal(back.joint_limits, r.joint_limits)
            q = np.linspace(-0.5, 0.5, r.dof)
            # Bit for bit: the same model, not one rebuilt up to rounding.
            np.testing.assert_array_equal(back.frames(q), r.frames(q))
            np.testing.assert_array_equal(back.rnea(q, q, q), r.rnea(q, q, q))
            assert back.self_clearance(q) == r.self_clearance(q)


def test_scenes_problems_and_scenarios_pickle(repo):
    scene = pumaga.Scene(
        spheres=[[-0.85, -0.40, 0.50, 0.15]],
        capsules=[[0.5, 0.5, 0.0, 0.5, 0.5, 1.0, 0.1]],
        plates=[{"corners": [[1, -1, 0], [1, 1, 0], [1, 1, 1], [1, -1, 1]]}],
        boxes=[{"center": [0, 1, 0.2], "half_extents": [0.1, 0.2, 0.3], "rpy": [0.1, 0, 0.3]}],
        meshes=[{"vertices": [[2, 0, 0], [2, 1, 0], [2, 0, 1]], "triangles": [[0, 1, 2]]}],
        convex_hulls=[{"points": [[0, -2, 0], [0.3, -2, 0], [0, -1.7, 0], [0, -2, 0.3]]}],
        cylinders=[{"a": [-1, 1, 0], "b": [-1, 1, 0.8], "radius": 0.1}],
    )
    back = pickle.loads(pickle.dumps(scene))
    assert len(back) == len(scene) == 7 and repr(back) == repr(scene)
    robot = pumaga.Robot.puma560()
    qs = puma_configs(20)
    np.testing.assert_array_equal(back.clearance(robot, qs), scene.clearance(robot, qs))
    for a, b in zip(back.obstacles, scene.obstacles):
        assert a["type"] == b["type"]

    s = pumaga.load_scenario(repo / "scenarios/thesis/example1_sphere1.toml")
    s2 = pickle.loads(pickle.dumps(s))
    assert (s2.name, s2.method, s2.seed, s2.planner) == (s.name, s.method, s.seed, s.planner)
    np.testing.assert_array_equal(s2.start, s.start)
    np.testing.assert_array_equal(s2.goal, s.goal)
    assert s2.limits.keys() == s.limits.keys()
    p2 = pickle.loads(pickle.dumps(s.problem))
    np.testing.assert_array_equal(p2.goal, s.problem.goal)
    assert p2.self_collision == s.problem.self_collision
    # A plan of the unpickled scenario is the plan of the original.
    kw = dict(method="path", seed=0, threads=1, path={"front_end": False})
    assert without_times(pumaga.plan(s2, **kw)) == without_times(pumaga.plan(s, **kw))


def test_results_pickle_and_stay_evaluable():
    robot = pumaga.Robot.puma560()
    q = puma_configs(4, seed=3)
    lim = {"velocity": np.radians([100, 95, 100, 150, 130, 110]),
           "acceleration": np.radians([45, 40, 75, 70, 90, 80])}
    for r in (pumaga.time_optimal(q, lim, robot=robot), pumaga.time_optimal(q, lim)):
        back = pickle.loads(pickle.dumps(r))
        assert back.to_json() == r.to_json()
        for k, v in r.sample(0.01).items():
            np.testing.assert_array_equal(back.sample(0.01)[k], v)


def test_corrupt_pickle_state_is_a_value_error():
    with pytest.raises(ValueError, match="pickled state of a pumaga.Robot"):
        pumaga._native._unpickle("Robot", b"\x00\x01")
    with pytest.raises(ValueError, match="`kind`"):
        pumaga._native._unpickle("Nothing", b"")


def test_batch_kinematics_and_dynamics_match_single_calls():
    robot = pumaga.Robot.puma560()
    qs = puma_configs(12)
    qd, qdd = puma_configs(12, seed=1), puma_configs(12, seed=2)
    poses = robot.fk(qs)
    assert poses.shape == (12, 4, 4)
    tau = robot.rnea(qs, qd, qdd)
    assert tau.shape == (12, 6)
    scene = pumaga.Scene(spheres=[[-0.85, -0.40, 0.50, 0.15]])
    c = scene.clearance(robot, qs)
    assert c.shape == (12,)
    sols = robot.ik(poses, q_ref=qs)
    assert isinstance(sols, list) and len(sols) == 12
    for i in range(12):
        np.testing.assert_array_equal(poses[i], robot.fk(qs[i]))
        np.testing.assert_array_equal(tau[i], robot.rnea(qs[i], qd[i], qdd[i]))
        assert c[i] == scene.clearance(robot, qs[i])
        np.testing.assert_array_equal(sols[i], robot.ik(poses[i], q_ref=qs[i]))
        # The nearest branch is the configuration the pose came from.
        np.testing.assert_allclose(sols[i][0], qs[i], atol=1e-9)
    # One q_ref for every pose; an empty batch.
    assert len(robot.ik(poses[:3], q_ref=qs[0])) == 3
    assert robot.fk(np.zeros((0, 6))).shape == (0, 4, 4)
    assert robot.rnea(*(np.zeros((0, 6)),) * 3).shape == (0, 6)


def test_batch_errors_name_the_row():
    robot = pumaga.Robot.puma560()
    qs = puma_configs(3)
    bad = qs.copy()
    bad[2, 4] = np.nan
    with pytest.raises(ValueError, match=r"`q\[2\]\[4\]`"):
        robot.fk(bad)
    with pytest.raises(ValueError, match=r"expected shape \(6,\) or \(N, 6\), got \(3, 5\)"):
        robot.fk(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="`qd`: must have the shape of `q`"):
        robot.rnea(qs, qs[0], qs)
    far = np.eye(4)
    far[:3, 3] = [5.0, 0, 0]
    poses = np.stack([robot.fk(qs[0]), far])
    with pytest.raises(ValueError, match=r"`pose\[1\]`"):
        robot.ik(poses)
    with pytest.raises(ValueError, match="`q_ref`: 2 rows for 3 poses"):
        robot.ik(robot.fk(qs), q_ref=qs[:2])


def test_cylinder_obstacles_from_python():
    robot = pumaga.Robot.puma560()
    q = np.zeros(6)
    tool = robot.fk(q)[:3, 3]
    # A cylinder whose flat end face lies 0.1 m beyond the tool point along x.
    a = tool + [0.1 + 0.05, 0, 0]
    scene = pumaga.Scene(cylinders=[{"a": a, "b": a + [0.5, 0, 0], "radius": 0.2}])
    (o,) = scene.obstacles
    assert o["type"] == "cylinder" and o["radius"] == 0.2
    np.testing.assert_allclose(o["a"], a)
    # The same cylinder as a capsule reaches 0.2 m further towards the tool.
    capsule = pumaga.Scene(capsules=[{"a": a, "b": a + [0.5, 0, 0], "radius": 0.2}])
    assert scene.clearance(robot, q) > capsule.clearance(robot, q) + 0.05
    with pytest.raises(ValueError, match=r"`cylinders\[0\]\.b`: equals `a`"):
        pumaga.Scene(cylinders=[{"a": a, "b": a, "radius": 0.1}])
    with pytest.raises(ValueError, match=r"`cylinders\[0\]\.radius`"):
        pumaga.Scene(cylinders=[{"a": a, "b": a + 1, "radius": -0.1}])
