"""A URDF robot (UR5 with primitive collision shapes) against numpy FK read from the XML."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import pumaga

URDF = "crates/core/tests/data/ur5_primitives.urdf"


def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def axis_angle(axis, a):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx


def chain(path, tip):
    """Joints from the root to `tip` read from the URDF XML."""
    root = ET.parse(path).getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    out = []
    link = tip
    while link in by_child:
        j = by_child[link]
        out.append(j)
        link = j.find("parent").get("link")
    return out[::-1]


def numpy_fk(path, tip, q):
    t = np.eye(4)
    k = 0
    for j in chain(path, tip):
        o = j.find("origin")
        xyz = [float(v) for v in o.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in o.get("rpy", "0 0 0").split()]
        m = np.eye(4)
        m[:3, :3] = rpy_matrix(*rpy)
        m[:3, 3] = xyz
        t = t @ m
        if j.get("type") in ("revolute", "continuous"):
            axis = [float(v) for v in j.find("axis").get("xyz").split()]
            r = np.eye(4)
            r[:3, :3] = axis_angle(axis, q[k])
            t = t @ r
            k += 1
    assert k == len(q)
    return t


@pytest.fixture(scope="module")
def ur5(repo):
    return pumaga.Robot.from_urdf(str(repo / URDF), tip_link="tool0")


def test_ur5_import(ur5):
    assert ur5.name == "ur5"
    assert ur5.dof == 6
    assert not ur5.has_closed_form_ik
    assert ur5.joint_limits.shape == (6, 2)
    np.testing.assert_allclose(ur5.joint_limits[2], [-np.pi, np.pi], atol=1e-10)
    assert len(ur5.segments) >= 6
    assert "tool0" in ur5.point_names


@pytest.mark.parametrize("seed", range(4))
def test_ur5_fk_matches_numpy(repo, ur5, seed):
    q = np.random.default_rng(seed).uniform(-3, 3, 6)
    np.testing.assert_allclose(ur5.fk(q), numpy_fk(repo / URDF, "tool0", q), atol=1e-10)
    np.testing.assert_allclose(ur5.points(q)["tool0"], ur5.fk(q)[:3, 3], atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_ur5_numerical_ik_round_trip(ur5, seed):
    rng = np.random.default_rng(10 + seed)
    q = rng.uniform(-2.5, 2.5, 6)
    pose = ur5.fk(q)
    sols = ur5.ik(pose, q_ref=q + 0.05)
    assert sols.shape[1] == 6 and len(sols) >= 1
    for s in sols:
        np.testing.assert_allclose(ur5.fk(s), pose, atol=1e-8)
    d = np.linalg.norm(sols - (q + 0.05), axis=1)
    assert np.all(np.diff(d) >= -1e-12)
    np.testing.assert_allclose(sols[0], q, atol=1e-6)


def test_ur5_unreachable(ur5):
    pose = np.eye(4)
    pose[:3, 3] = [2.0, 0.0, 0.5]
    with pytest.raises(ValueError, match="unreachable"):
        ur5.ik(pose)


def test_ur5_dynamics_consistent(ur5):
    q = np.array([0.1, -1.0, 0.8, 0.2, 0.4, -0.3])
    qd = np.array([0.3, -0.2, 0.1, 0.5, -0.4, 0.2])
    qdd = np.array([1.0, 0.5, -0.5, 0.2, 0.1, -0.3])
    m = ur5.mass_matrix(q)
    np.testing.assert_allclose(m, m.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    tau = ur5.rnea(q, qd, qdd)
    bias = ur5.rnea(q, qd, np.zeros(6))
    np.testing.assert_allclose(tau - bias, m @ qdd, atol=1e-10)


def test_ur5_default_tip_is_the_last_moving_link(repo, ur5):
    # Several leaves (ee_link, tool0) hang off wrist_3_link by fixed joints: the tip defaults
    # to wrist_3_link, 0.0823 m (the UR5's d6) before tool0.
    r = pumaga.Robot.from_urdf(repo / URDF)
    assert r.dof == 6
    for q in (np.zeros(6), np.radians([10, -80, 70, -30, 40, 50])):
        d = ur5.fk(q)[:3, 3] - r.fk(q)[:3, 3]
        assert abs(np.linalg.norm(d) - 0.0823) < 1e-9


def test_mesh_urdf_needs_skip_meshes(repo):
    path = repo / "crates/core/tests/data/ur5_robot.urdf"
    with pytest.raises(ValueError, match="mesh"):
        pumaga.Robot.from_urdf(path, tip_link="tool0")
    r = pumaga.Robot.from_urdf(path, tip_link="tool0", skip_meshes=True)
    assert r.dof == 6


def test_ur5_srdf_pairs(repo):
    plain = pumaga.Robot.from_urdf(str(repo / URDF), tip_link="tool0")
    srdf = pumaga.Robot.from_urdf(str(repo / URDF), tip_link="tool0",
                                  srdf=repo / "robots/urdf/ur5_primitives.srdf")
    off = pumaga.Robot.from_urdf(str(repo / URDF), tip_link="tool0", self_collision=False)
    q = np.radians([0.0, -90.0, 170.0, 0.0, 0.0, 0.0])   # the wrist folded onto the upper arm
    assert math.isfinite(plain.self_clearance(q))        # a URDF alone: the default pairs
    assert math.isfinite(srdf.self_clearance(q))         # its SRDF leaves the far pairs on
    assert off.self_clearance(q) == math.inf             # asked for none
    # The default pairs check more than the SRDF leaves on, and the folded wrist collides.
    assert plain.self_clearance(q) <= srdf.self_clearance(q) < 0
    # Saved robots keep their pairs.
    assert "self_collision = []" not in _saved(plain)
    with pytest.raises(Exception, match="no_such.srdf"):
        pumaga.Robot.from_urdf(str(repo / URDF), tip_link="tool0", srdf=repo / "no_such.srdf")


def _saved(robot):
    import tempfile, pathlib
    with tempfile.TemporaryDirectory() as d:
        f = pathlib.Path(d) / "r.toml"
        robot.save(f)
        return f.read_text()


def test_a_robot_without_self_collision_pairs_warns(repo, tmp_path):
    off = pumaga.Robot.from_urdf(str(repo / URDF), tip_link="tool0", self_collision=False)
    f = tmp_path / "bare.toml"
    off.save(f)
    with pytest.warns(UserWarning, match="no self-collision pairs"):
        pumaga.Robot.from_file(f)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pumaga.Robot.from_urdf(str(repo / URDF), tip_link="tool0")
        pumaga.Robot.from_urdf(str(repo / URDF), tip_link="tool0", self_collision=False)
