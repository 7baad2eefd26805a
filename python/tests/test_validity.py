"""ValidityChecker (the planners' search checks, for sampling planners driven from Python) and
mbm_problems (MotionBenchMaker problems as planning problems)."""

import numpy as np
import pytest

import pumaga
import puma_numpy as pn


@pytest.fixture(scope="module")
def problem():
    puma = pumaga.Robot.puma560()
    scene = pumaga.Scene(spheres=[[-0.85, -0.40, 0.50, 0.15]], capsules=[[0.3, -0.5, 0.0, 0.3, -0.5, 1.0, 0.1]])
    return pumaga.PlanningProblem(puma, pn.EXAMPLE1_START, pn.EXAMPLE1_GOAL, scene=scene)


def test_configuration_check_agrees_with_clearance(problem):
    vc = problem.validity_checker()
    assert vc.dof == 6 and vc.margin > 0 and "ValidityChecker(" in repr(vc)
    robot, scene = problem.robot, problem.scene
    lo, hi = np.asarray(robot.joint_limits, float).T
    rng = np.random.default_rng(3)
    answers = set()
    for _ in range(400):
        q = lo + rng.random(6) * (hi - lo)
        least = min(scene.clearance(robot, q), robot.self_clearance(q))
        # Away from the threshold, both checks must agree.
        if abs(least - vc.margin) < 1e-9:
            continue
        assert vc.is_valid(q) == (least > vc.margin), (q, least)
        answers.add(vc.is_valid(q))
    assert answers == {True, False}
    # Outside the joint limits: invalid.
    assert not vc.is_valid(hi + 0.1)


def test_motion_check_is_conservative(problem):
    vc = problem.validity_checker()
    robot, scene = problem.robot, problem.scene
    lo, hi = np.asarray(robot.joint_limits, float).T
    rng = np.random.default_rng(5)
    answers = set()
    for _ in range(150):
        qa = lo + rng.random(6) * (hi - lo)
        qb = np.clip(qa + rng.normal(0.0, 0.4, 6), lo, hi)
        ok = vc.motion_is_valid(qa, qb)
        answers.add(ok)
        if ok:
            assert scene.motion_is_free(robot, qa, qb)
        # A motion from or to an invalid configuration is invalid.
        if not (vc.is_valid(qa) and vc.is_valid(qb)):
            assert not ok
    assert answers == {True, False}


def test_checker_errors(problem):
    vc = problem.validity_checker()
    with pytest.raises(ValueError, match="`q`"):
        vc.is_valid(np.zeros(5))
    with pytest.raises(ValueError, match="`qb`"):
        vc.motion_is_valid(np.zeros(6), np.zeros(7))
    with pytest.raises(ValueError, match=r"`q\[0\]`.*finite"):
        vc.is_valid(np.full(6, np.nan))


def test_mbm_problems_errors():
    with pytest.raises(ValueError, match="kuka"):
        pumaga.mbm_problems("kuka", data_dir="/nonexistent")
    with pytest.raises(ValueError, match="cylinders"):
        pumaga.mbm_problems("panda", cylinders="boxes")


def test_mbm_problems_are_planning_problems():
    try:
        entries = pumaga.mbm_problems("panda", sets=["table_pick"], per_set=2)
    except ValueError as e:
        pytest.skip(f"no MotionBenchMaker data: {e}")
    assert [e["set"] for e in entries] == ["table_pick", "table_pick"]
    for e in entries:
        p = e["problem"]
        assert e["error"] is None and e["vamp_valid"] is not False
        assert p.robot.dof == 7 and len(p.scene) > 0
        np.testing.assert_allclose(p.limits["acceleration"], [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
        vc = p.validity_checker()
        assert vc.is_valid(p.start) and vc.is_valid(p.goal)
