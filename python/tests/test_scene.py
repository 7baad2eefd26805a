"""Scene: construction forms, clearance against numpy brute force, motion checks."""

import numpy as np
import pytest

import pumaga
import puma_numpy as pn


@pytest.fixture(scope="module")
def puma():
    return pumaga.Robot.puma560()


def seg_point_distance(a, b, c):
    ab = b - a
    t = np.clip((c - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(a + t * ab - c)


def brute_clearance_spheres(q, spheres, radius=0.05):
    pts = pn.points(q)
    segs = [("l1", "g1"), ("g1", "g2"), ("g2", "l2"), ("l2", "g3"), ("g3", "l3"), ("l3", "l4"),
            ("l4", "g4")]
    best = np.inf
    for a, b in segs:
        for s in spheres:
            d = seg_point_distance(pts[a], pts[b], s[:3]) - s[3] - radius
            best = min(best, d)
    return best


def test_construction_forms():
    s = pumaga.Scene(
        spheres=[[0.5, 0.5, 0.5, 0.1], [1, 1, 1, 0.2]],
        capsules=np.array([[0, 0, 1, 0, 1, 1, 0.05]]),
        plates=[
            {"corners": [[1, 0, 0], [1, 1, 0], [1, 1, 1], [1, 0, 1]]},
            {"points": [[2, 0, 0], [2, 1, 0], [2, 0, 1]], "half_thickness": 0.02},
        ],
        boxes=[{"center": [0, 2, 0], "half_extents": [0.1, 0.2, 0.3], "rpy": [0, 0, 0.5]}],
        meshes=[{"vertices": [[0, 0, 3], [1, 0, 3], [0, 1, 3]], "triangles": [[0, 1, 2]]}],
        convex_hulls=[{"points": [[0, 0, 4], [1, 0, 4], [0, 1, 4], [0, 0, 5]]}],
    )
    assert len(s) == 8
    obs = s.obstacles
    assert [o["type"] for o in obs] == ["sphere", "sphere", "capsule", "plate", "plate", "box",
                                       "mesh", "convex_hull"]
    np.testing.assert_allclose(obs[0]["center"], [0.5, 0.5, 0.5])
    assert obs[1]["radius"] == 0.2
    np.testing.assert_allclose(obs[2]["b"], [0, 1, 1])
    assert obs[3]["half_thickness"] == 0.01
    assert obs[4]["half_thickness"] == 0.02
    # Three-point plate: P4 = P2 + P3 - P1, corners in cyclic order P1, P2, P4, P3.
    np.testing.assert_allclose(obs[4]["corners"], [[2, 0, 0], [2, 1, 0], [2, 1, 1], [2, 0, 1]])
    np.testing.assert_allclose(obs[5]["rpy"], [0, 0, 0.5], atol=1e-12)
    np.testing.assert_array_equal(obs[6]["triangles"], [[0, 1, 2]])
    assert "Scene(" in repr(s)
    # Dict and array forms agree.
    a = pumaga.Scene(spheres=np.array([[0.5, 0.5, 0.5, 0.1]]))
    b = pumaga.Scene(spheres=[{"center": [0.5, 0.5, 0.5], "radius": 0.1}])
    q = pn.EXAMPLE1_START
    r = pumaga.Robot.puma560()
    assert a.clearance(r, q) == b.clearance(r, q)
    assert len(pumaga.Scene()) == 0
    assert len(pumaga.Scene(spheres=[])) == 0


@pytest.mark.parametrize("seed", range(8))
def test_sphere_clearance_matches_brute_force(puma, seed):
    rng = np.random.default_rng(seed)
    spheres = np.column_stack([rng.uniform(-1, 1, (5, 3)), rng.uniform(0.05, 0.3, 5)])
    scene = pumaga.Scene(spheres=spheres)
    for _ in range(5):
        q = pn.random_config(rng)
        c = scene.clearance(puma, q)
        assert c == pytest.approx(brute_clearance_spheres(q, spheres), abs=1e-9)
        cl = scene.closest(puma, q)
        assert cl["distance"] == pytest.approx(c, abs=1e-12)
        k = cl["obstacle"]
        a, b = cl["segment_points"]
        assert puma.segments[cl["segment"]][:2] == (a, b)
        pts = pn.points(q)
        # The witness points realise the distance.
        assert np.linalg.norm(cl["on_robot"] - cl["on_obstacle"]) == pytest.approx(
            abs(c + 0.05), abs=1e-9
        )
        assert seg_point_distance(pts[a], pts[b], spheres[k, :3]) - spheres[k, 3] - 0.05 == \
            pytest.approx(c, abs=1e-9)
        assert np.linalg.norm(cl["on_obstacle"] - spheres[k, :3]) == pytest.approx(spheres[k, 3])


def test_empty_scene(puma):
    s = pumaga.Scene()
    assert s.clearance(puma, np.zeros(6)) == np.inf
    cl = s.closest(puma, np.zeros(6))
    assert cl["distance"] == np.inf and cl["obstacle"] is None and cl["segment"] is None
    assert s.motion_is_free(puma, pn.EXAMPLE1_START, pn.EXAMPLE1_GOAL)


def test_motion_through_sphere_is_rejected(puma):
    qa, qb = pn.EXAMPLE1_START, pn.EXAMPLE1_GOAL
    mid = 0.5 * (qa + qb)
    tool_mid = puma.points(mid)["g4"]
    blocker = pumaga.Scene(spheres=[[*tool_mid, 0.1]])
    assert blocker.clearance(puma, qa) > 0 and blocker.clearance(puma, qb) > 0
    assert blocker.clearance(puma, mid) < 0
    assert not blocker.motion_is_free(puma, qa, qb)
    info = blocker.check_motion(puma, qa, qb)
    assert info["free"] is False and 0.0 < info["blocked_at"] < 1.0
    assert info["steps"] >= 1
    # Far away: free, and the smallest clearance is no larger than the end clearances.
    far = pumaga.Scene(spheres=[[3.0, 3.0, 3.0, 0.1]])
    assert far.motion_is_free(puma, qa, qb)
    info = far.check_motion(puma, qa, qb)
    assert info["free"] is True and info["blocked_at"] is None
    assert info["min_clearance"] <= far.clearance(puma, qa) + 1e-12


def test_motion_free_agrees_with_dense_sampling(puma):
    rng = np.random.default_rng(3)
    scene = pumaga.Scene(spheres=[[-0.85, -0.40, 0.50, 0.15]])
    for _ in range(10):
        qa, qb = pn.random_config(rng), pn.random_config(rng)
        if scene.clearance(puma, qa) <= 0 or scene.clearance(puma, qb) <= 0:
            continue
        s = np.linspace(0, 1, 400)
        sampled_min = min(scene.clearance(puma, qa + t * (qb - qa)) for t in s)
        free = scene.motion_is_free(puma, qa, qb, self_collision=False)
        if free:  # conservative: a free verdict is never contradicted by a sample
            assert sampled_min > 0
        if sampled_min < 0:
            assert not free


def test_plate_and_box_clearance(puma):
    q = np.zeros(6)
    g4 = puma.points(q)["g4"]
    # A horizontal plate 0.2 m above the tool point.
    z = g4[2] + 0.2
    plate = pumaga.Scene(plates=[{"corners": [[-1, -1, z], [1, -1, z], [1, 1, z], [-1, 1, z]]}])
    assert plate.clearance(puma, q) == pytest.approx(0.2 - 0.01 - 0.05, abs=1e-9)
    box = pumaga.Scene(boxes=[{"center": [g4[0], g4[1], z + 0.1], "half_extents": [1, 1, 0.1]}])
    assert box.clearance(puma, q) == pytest.approx(0.2 - 0.05, abs=1e-9)
