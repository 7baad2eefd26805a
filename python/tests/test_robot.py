"""Kinematics of the Python API against an independent numpy implementation of Appendix A."""

import numpy as np
import pytest

import pumaga

DEG = np.pi / 180.0
# Table A.1 rows (alpha[i-1] deg, a[i-1] m, d[i] m) in Craig's modified DH.
DH = [(0, 0, 0), (-90, 0, 0), (0, 0.4318, 0.14909), (90, -0.02032, 0.4318), (-90, 0, 0), (90, 0, 0)]
EXAMPLE1_START = np.array([59.09, -145.38, 13.03, 1.13, 31.68, 0.0]) * DEG


def mdh(alpha, a, d, theta):
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0, 0, 0, 1],
        ]
    )


def numpy_frames(q):
    t = np.eye(4)
    out = [t]
    for (alpha, a, d), qi in zip(DH, q):
        t = t @ mdh(alpha * DEG, a, d, qi)
        out.append(t)
    return np.array(out)


def test_puma_shape_and_limits():
    r = pumaga.Robot.puma560()
    assert r.dof == 6
    assert r.joint_limits.shape == (6, 2)
    np.testing.assert_allclose(r.joint_limits[1], [-215 * DEG, 35 * DEG])


@pytest.mark.parametrize("seed", range(5))
def test_frames_match_numpy(seed):
    r = pumaga.Robot.puma560()
    q = np.random.default_rng(seed).uniform(-3, 3, 6)
    np.testing.assert_allclose(r.frames(q), numpy_frames(q), atol=1e-12)
    tool = numpy_frames(q)[6] @ np.array([0, 0, 0.267, 1.0])
    np.testing.assert_allclose(r.fk(q)[:3, 3], tool[:3], atol=1e-12)
    np.testing.assert_allclose(r.points(q)["g4"], tool[:3], atol=1e-12)


def test_design_check_values():
    r = pumaga.Robot.puma560()
    p = r.points(EXAMPLE1_START)
    np.testing.assert_allclose(p["l4"], [-0.46735, -0.49034, -0.06058], atol=1e-5)
    np.testing.assert_allclose(p["g4"], [-0.60450, -0.71402, -0.11004], atol=1e-5)


def test_bad_configuration_raises_value_error():
    r = pumaga.Robot.puma560()
    with pytest.raises(ValueError, match="q"):
        r.fk(np.zeros(5))
    with pytest.raises(ValueError, match=r"q\[2\]"):
        r.fk(np.array([0, 0, np.nan, 0, 0, 0.0]))
