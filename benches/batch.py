"""Throughput of pumaga.plan_batch: the same problems on 1 and 2 workers, side by side.

Problems: Example 1's start and goal (Puma 560) with one sphere of radius 0.15 m at a
different place per problem (seeded), each planned by `path` with the default parameters,
seed 0, one thread per plan. Every executor is run with 1 and then 2 workers in one run;
throughput = problems / wall time, and the results of every run are checked equal to those
of the first (the same seed gives the same result on any executor).

Needs the installed package (`pip install .` or the wheel of scripts/test.sh); Ray and Dask
rows only where those are installed. Writes the `batch` section of benches/README.md unless
--no-readme.
"""

import argparse
import concurrent.futures
import json
import pathlib
import sys
import time

import numpy as np

import pumaga

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from readme_section import command_line, write_section  # noqa: E402

DEG = np.pi / 180.0
START = np.array([59.09, -145.38, 13.03, 1.13, 31.68, 0.0]) * DEG
GOAL = np.array([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]) * DEG


def problems(n, seed=2011):
    robot = pumaga.Robot.puma560()
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        c = rng.uniform([-1.0, -0.8, 0.0], [0.2, 0.2, 0.9])
        try:
            scene = pumaga.Scene(spheres=[[*c, 0.15]])
            out.append(pumaga.PlanningProblem(robot, START, GOAL, scene))
        except ValueError:
            continue  # start or goal in collision: another place
    return out


def key(r):
    if not isinstance(r, pumaga.Result):
        return repr(r)
    d = json.loads(r.to_json())
    for k in ("t_c", "t_first"):
        d["metrics"].pop(k, None)
    d.pop("timings", None)
    return json.dumps(d, sort_keys=True)


def run(name, workers, batch, kw):
    if name == "threads":
        t0 = time.perf_counter()
        out = pumaga.plan_batch(batch, max_workers=workers, **kw)
        return time.perf_counter() - t0, out
    if name == "processes":
        with concurrent.futures.ProcessPoolExecutor(workers) as pool:
            pool.submit(int).result()  # workers started before the clock
            t0 = time.perf_counter()
            out = pumaga.plan_batch(batch, executor=pool, **kw)
            return time.perf_counter() - t0, out
    if name == "ray":
        import ray
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        try:
            pumaga.plan_batch(batch[:workers], executor="ray", **kw)  # workers warm
            t0 = time.perf_counter()
            out = pumaga.plan_batch(batch, executor="ray", **kw)
            return time.perf_counter() - t0, out
        finally:
            ray.shutdown()
    if name == "dask":
        import distributed
        with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster:
            with distributed.Client(cluster) as client:
                pumaga.plan_batch(batch[:workers], executor=client, **kw)
                t0 = time.perf_counter()
                out = pumaga.plan_batch(batch, executor=client, **kw)
                return time.perf_counter() - t0, out
    raise ValueError(name)


def available(name):
    if name in ("threads", "processes"):
        return True
    try:
        __import__({"ray": "ray", "dask": "distributed"}[name])
        return True
    except ImportError:
        return False


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", type=int, default=100)
    ap.add_argument("--executors", default="threads,processes,ray,dask")
    ap.add_argument("--no-readme", action="store_true")
    a = ap.parse_args()
    batch = problems(a.problems)
    kw = dict(method="path", seed=0)
    rows, reference = [], None
    for name in a.executors.split(","):
        if not available(name):
            print(f"{name}: not installed, skipped", file=sys.stderr)
            continue
        wall = {}
        for workers in (1, 2):
            wall[workers], out = run(name, workers, batch, kw)
            keys = [key(r) for r in out]
            reference = reference or keys
            if keys != reference:
                raise SystemExit(f"{name} with {workers} workers: results differ from the first run")
            print(f"{name} {workers}: {wall[workers]:.2f} s", file=sys.stderr)
        solved = sum(isinstance(r, pumaga.Result) and r.solved for r in out)
        rows.append((name, solved, wall[1], wall[2]))
    lines = [f"{a.problems} problems (`path`, seed 0, one thread per plan); results identical on "
             "every executor and worker count.", "",
             "| executor | solved | 1 worker: s | problems/s | 2 workers: s | problems/s | speed-up |",
             "|---|---|---|---|---|---|---|"]
    for name, solved, w1, w2 in rows:
        n = a.problems
        lines.append(f"| {name} | {solved}/{n} | {w1:.2f} | {n / w1:.1f} | {w2:.2f} | "
                     f"{n / w2:.1f} | {w1 / w2:.2f}× |")
    body = "\n".join(lines)
    print(body)
    if not a.no_readme:
        write_section("batch", command_line(__file__), body)


if __name__ == "__main__":
    main()
