"""Plans the MotionBenchMaker problems on a Ray cluster and prints a table per problem set.

    RAY_ADDRESS=ray://head:10001 python examples/mbm_ray.py --robot panda
    python examples/mbm_ray.py --robot ur5 --sets table_pick,box --limit 20   # a local Ray

The problems are MotionBenchMaker's as VAMP exports them (`mbm_<robot>.json`, read in place
from `$PUMAGA_MBM_DIR` or `../shared/external/mbm`; never copied into the repository), on
the spherized robots with VAMP's cylinders-as-capsules. The Panda checks its SRDF's
self-collision pairs; the UR5's SRDF leaves a pair enabled that overlaps in every
configuration, so the UR5 problems are planned without self-collision checks (VAMP uses its
own list of pairs; `benches/mbm.rs` does too). Problems VAMP finds invalid are left out;
those whose start or goal our exact model rejects count as not usable. Each problem:
`rrt_connect`, seed 0, one thread, a 1 s budget, on whatever Ray cluster `RAY_ADDRESS`
names (a local one when unset), through `pumaga.plan_batch(..., executor="ray")`.
"""

import argparse
import json
import os
import pathlib
import statistics
import sys
import time

import numpy as np

import pumaga

ROOT = pathlib.Path(__file__).resolve().parents[1]


def data_dir():
    env = os.environ.get("PUMAGA_MBM_DIR")
    candidates = [pathlib.Path(env)] if env else []
    candidates += [ROOT.parent / "shared/external/mbm", ROOT.parent.parent / "shared/external/mbm"]
    for c in candidates:
        if (c / "mbm_panda.json").exists():
            return c
    raise SystemExit("no MotionBenchMaker data: set PUMAGA_MBM_DIR")


def rotation(quat_xyzw):
    x, y, z, w = quat_xyzw
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rpy(r):
    """Roll, pitch, yaw of R = Rz(yaw) Ry(pitch) Rx(roll) (the URDF convention)."""
    return [np.arctan2(r[2, 1], r[2, 2]), np.arcsin(np.clip(-r[2, 0], -1, 1)),
            np.arctan2(r[1, 0], r[0, 0])]


def scene(obstacles):
    boxes, capsules = [], []
    for o in obstacles:
        r = rotation(o["quat_xyzw"])
        p = np.asarray(o["position"], float)
        if o["type"] == "box":
            boxes.append({"center": p, "half_extents": o["half_extents"], "rpy": rpy(r)})
        else:  # cylinder: its axis is the local z axis, `length` the full length
            half = r[:, 2] * o["length"] / 2
            capsules.append({"a": p - half, "b": p + half, "radius": o["radius"]})
    return pumaga.Scene(boxes=boxes, capsules=capsules)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", choices=["panda", "ur5"], default="panda")
    ap.add_argument("--sets", help="comma-separated problem sets (default: all)")
    ap.add_argument("--limit", type=int, help="at most this many problems per set")
    ap.add_argument("--time-budget", type=float, default=1.0)
    a = ap.parse_args()
    d = data_dir()
    data = json.loads((d / f"mbm_{a.robot}.json").read_text())
    urdf = d / "robots" / f"{a.robot}_spherized.urdf"
    if a.robot == "panda":
        robot, self_collision = pumaga.Robot.from_urdf(urdf, srdf=d / "robots/panda.srdf"), True
    else:
        robot, self_collision = pumaga.Robot.from_urdf(urdf, self_collision=False), False
    sets = a.sets.split(",") if a.sets else sorted(data["problems"])
    jobs, where = [], []
    for name in sets:
        problems = [p for p in data["problems"][name] if p.get("vamp_valid", True)]
        for p in problems[: a.limit]:
            jobs.append({"robot": robot, "start": p["start"], "goal": p["goals"][0],
                         "scene": scene(p["obstacles"]), "self_collision": self_collision})
            where.append(name)
    t0 = time.perf_counter()
    results = pumaga.plan_batch(jobs, executor="ray", method="rrt_connect", seed=0,
                                time_budget=a.time_budget, progress=True)
    wall = time.perf_counter() - t0
    print(f"MotionBenchMaker {a.robot}: {len(jobs)} problems on Ray in {wall:.1f} s "
          f"(rrt_connect, seed 0, 1 thread each, {a.time_budget} s budget)\n")
    print("| set | problems | usable | solved | median t_first ms | median t_c ms | "
          "median length rad |")
    print("|---|---|---|---|---|---|---|")
    for name in sets:
        rs = [r for r, w in zip(results, where) if w == name]
        usable = [r for r in rs if isinstance(r, pumaga.Result)]
        solved = [r for r in usable if r.solved and r.verification["passed"]]
        def med(xs, digits=1):
            return f"{statistics.median(xs):.{digits}f}" if xs else "-"

        first = [1e3 * r.metrics["t_first"] for r in solved if r.metrics.get("t_first")]
        tc = [1e3 * r.metrics["t_c"] for r in solved]
        length = [float(np.linalg.norm(np.diff(r.q, axis=0), axis=1).sum()) for r in solved]
        print(f"| {name} | {len(rs)} | {len(usable)} | {len(solved)} | {med(first)} | "
              f"{med(tc)} | {med(length, 2)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
