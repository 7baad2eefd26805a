"""Robot API: shapes, round trips, agreement with the numpy model of Appendix A."""

import numpy as np
import pytest

import pumaga
import puma_numpy as pn


@pytest.fixture(scope="module")
def puma():
    return pumaga.Robot.puma560()


def test_attributes(puma):
    assert puma.name == "puma560"
    assert puma.dof == 6
    assert puma.point_names == ["g1", "g2", "g3", "g4", "l1", "l2", "l3", "l4"]
    assert puma.significant_points == ["g1", "g2", "g3", "g4"]
    np.testing.assert_allclose(puma.joint_limits, np.array(pn.LIMITS_DEG) * pn.DEG)
    np.testing.assert_allclose(puma.gravity, [0, 0, -9.81])
    assert puma.has_closed_form_ik
    assert puma.joint_kinds == ["revolute"] * 6
    segs = puma.segments
    assert [(a, b) for a, b, _ in segs] == [
        ("l1", "g1"), ("g1", "g2"), ("g2", "l2"), ("l2", "g3"), ("g3", "l3"), ("l3", "l4"),
        ("l4", "g4"),
    ]
    assert all(r == 0.05 for _, _, r in segs)
    np.testing.assert_allclose(puma.limits["torque"], [140, 180, 140, 80, 80, 40])
    assert "Robot" in repr(puma)


@pytest.mark.parametrize("seed", range(6))
def test_fk_frames_points_match_numpy(puma, seed):
    q = pn.random_config(np.random.default_rng(seed))
    fr = puma.frames(q)
    assert fr.shape == (7, 4, 4) and fr.dtype == np.float64
    np.testing.assert_allclose(fr, pn.frames(q), atol=1e-12)
    t = puma.fk(q)
    assert t.shape == (4, 4)
    np.testing.assert_allclose(t, pn.tool_pose(q), atol=1e-12)
    pts = puma.points(q)
    assert set(pts) == set(pn.POINTS)
    for name, p in pn.points(q).items():
        assert pts[name].shape == (3,)
        np.testing.assert_allclose(pts[name], p, atol=1e-12, err_msg=name)


def test_accepts_lists_and_int_arrays(puma):
    np.testing.assert_allclose(puma.fk([0, 0, 0, 0, 0, 0]), puma.fk(np.zeros(6)))
    np.testing.assert_allclose(puma.fk(np.zeros(6, dtype=int)), puma.fk(np.zeros(6)))
    q = np.zeros((2, 6))[:, 1]  # non-contiguous view
    assert q.shape == (2,)
    qs = np.zeros((6, 2))[:, 0]
    np.testing.assert_allclose(puma.fk(qs), puma.fk(np.zeros(6)))


def _fd(f, q, h=1e-6):
    cols = []
    for j in range(len(q)):
        e = np.zeros(len(q))
        e[j] = h
        cols.append((f(q + e) - f(q - e)) / (2 * h))
    return np.array(cols).T


@pytest.mark.parametrize("seed", range(3))
def test_point_jacobian_matches_finite_differences(puma, seed):
    q = pn.random_config(np.random.default_rng(100 + seed))
    for name in puma.point_names:
        j = puma.jacobian(q, name)
        assert j.shape == (3, 6)
        num = _fd(lambda x: pn.points(x)[name], q)
        np.testing.assert_allclose(j, num, atol=1e-7, err_msg=name)


@pytest.mark.parametrize("seed", range(3))
def test_tool_jacobian_matches_finite_differences(puma, seed):
    q = pn.random_config(np.random.default_rng(200 + seed))
    j = puma.jacobian(q, "tool")
    assert j.shape == (6, 6)
    np.testing.assert_allclose(j, puma.jacobian(q), atol=0)
    np.testing.assert_allclose(j[:3], _fd(lambda x: pn.tool_pose(x)[:3, 3], q), atol=1e-7)
    # Angular part: dR/dq_j R^T = [w_j]x.
    r = pn.tool_pose(q)[:3, :3]
    dr = _fd(lambda x: pn.tool_pose(x)[:3, :3].ravel(), q)
    for k in range(6):
        s = dr[:, k].reshape(3, 3) @ r.T
        np.testing.assert_allclose([s[2, 1], s[0, 2], s[1, 0]], j[3:, k], atol=1e-7)


@pytest.mark.parametrize("seed", range(10))
def test_ik_fk_round_trip(puma, seed):
    q = pn.random_config(np.random.default_rng(300 + seed))
    pose = puma.fk(q)
    sols = puma.ik(pose, q_ref=q)
    assert sols.ndim == 2 and sols.shape[1] == 6 and 1 <= len(sols) <= 8
    for s in sols:
        np.testing.assert_allclose(puma.fk(s), pose, atol=1e-9)
        assert puma.within_limits(s)
    # q itself is a solution, so the nearest one is q.
    np.testing.assert_allclose(sols[0], q, atol=1e-7)
    d = np.linalg.norm(sols - q, axis=1)
    assert np.all(np.diff(d) >= -1e-12)


def test_ik_default_reference_is_zero(puma):
    q = pn.EXAMPLE1_START
    sols = puma.ik(puma.fk(q))
    d = np.linalg.norm(sols, axis=1)
    assert np.all(np.diff(d) >= -1e-12)
    assert any(np.allclose(s, q, atol=1e-7) for s in sols)


def test_ik_unreachable_raises_with_reason(puma):
    pose = np.eye(4)
    pose[:3, 3] = [3.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="unreachable"):
        puma.ik(pose)


def test_from_file_matches_builtin(repo, puma):
    r = pumaga.Robot.from_file(repo / "robots" / "puma560.toml")
    assert r.dof == 6
    q = pn.EXAMPLE1_START
    np.testing.assert_allclose(r.fk(q), puma.fk(q), atol=1e-12)
    np.testing.assert_allclose(r.mass_matrix(q), puma.mass_matrix(q), atol=1e-12)
    assert r.point_names == puma.point_names


def test_save_and_reload(tmp_path, puma):
    for ext in ("toml", "json"):
        path = tmp_path / f"puma.{ext}"
        puma.save(str(path))
        r = pumaga.Robot.from_file(path)
        q = pn.EXAMPLE1_GOAL
        np.testing.assert_allclose(r.fk(q), puma.fk(q), atol=1e-12)
        np.testing.assert_allclose(r.rnea(q, q, q), puma.rnea(q, q, q), atol=1e-9)
