#!/usr/bin/env python3
"""Measures the indirect method (GA path, then the timing of its configurations under the
Puma's torque limits; issue #4, item 6) on Example 1 with 0-3 spheres and on Example 3, seeds
0-4, for both interpolations of `[planner.timing]`: `clamped_cubic` (the GA time optimizer of
§3.4) and `topp` (TOPP-RA along the spline path). Reports t_e, t_e / t_TOPP, compute time t_c
and the peak resident memory of the `plan` process, against the thesis' Tables 3.3 and 3.6.

Usage: cargo build --release --bin plan && python3 benches/indirect_targets.py [--seeds N]
       [--interpolation clamped_cubic,topp] [--cases example1_none,example3] [--no-readme]
Prints a Markdown table and rewrites the `indirect_targets` section of benches/README.md with
it, the command and the machine facts (`--no-readme`: print only).
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile

from readme_section import command_line, write_section

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLAN = ROOT / "target" / "release" / "plan"
CASES = [("example1_none", 2.00408), ("example1_sphere1", 2.11442), ("example1_sphere2", 2.374),
         ("example1_sphere3", 3.361), ("example3", 1.63415)]


def run(scenario, seed, interpolation, tmp):
    """One `plan` run; returns (result.json, peak RSS in MB)."""
    text = scenario.read_text()
    if "[planner.timing]" in text:
        sys.exit(f"{scenario}: already has a [planner.timing] table; this script appends one")
    src = pathlib.Path(tmp) / f"{scenario.stem}_{interpolation}.toml"
    src.write_text(text + f'\n[planner.timing]\ninterpolation = "{interpolation}"\n')
    out = pathlib.Path(tmp) / f"out_{scenario.stem}_{interpolation}_{seed}"
    cmd = [str(PLAN), str(src), "--method", "indirect", "--seed", str(seed),
           "--out", str(out), "--quiet"]
    with open(pathlib.Path(tmp) / "stderr.txt", "w") as err:
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(p.pid, 0)
    code = os.waitstatus_to_exitcode(status)
    if code not in (0, 3):
        sys.exit(f"{' '.join(cmd)} failed ({code}): {(pathlib.Path(tmp) / 'stderr.txt').read_text()}")
    # ru_maxrss is in kilobytes on Linux.
    return json.loads((out / "result.json").read_text()), usage.ru_maxrss / 1024.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--interpolation", default="clamped_cubic,topp")
    ap.add_argument("--cases", default=",".join(c for c, _ in CASES))
    ap.add_argument("--no-readme", action="store_true",
                    help="do not rewrite the indirect_targets section of benches/README.md")
    args = ap.parse_args()
    wanted = args.cases.split(",")
    rows = []

    def out(line):
        print(line)
        sys.stdout.flush()
        rows.append(line)

    out("| environment | interpolation | thesis t_e s | t_e median (worst) s | t_e / t_TOPP median (worst) "
        "| t_c median (worst) s | peak RSS max MB | verified |")
    out("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, thesis in CASES:
            if name not in wanted:
                continue
            for interp in args.interpolation.split(","):
                rs = [run(ROOT / "scenarios" / "thesis" / f"{name}.toml", s, interp, tmp)
                      for s in range(args.seeds)]
                res = [r for r, _ in rs]
                te = [r["metrics"]["t_e"] or float("nan") for r in res]
                ratio = [r["metrics"]["te_over_ttopp"] or float("nan") for r in res]
                tc = [r["metrics"]["t_c"] for r in res]
                rss = max(m for _, m in rs)
                ok = sum(r["solved"] and r["verification"]["collision_free"]
                         and all(v for _, v in r["verification"]["limits"]) for r in res)
                out(f"| {name} | {interp} | {thesis} | {statistics.median(te):.4f} ({max(te):.4f}) "
                    f"| {statistics.median(ratio):.3f} ({max(ratio):.3f}) "
                    f"| {statistics.median(tc):.2f} ({max(tc):.2f}) | {rss:.0f} | {ok}/{len(res)} |")
                print("  per seed t_e: " + ", ".join(f"{t:.4f}" for t in te), file=sys.stderr)
    if not args.no_readme:
        write_section("indirect_targets", "cargo build --release --bin plan && " + command_line(__file__),
                      f"Seeds 0-{args.seeds - 1}; torque limits of the Puma (140, 180, 140, 80, 80, 40 N·m); "
                      "t_c is the whole plan, path included.\n\n" + "\n".join(rows))


if __name__ == "__main__":
    main()
