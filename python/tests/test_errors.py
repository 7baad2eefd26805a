"""Every error path: ValueError naming the argument, FileNotFoundError, RuntimeError."""

import re

import numpy as np
import pytest

import pumaga

Q0 = np.zeros(6)


@pytest.fixture(scope="module")
def puma():
    return pumaga.Robot.puma560()


def names(arg):
    """The error message names the argument in backquotes."""
    return re.escape(f"`{arg}`")


@pytest.mark.parametrize(
    "q, arg",
    [
        (np.zeros(5), "q"),
        (np.zeros(7), "q"),
        (np.zeros((2, 6)), "q"),
        (np.array([0, 0, np.nan, 0, 0, 0.0]), "q[2]"),
        (np.array([0, np.inf, 0, 0, 0, 0.0]), "q[1]"),
        ("abc", "q"),
        (None, "q"),
        ([[1, 2], [3]], "q"),
    ],
)
def test_bad_configuration(puma, q, arg):
    # fk and Scene.clearance take batches (N, 6) too (test_batch.py).
    batch = isinstance(q, np.ndarray) and q.shape == (2, 6)
    for f in (puma.fk, puma.frames, puma.points, puma.mass_matrix, puma.gravity_torques,
              puma.jacobian, puma.self_clearance, puma.within_limits, puma.potential_energy):
        if batch and f == puma.fk:
            continue
        with pytest.raises(ValueError, match=names(arg)):
            f(q)
    if not batch:
        with pytest.raises(ValueError, match=names(arg)):
            pumaga.Scene(spheres=[[1, 1, 1, 0.1]]).clearance(puma, q)
    with pytest.raises(ValueError, match=names(arg)):
        pumaga.Scene().closest(puma, q)


def test_unknown_point_name(puma):
    with pytest.raises(ValueError, match=names("point") + ".*g9"):
        puma.jacobian(Q0, "g9")


@pytest.mark.parametrize(
    "pose, msg",
    [
        (np.eye(3), "shape"),
        (np.diag([1, 1, 2, 1.0]), "rotation"),
        (np.diag([1, 1, -1, 1.0]), "rotation"),
        (np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1.0]]), "last row"),
        (np.full((4, 4), np.nan), "finite"),
    ],
)
def test_bad_pose(puma, pose, msg):
    # `pose` or an entry such as `pose[0][0]`.
    with pytest.raises(ValueError, match=re.escape("`pose") + ".*" + msg):
        puma.ik(pose)


def test_bad_q_ref(puma):
    with pytest.raises(ValueError, match=names("q_ref")):
        puma.ik(puma.fk(Q0), q_ref=[0, 0])


