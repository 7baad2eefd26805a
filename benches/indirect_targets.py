#!/usr/bin/env python3
"""Measures the indirect method (GA path, then the GA time optimizer under the Puma's torque
limits; issue #4, item 6) on Example 1 with 0-3 spheres and on Example 3, seeds 0-4: t_e,
t_e / t_TOPP, compute time, against the thesis' Tables 3.3 and 3.6.

Usage: cargo build --release --bin plan && python3 benches/indirect_targets.py [--seeds N]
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
CASES = [("example1_none", 2.00408), ("example1_sphere1", 2.11442), ("example1_sphere2", 2.374),
         ("example1_sphere3", 3.361), ("example3", 1.63415)]


def run(scenario, seed):
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(PLAN), str(scenario), "--method", "indirect", "--seed", str(seed),
               "--out", out, "--quiet", "--json"]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode not in (0, 3):
            sys.exit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr}")
        return json.loads(p.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    print("| environment | thesis t_e s | t_e median (worst) s | t_e / t_TOPP median | t_c median s | all verified |")
    print("|---|---|---|---|---|---|")
    for name, thesis in CASES:
        rs = [run(ROOT / "scenarios" / "thesis" / f"{name}.toml", s) for s in range(args.seeds)]
        te = [r["metrics"]["t_e"] for r in rs]
        ratio = [r["metrics"]["te_over_ttopp"] or float("nan") for r in rs]
        tc = [r["metrics"]["t_c"] for r in rs]
        ok = all(r["solved"] and r["verification"]["collision_free"] and all(v for _, v in r["verification"]["limits"]) for r in rs)
        print(f"| {name} | {thesis} | {statistics.median(te):.4f} ({max(te):.4f}) | {statistics.median(ratio):.3f} "
              f"| {statistics.median(tc):.1f} | {'yes' if ok else 'NO'} |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
