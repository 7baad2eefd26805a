"""load_scenario on the thesis scenarios."""

import numpy as np
import pytest

import pumaga
import puma_numpy as pn


def test_example1_sphere1(repo):
    sc = pumaga.load_scenario(repo / "scenarios/thesis/example1_sphere1.toml")
    assert sc.name == "Example 1, 1 sphere"
    assert sc.method == "path"
    assert sc.seed == 0
    assert isinstance(sc.robot, pumaga.Robot) and sc.robot.dof == 6
    assert isinstance(sc.scene, pumaga.Scene) and len(sc.scene) == 1
    o = sc.scene.obstacles[0]
    assert o["type"] == "sphere"
    np.testing.assert_allclose(o["center"], [-0.85, -0.40, 0.50])
    assert o["radius"] == 0.15
    np.testing.assert_allclose(sc.start, pn.EXAMPLE1_START, atol=1e-12)
    np.testing.assert_allclose(sc.goal, pn.EXAMPLE1_GOAL, atol=1e-12)
    lim = sc.limits
    assert set(lim) == {"velocity", "acceleration", "jerk", "torque", "power", "energy",
                        "clearance"}
    assert lim["clearance"] is None
    np.testing.assert_allclose(lim["torque"], [140, 180, 140, 80, 80, 40])
    assert sc.knots is None
    assert isinstance(sc.planner, dict)
    assert sc.scene.clearance(sc.robot, sc.start) > 0
    assert "example1_sphere1.toml" in str(sc.path)
    assert "Scenario(" in repr(sc)
    # The robot is the built-in Puma.
    np.testing.assert_allclose(sc.robot.fk(sc.start), pumaga.Robot.puma560().fk(sc.start))


def test_timing_scenario_has_knots(repo):
    sc = pumaga.load_scenario(str(repo / "scenarios/thesis/tse_wang.toml"))
    assert sc.method == "timing"
    k = sc.knots
    assert k.ndim == 2 and k.shape[1] == sc.robot.dof and len(k) >= 2
    np.testing.assert_allclose(k[0], sc.start)
    np.testing.assert_allclose(k[-1], sc.goal)


@pytest.mark.parametrize("name", ["example1_plate3.toml", "example1_cyl3.toml", "example3.toml",
                                  "example4.toml"])
def test_other_thesis_scenarios_load(repo, name):
    sc = pumaga.load_scenario(repo / "scenarios/thesis" / name)
    assert len(sc.start) == sc.robot.dof
    assert sc.scene.clearance(sc.robot, sc.start) > 0
    assert sc.scene.clearance(sc.robot, sc.goal) > 0


def test_missing_scenario(tmp_path):
    with pytest.raises(FileNotFoundError):
        pumaga.load_scenario(tmp_path / "nope.toml")


def test_bad_scenario_names_the_key(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(
        'name = "bad"\nmethod = "path"\nseed = 0\nunits = { angle = "deg", length = "m" }\n'
        '[robot]\nbuiltin = "puma560"\n[start]\nq = [0, 0, 0]\n[goal]\nq = [0, 0, 0, 0, 0, 0]\n'
    )
    with pytest.raises(ValueError, match="start"):
        pumaga.load_scenario(p)
