"""The optional plotting helpers, and that importing pumaga does not need matplotlib."""

import subprocess
import sys

import numpy as np
import pytest

import pumaga


def test_import_does_not_load_matplotlib():
    code = "import sys, pumaga; pumaga.Robot.puma560(); print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def _agg():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")


def _scene():
    return pumaga.Scene(
        spheres=[[-0.85, -0.40, 0.50, 0.15]],
        capsules=[[0.5, 0.5, 0, 0.5, 0.5, 0.5, 0.05]],
        plates=[{"corners": [[1, 0, 0], [1, 1, 0], [1, 1, 1], [1, 0, 1]]}],
        boxes=[{"center": [0, 1, 0], "half_extents": [0.1, 0.1, 0.1]}],
    )


QA = np.radians([59.09, -145.38, 13.03, 1.13, 31.68, 0])
QB = np.radians([-34.65, -169.14, 58.56, 0, 15.78, 0])


def _equal_axes(ax):
    spans = [np.diff(lim)[0] for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    np.testing.assert_allclose(spans, spans[0], rtol=1e-9)
    np.testing.assert_allclose(ax.get_box_aspect() / ax.get_box_aspect()[0], 1, rtol=1e-9)
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x [m]", "y [m]", "z [m]")


def test_plot_scene_has_equal_scale_and_labels():
    _agg()
    from pumaga.plot import plot_scene

    ax = plot_scene(pumaga.Scene(boxes=[{"center": [0, 0, 0], "half_extents": [2, 0.1, 0.1]}]))
    _equal_axes(ax)
    # The long box fits, and its extent sets the (common) span.
    assert ax.get_xlim()[0] <= -2 and ax.get_xlim()[1] >= 2
    assert np.diff(ax.get_zlim())[0] >= 4


def test_plot_robot_draws_capsules_start_goal_legend_and_path():
    _agg()
    from matplotlib.colors import to_rgba
    from pumaga.plot import GOAL_COLOR, START_COLOR, plot_robot

    r = pumaga.Robot.puma560()
    qs = [QA + t * (QB - QA) for t in np.linspace(0, 1, 5)]
    ax = plot_robot(r, qs, scene=_scene())
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["obstacles", "start", "goal", "between", "tool path"]
    path = ax.lines[-1].get_data_3d()
    np.testing.assert_allclose(path[0][-1], r.fk(QB)[0, 3])
    assert len(path[0]) == 5
    # Capsules as surfaces with their radius (a cylinder and two end spheres, one sphere for
    # a zero-length segment) at the start, the goal and the 3 configurations between.
    roles = [c.get_gid() for c in ax.collections]
    per_config = sum(2 + (a != b) for a, b, _ in r.segments)
    assert roles.count("start") == roles.count("goal") == per_config
    assert roles.count("between") == 3 * per_config
    # Each in its own colour (the shading keeps the hue: the dominant channel).
    for role, c in (("start", START_COLOR), ("goal", GOAL_COLOR)):
        face = next(x for x in ax.collections if x.get_gid() == role).get_facecolor()
        assert np.argmax(face[:, :3].mean(axis=0)) == np.argmax(to_rgba(c)[:3])
    _equal_axes(ax)
    # The view holds the capsules (the tool point grown by the radius).
    tool = r.fk(QA)[:3, 3]
    for lim, x in zip((ax.get_xlim(), ax.get_ylim(), ax.get_zlim()), tool):
        assert lim[0] <= x - 0.05 and x + 0.05 <= lim[1]
    with pytest.raises(ValueError, match="q_list"):
        plot_robot(r, [])


@pytest.fixture(scope="module")
def timed(repo):
    s = pumaga.load_scenario(repo / "scenarios/thesis/example1_none.toml")
    return s, pumaga.plan(s, method="indirect", timing={"interpolation": "topp"})


def test_plot_profiles_draws_every_quantity_with_limits(timed):
    _agg()
    from pumaga.plot import plot_profiles

    s, r = timed
    fig = plot_profiles(r, s.limits)
    axes = fig.axes
    assert [a.get_ylabel() for a in axes] == ["q [rad]", "q̇ [rad/s]", "q̈ [rad/s²]", "τ [N·m]",
                                              "P [W]"]
    tau_ax = axes[3]
    dashed = [l for l in tau_ax.lines if l.get_linestyle() == "--"]
    assert sorted(abs(l.get_ydata()[0]) for l in dashed) == sorted(
        list(s.limits["torque"]) * 2)
    # The torque curves are the result's torques.
    smp = r.sample(r.duration / 1000)
    np.testing.assert_allclose(tau_ax.lines[0].get_ydata(), smp["tau"][:, 0])
    path = pumaga.plan(s, method="path")
    with pytest.raises(ValueError, match="untimed"):
        plot_profiles(path)


def test_plot_convergence_draws_the_best_of_every_generation(timed):
    _agg()
    from pumaga.plot import plot_convergence

    s, _ = timed
    r = pumaga.plan(s, method="path", path={"front_end": False})
    ax = plot_convergence(r)
    best = ax.lines[-1].get_ydata()
    np.testing.assert_allclose(best, [min(h) for h in r.history])
    assert ax.get_ylabel() == "best d_s [m]"
    with pytest.raises(ValueError, match="history"):
        plot_convergence(pumaga.plan(s, method="rrt_connect"))


def test_animate_writes_a_gif_that_moves(timed, tmp_path):
    _agg()
    from PIL import Image
    from pumaga.plot import animate

    s, r = timed
    f = animate(r, s.robot, tmp_path / "motion.gif", fps=8)
    im = Image.open(f)
    assert im.n_frames == int(np.ceil(r.duration * 8)) + 1
    first = np.asarray(im.convert("RGB"))
    im.seek(im.n_frames - 1)
    last = np.asarray(im.convert("RGB"))
    assert first.shape == last.shape and (first != last).any()
