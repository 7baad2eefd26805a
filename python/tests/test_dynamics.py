"""Dynamics against the numpy Newton–Euler model of Appendix A."""

import numpy as np
import pytest

import pumaga
import puma_numpy as pn


@pytest.fixture(scope="module")
def puma():
    return pumaga.Robot.puma560()


def test_design_check_value_gravity_torques(puma):
    expected = [0, 76.551, 19.621, -0.00153, 0.19701, 0]
    g = puma.gravity_torques(pn.EXAMPLE1_START)
    assert g.shape == (6,)
    np.testing.assert_allclose(g, expected, atol=6e-4)
    np.testing.assert_allclose(pn.rnea(pn.EXAMPLE1_START, np.zeros(6), np.zeros(6)), expected,
                               atol=6e-4)
    z = np.zeros(6)
    np.testing.assert_allclose(puma.rnea(pn.EXAMPLE1_START, z, z), g, atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_rnea_matches_numpy(puma, seed):
    rng = np.random.default_rng(seed)
    q = pn.random_config(rng)
    qd = rng.uniform(-2, 2, 6)
    qdd = rng.uniform(-5, 5, 6)
    np.testing.assert_allclose(puma.rnea(q, qd, qdd), pn.rnea(q, qd, qdd), atol=1e-9, rtol=1e-9)
    np.testing.assert_allclose(
        puma.rnea(q, qd, qdd, gravity=False), pn.rnea(q, qd, qdd, gravity=0.0), atol=1e-9
    )
    np.testing.assert_allclose(
        puma.rnea(q, qd, qdd, gravity=True), pn.rnea(q, qd, qdd), atol=1e-9
    )
    # An explicit world gravity vector: twice the standard one.
    np.testing.assert_allclose(
        puma.rnea(q, qd, qdd, gravity=[0, 0, -19.62]),
        pn.rnea(q, qd, qdd, gravity=19.62),
        atol=1e-9,
    )
    np.testing.assert_allclose(puma.gravity_torques(q), pn.rnea(q, 0 * q, 0 * q), atol=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_mass_matrix_matches_numpy(puma, seed):
    q = pn.random_config(np.random.default_rng(50 + seed))
    m = puma.mass_matrix(q)
    assert m.shape == (6, 6)
    np.testing.assert_allclose(m, pn.mass_matrix(q), atol=1e-10)
    np.testing.assert_allclose(m, m.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(m) > 0)


def test_energies_consistent(puma):
    rng = np.random.default_rng(7)
    q = pn.random_config(rng)
    qd = rng.uniform(-1, 1, 6)
    m = puma.mass_matrix(q)
    assert puma.kinetic_energy(q, qd) == pytest.approx(0.5 * qd @ m @ qd, rel=1e-10)
    # g(q) = dV/dq.
    h = 1e-6
    grad = [
        (puma.potential_energy(q + h * e) - puma.potential_energy(q - h * e)) / (2 * h)
        for e in np.eye(6)
    ]
    np.testing.assert_allclose(grad, puma.gravity_torques(q), atol=1e-6)
