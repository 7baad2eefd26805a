"""PlanningProblem: the validated input of the planners."""

import numpy as np
import pytest

import pumaga
import puma_numpy as pn


@pytest.fixture(scope="module")
def puma():
    return pumaga.Robot.puma560()


def test_problem_defaults(puma):
    p = pumaga.PlanningProblem(puma, pn.EXAMPLE1_START, pn.EXAMPLE1_GOAL)
    np.testing.assert_allclose(p.start, pn.EXAMPLE1_START)
    np.testing.assert_allclose(p.goal, pn.EXAMPLE1_GOAL)
    assert len(p.scene) == 0
    assert p.robot is puma
    np.testing.assert_allclose(p.limits["torque"], puma.limits["torque"])
    assert "PlanningProblem(" in repr(p)
    p.check_configuration(np.zeros(6) + 0.1)


def test_problem_with_scene_and_limits(puma):
    s = pumaga.Scene(spheres=[[-0.85, -0.40, 0.50, 0.15]])
    lim = {"torque": [100] * 6, "velocity": None, "energy": 50.0}
    p = pumaga.PlanningProblem(puma, pn.EXAMPLE1_START, pn.EXAMPLE1_GOAL, scene=s, limits=lim,
                       self_collision=False)
    assert p.scene is s
    np.testing.assert_allclose(p.limits["torque"], [100] * 6)
    assert p.limits["velocity"] is None and p.limits["energy"] == 50.0
    assert p.self_collision is False


def test_problem_errors(puma):
    qa, qb = pn.EXAMPLE1_START, pn.EXAMPLE1_GOAL
    with pytest.raises(ValueError, match="`start`"):
        pumaga.PlanningProblem(puma, np.zeros(5), qb)
    bad = qa.copy()
    bad[1] = 1.0  # beyond the 35° limit of joint 2
    with pytest.raises(ValueError, match=r"`start\[1\]`.*limits"):
        pumaga.PlanningProblem(puma, bad, qb)
    blocker = pumaga.Scene(spheres=[[*puma.points(qb)["g4"], 0.1]])
    with pytest.raises(ValueError, match="`goal`.*collision"):
        pumaga.PlanningProblem(puma, qa, qb, scene=blocker)
    with pytest.raises(ValueError, match="`limits`.*torq"):
        pumaga.PlanningProblem(puma, qa, qb, limits={"torq": [1] * 6})
    with pytest.raises(ValueError, match=r"`limits\.torque`"):
        pumaga.PlanningProblem(puma, qa, qb, limits={"torque": [1] * 5})
    with pytest.raises(ValueError, match=r"limits\.velocity"):
        pumaga.PlanningProblem(puma, qa, qb, limits={"velocity": [-1] * 6})
    mid = 0.5 * (qa + qb)
    p = pumaga.PlanningProblem(puma, qa, qb, scene=pumaga.Scene(spheres=[[*puma.points(mid)["g4"], 0.1]]))
    with pytest.raises(ValueError, match="`q`.*collision"):
        p.check_configuration(mid)
    with pytest.raises(ValueError, match=r"`q\[0\]`"):
        p.check_configuration([4.0, 0, 0, 0, 0, 0])


def test_scenario_problem(repo):
    sc = pumaga.load_scenario(repo / "scenarios/thesis/example1_sphere1.toml")
    p = sc.problem
    assert isinstance(p, pumaga.PlanningProblem)
    assert p.robot is sc.robot and p.scene is sc.scene
    np.testing.assert_allclose(p.start, sc.start)
    np.testing.assert_allclose(p.limits["torque"], sc.limits["torque"])
