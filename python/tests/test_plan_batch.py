"""pumaga.plan_batch: many problems on local threads, a process pool, a local Ray instance
and a Dask LocalCluster give the results of a sequential loop, in order, with per-problem
errors returned."""

import concurrent.futures
import json
import time

import numpy as np
import pytest

import pumaga

DEG = np.pi / 180.0
START = np.array([59.09, -145.38, 13.03, 1.13, 31.68, 0.0]) * DEG
GOAL = np.array([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]) * DEG


def problems(n=6):
    """n Puma problems: Example 1's start and goal with a sphere moved around."""
    robot = pumaga.Robot.puma560()
    out = []
    for k in range(n):
        scene = pumaga.Scene(spheres=[[-0.85, -0.40 + 0.05 * k, 0.50, 0.15]])
        out.append(pumaga.PlanningProblem(robot, START, GOAL, scene))
    return out


def comparable(r):
    assert isinstance(r, pumaga.Result), r
    d = json.loads(r.to_json())
    for k in ("t_c", "t_first"):
        d["metrics"].pop(k, None)
    d.pop("timings", None)
    d.pop("threads", None)
    return d


KW = dict(method="rrt_connect", seed=3)


@pytest.fixture(scope="module")
def sequential():
    return [comparable(pumaga.plan(p, **KW)) for p in problems()]


def test_local_threads_match_a_sequential_loop(sequential):
    seen = []
    results = pumaga.plan_batch(problems(), progress=lambda done, total: seen.append((done, total)),
                                **KW)
    assert [comparable(r) for r in results] == sequential
    assert seen == [(k, 6) for k in range(1, 7)]
    assert all(r.threads == 1 for r in results)


def test_per_problem_errors_are_returned(sequential):
    robot = pumaga.Robot.puma560()
    batch = problems(2) + [
        {"robot": robot, "start": START[:5], "goal": GOAL},   # bad input
        {"robot": robot, "start": START, "goal": GOAL, "method": "path",
         "path": {"no_such_key": 1}},                         # bad parameter
    ]
    out = pumaga.plan_batch(batch, **KW)
    assert [comparable(r) for r in out[:2]] == sequential[:2]
    assert isinstance(out[2], ValueError) and "`start`" in str(out[2])
    assert isinstance(out[3], ValueError) and "no_such_key" in str(out[3])
    with pytest.raises(TypeError, match=r"`problems\[0\]`"):
        pumaga.plan_batch([42])
    with pytest.raises(TypeError, match="`executor`"):
        pumaga.plan_batch(problems(1), executor=42)
    with pytest.raises(ValueError, match="`executor`"):
        pumaga.plan_batch(problems(1), executor="spark")


def test_scenarios_in_a_process_pool(repo):
    paths = [repo / "scenarios/thesis" / f"example1_{n}.toml" for n in ("none", "sphere1")]
    scenarios = [pumaga.load_scenario(p) for p in paths]
    kw = dict(method="rrt_connect", seed=1)
    alone = [comparable(pumaga.plan(s, **kw)) for s in scenarios]
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        out = pumaga.plan_batch(scenarios, executor=pool, **kw)
    assert [comparable(r) for r in out] == alone


def test_ray_local_instance(sequential):
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install pumaga[ray])")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        out = pumaga.plan_batch(problems(), executor="ray", **KW)
    finally:
        ray.shutdown()
    assert [comparable(r) for r in out] == sequential


def test_dask_local_cluster(sequential):
    distributed = pytest.importorskip("distributed", reason="Dask distributed is not installed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            out = pumaga.plan_batch(problems(), executor=client, **KW)
    assert [comparable(r) for r in out] == sequential


def test_ctrl_c_stops_a_batch(repo, tmp_path):
    from test_plan import sigint_when

    script = """
    import sys, time, numpy as np, pumaga
    s = pumaga.load_scenario(sys.argv[1])
    print("planning", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    pumaga.plan_batch([s] * 4, max_workers=2, method="path", path={"front_end": False,
                      "ga": {"max_generations": 1000000, "stall_generations": None}})
    print("finished", time.perf_counter() - t0)
    """

    def ready(line):
        if "planning" in line:
            time.sleep(1.5)
            return True
        return False

    _, err, elapsed = sigint_when(script, repo / "scenarios/thesis/example1_sphere1.toml",
                                  tmp_path, ready)
    assert elapsed < 5.0, elapsed


def test_mbm_ray_example_prints_its_table(repo):
    """examples/mbm_ray.py on a few MotionBenchMaker problems and a local Ray instance
    (skipped where the data of ../shared/external/mbm is not present)."""
    pytest.importorskip("ray", reason="Ray is not installed (pip install pumaga[ray])")
    import os
    import subprocess
    import sys

    data = [repo.parent / "shared/external/mbm", repo.parent.parent / "shared/external/mbm"]
    if not os.environ.get("PUMAGA_MBM_DIR") and not any((d / "mbm_panda.json").exists()
                                                        for d in data):
        pytest.skip("no MotionBenchMaker data (PUMAGA_MBM_DIR or ../shared/external/mbm)")
    r = subprocess.run(
        [sys.executable, str(repo / "examples/mbm_ray.py"), "--robot", "panda", "--sets",
         "table_pick", "--limit", "3"],
        capture_output=True, text=True, timeout=600, env={**os.environ, "RAY_ADDRESS": ""},
    )
    assert r.returncode == 0, r.stderr[-2000:]
    row = next(line for line in r.stdout.splitlines() if line.startswith("| table_pick"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == "3" and int(cells[3]) >= 1, row
