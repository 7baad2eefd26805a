"""The comparison harness (benches/compare/run.py): its own measurements and checks agree with
pumaga's, so that the table compares like with like. Needs neither OMPL nor toppra."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import pumaga

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / "benches" / "compare" / "run.py"


@pytest.fixture(scope="module")
def harness():
    if not RUN.exists():
        pytest.skip("benches/compare/run.py not in this tree")
    spec = importlib.util.spec_from_file_location("compare_run", RUN)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # not __main__: no bootstrap, no venv
    return mod


@pytest.fixture(scope="module")
def cyl3(harness):
    return harness.Env(ROOT / "scenarios" / "thesis" / "example1_cyl3.toml")


@pytest.fixture(scope="module")
def cyl3_path():
    s = pumaga.load_scenario(str(ROOT / "scenarios" / "thesis" / "example1_cyl3.toml"))
    return pumaga.plan(s, method="path", seed=0)


def test_lengths_match_pumaga_metric(cyl3, cyl3_path):
    # The harness re-implements result::path_lengths (5 mm resampling); on pumaga's own path
    # it must give pumaga's d_s and d_e.
    ds, de = cyl3.lengths(np.asarray(cyl3_path.q))
    assert ds == pytest.approx(cyl3_path.metrics["d_s"], rel=1e-6)
    assert de == pytest.approx(cyl3_path.metrics["d_e"], rel=1e-6)


def test_verify_accepts_verified_path_and_rejects_blocked_line(cyl3, cyl3_path):
    ok, why = cyl3.verify(np.asarray(cyl3_path.q))
    assert ok, why
    # The joint-space straight line of Example 1 with three cylispheres is blocked.
    ok, why = cyl3.verify([cyl3.start, cyl3.goal])
    assert not ok and "collides" in why
    # Wrong endpoints are refused even when the motion is free.
    q = np.asarray(cyl3_path.q)
    ok, why = cyl3.verify(q[:-1])
    assert not ok and "endpoints" in why


def test_state_validity_is_the_planners_check(cyl3, cyl3_path):
    q = np.asarray(cyl3_path.q)
    assert all(cyl3.valid(x) for x in q)
    # Somewhere on the blocked straight line a configuration is invalid: clearance at most
    # the planners' margin, and only there.
    margin = cyl3.checker.margin
    line = [cyl3.start + s * (cyl3.goal - cyl3.start) for s in np.linspace(0, 1, 201)]
    bad = [x for x in line if not cyl3.valid(x)]
    assert bad

    def least(x):
        c = cyl3.scene.clearance(cyl3.robot, x)
        return min(c, cyl3.robot.self_clearance(x)) if cyl3.self_collision else c

    assert all(least(x) <= margin for x in bad)
    assert all(least(x) > margin for x in line if cyl3.valid(x))
    # The motion validator OMPL gets never accepts what the verification rejects.
    assert not cyl3.motion_valid(cyl3.start, cyl3.goal)
    for a, b in zip(q[:-1], q[1:]):
        if cyl3.motion_valid(a, b):
            assert cyl3.motion_free(a, b)


def test_pumaga_topp_spline_is_verified(harness, cyl3, cyl3_path):
    q = np.asarray(cyl3_path.q)
    r = harness.pumaga_topp(cyl3, q)
    assert r["ok"], r["reason"]
    assert r["t_e"] > 0
    k = r["knots"]
    # The timed knots run from start to goal and contain every configuration of the path
    # (knot insertion only adds chord midpoints).
    assert np.allclose(k[0], cyl3.start) and np.allclose(k[-1], cyl3.goal)
    for x in harness.dedup(q):
        assert np.min(np.linalg.norm(k - x, axis=1)) < 1e-12
