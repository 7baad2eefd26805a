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


def test_plot_robot_draws_robot_obstacles_and_path():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from pumaga.plot import plot_robot

    r = pumaga.Robot.puma560()
    scene = pumaga.Scene(
        spheres=[[-0.85, -0.40, 0.50, 0.15]],
        capsules=[[0.5, 0.5, 0, 0.5, 0.5, 0.5, 0.05]],
        plates=[{"corners": [[1, 0, 0], [1, 1, 0], [1, 1, 1], [1, 0, 1]]}],
        boxes=[{"center": [0, 1, 0], "half_extents": [0.1, 0.1, 0.1]}],
    )
    qa = np.radians([59.09, -145.38, 13.03, 1.13, 31.68, 0])
    qb = np.radians([-34.65, -169.14, 58.56, 0, 15.78, 0])
    qs = [qa + t * (qb - qa) for t in np.linspace(0, 1, 5)]
    ax = plot_robot(r, qs, scene=scene)
    # 7 capsule axes x 5 configurations + the tool path.
    assert len(ax.lines) == 7 * 5 + 1
    path = ax.lines[-1].get_data_3d()
    np.testing.assert_allclose(path[0][-1], r.fk(qb)[0, 3])
    assert len(ax.collections) >= 4
    with pytest.raises(ValueError, match="q_list"):
        plot_robot(r, [])