def test_bad_dynamics_arguments(puma):
    with pytest.raises(ValueError, match=names("qd")):
        puma.rnea(Q0, np.zeros(5), Q0)
    with pytest.raises(ValueError, match=names("qdd[1]")):
        puma.rnea(Q0, Q0, [0, np.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=names("gravity")):
        puma.rnea(Q0, Q0, Q0, gravity=[0, 0])
    with pytest.raises(ValueError, match=names("qd")):
        puma.kinetic_energy(Q0, np.zeros(3))


@pytest.mark.parametrize(
    "kwargs, arg",
    [
        ({"spheres": [[0, 0, 0]]}, "spheres"),
        ({"spheres": [[0, 0, 0, -1]]}, "spheres[0].radius"),
        ({"spheres": [[0, 0, 0, 1], [0, 0, np.nan, 1]]}, "spheres[1][2]"),
        ({"spheres": [{"center": [0, 0, 0], "radius": 0}]}, "spheres[0].radius"),
        ({"spheres": [{"center": [0, 0], "radius": 1}]}, "spheres[0].center"),
        ({"spheres": [{"center": [0, 0, 0]}]}, "spheres[0]"),
        ({"spheres": [{"center": [0, 0, 0], "radus": 1}]}, "spheres[0]"),
        ({"spheres": [{"center": [0, 0, 0], "radius": 1}, [1, 2, 3, 4]]}, "spheres"),
        ({"spheres": "abc"}, "spheres"),
        ({"capsules": [[0, 0, 0, 1, 1, 1]]}, "capsules"),
        ({"capsules": [[0, 0, 0, 1, 1, 1, 0]]}, "capsules[0].radius"),
        ({"capsules": [{"a": [0, 0, 0], "b": [1, 1], "radius": 1}]}, "capsules[0].b"),
        ({"plates": [{"corners": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]]}]},
         "plates[0].corners[3]"),
        ({"plates": [{"corners": [[0, 0, 0], [1, 0, 0], [1, 1, 0.5], [0, 1, 0]]}]},
         "plates[0].corners[2]"),
        ({"plates": [{"corners": [[0, 0, 0], [1, 0, 0], [1.5, 1, 0], [0, 1, 0]]}]},
         "plates[0].corners[2]"),
        ({"plates": [{"corners": [[0, 0, 0], [1, 0, 0], [1, 1, 0]]}]}, "plates[0].corners"),
        ({"plates": [{"points": [[0, 0, 0], [1, 0, 0], [2, 0, 0]]}]}, "plates[0].p3"),
        ({"plates": [{"points": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "half_thickness": -1}]},
         "plates[0].half_thickness"),
        ({"plates": [{"half_thickness": 0.1}]}, "plates[0]"),
        ({"plates": [{"points": np.eye(3), "corners": np.eye(4)[:, :3]}]}, "plates[0]"),
        ({"boxes": [{"center": [0, 0, 0], "half_extents": [1, -1, 1]}]},
         "boxes[0].half_extents[1]"),
        ({"boxes": [{"center": [0, 0, np.nan], "half_extents": [1, 1, 1]}]}, "boxes[0].center[2]"),
        ({"boxes": [{"half_extents": [1, 1, 1]}]}, "boxes[0]"),
        ({"boxes": [{"center": [0, 0, 0], "half_extents": [1, 1, 1], "rpy": [0, 0]}]},
         "boxes[0].rpy"),
        ({"meshes": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "triangles": [[0, 1, 3]]}]},
         "meshes[0].triangles[0][2]"),
        ({"meshes": [{"vertices": [[0, 0, 0], [1, 0, 0], [2, 0, 0]], "triangles": [[0, 1, 2]]}]},
         "meshes[0].triangles[0]"),
        ({"meshes": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "triangles": [[0, 1, 1.5]]}]},
         "meshes[0].triangles[0][2]"),
        ({"meshes": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "triangles": []}]},
         "meshes[0].triangles"),
        ({"convex_hulls": [{"points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]}]},
         "convex_hulls[0].points"),
    ],
)
def test_bad_obstacles(kwargs, arg):
    with pytest.raises(ValueError, match=names(arg)):
        pumaga.Scene(**kwargs)


def test_obstacles_of_the_wrong_type():
    with pytest.raises(TypeError, match=names("plates")):
        pumaga.Scene(plates=np.zeros((2, 12)))
    with pytest.raises(TypeError, match=names("cylinders")):
        pumaga.Scene(cylinders=42)


def test_bad_motion_arguments(puma):
    s = pumaga.Scene(spheres=[[3, 3, 3, 0.1]])
    with pytest.raises(ValueError, match=names("qa")):
        s.motion_is_free(puma, np.zeros(5), Q0)
    with pytest.raises(ValueError, match=names("qb[0]")):
        s.motion_is_free(puma, Q0, [np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=names("tolerance")):
        s.motion_is_free(puma, Q0, Q0, tolerance=-1.0)
    with pytest.raises(ValueError, match=names("qa")):
        s.check_motion(puma, np.zeros(5), Q0)
    with pytest.raises(TypeError):
        s.clearance("not a robot", Q0)


def test_file_errors(tmp_path, repo):
    with pytest.raises(FileNotFoundError, match="nope.urdf"):
        pumaga.Robot.from_urdf(tmp_path / "nope.urdf")
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        pumaga.Robot.from_file(tmp_path / "nope.toml")
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        pumaga.load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ValueError, match=names("path")):
        pumaga.Robot.from_file(repo / "README.md")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [\n")
    with pytest.raises(ValueError, match="bad.toml"):
        pumaga.Robot.from_file(bad)
    with pytest.raises(ValueError, match="bad.toml"):
        pumaga.load_scenario(bad)
    urdf = tmp_path / "bad.urdf"
    urdf.write_text("<robot name='x'><link name='a'/>")
    with pytest.raises(ValueError, match="URDF"):
        pumaga.Robot.from_urdf(urdf)
    with pytest.raises(ValueError, match="nolink"):
        pumaga.Robot.from_urdf(repo / "crates/core/tests/data/ur5_primitives.urdf",
                               tip_link="nolink")


def test_planning_error_is_an_exception():
    assert issubclass(pumaga.PlanningError, Exception)
    with pytest.raises(pumaga.PlanningError):
        raise pumaga.PlanningError("no path")


def test_rust_panic_becomes_runtime_error():
    with pytest.raises(RuntimeError, match="panic"):
        pumaga._native._test_panic()
