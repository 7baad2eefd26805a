#!/usr/bin/env python3
"""Measures the GA path planner on the thesis scenarios (issue #3, item 8): for each
environment and seeds 0-4, d_s, d_e, wall time and peak resident memory of one `plan` process
with 1 and with 2 threads, and checks that both thread counts give the identical path.

Usage: cargo build --release --bin plan && python3 benches/path_targets.py [--seeds N]
Prints a Markdown table (median and worst over the seeds) for the README.
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLAN = ROOT / "target" / "release" / "plan"
# (scenario, bar on d_s in m: the lower of the thesis figure and OMPL BIT* (issue #3))
CASES = [
    ("example1_none", 3.7358),
    ("example1_sphere1", 3.8029),
    ("example1_sphere2", 3.97),
    ("example1_sphere3", 3.97),
    ("example1_cyl1", 3.7692),
    ("example1_cyl2", 4.07),
    ("example1_cyl3", 4.12),
    ("example1_plate1", 3.9348),
    ("example1_plate2", 4.5412),
    ("example1_plate3", 4.9628),
    ("example3", 4.28),
]


def run(scenario, seed, threads):
    with tempfile.TemporaryDirectory() as out:
        cmd = ["/usr/bin/time", "-f", "%e %M", str(PLAN), str(scenario), "--method", "path",
               "--seed", str(seed), "--threads", str(threads), "--out", out, "--quiet", "--json"]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode not in (0, 3):
            sys.exit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr}")
        wall, rss_kb = p.stderr.strip().splitlines()[-1].split()
        r = json.loads(p.stdout)
        return {
            "solved": r["solved"] and r["verification"]["collision_free"],
            "d_s": r["metrics"]["d_s"],
            "d_e": r["metrics"]["d_e"],
            "wall": float(wall),
            "rss_mb": int(rss_kb) / 1024.0,
            "q": r["q"],
        }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    print("| environment | d_s median (worst) m | bar | met | wall 2 thr median (worst) s | wall 1 thr median s | 2thr/1thr | peak RSS MB | same result 1/2 thr |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, bar in CASES:
        scen = ROOT / "scenarios" / "thesis" / f"{name}.toml"
        two = [run(scen, s, 2) for s in range(args.seeds)]
        one = [run(scen, s, 1) for s in range(args.seeds)]
        ds = [r["d_s"] for r in two]
        med = statistics.median(ds)
        w2 = [r["wall"] for r in two]
        w1 = [r["wall"] for r in one]
        same = all(a["q"] == b["q"] for a, b in zip(one, two))
        solved = all(r["solved"] for r in two + one)
        print(f"| {name} | {med:.4f} ({max(ds):.4f}) | {bar} | {'yes' if med <= bar and solved else 'NO'} "
              f"| {statistics.median(w2):.2f} ({max(w2):.2f}) | {statistics.median(w1):.2f} "
              f"| {sum(w2) / sum(w1):.2f} | {max(r['rss_mb'] for r in two + one):.0f} | {'yes' if same else 'NO'} |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
