#!/usr/bin/env python3
"""Measures the direct trajectory planner (thesis chapter 4; issue #5, item 6): the release
`plan` binary with `--method trajectory` over seeds 0-4 on the thesis scenarios, with t_e,
t_e / t_TOPP, compute time t_c and peak RSS (/usr/bin/time -v), against the thesis' Tables
4.2, 4.4 and 4.7; with `--indirect`, also the indirect method on Example 1 with 0-3 spheres
(Table 4.3, direct vs indirect).

t_c is wall-clock time on whatever machine runs this: on a shared machine it is inflated by
the other load. The targets: collision-free and torque-feasible, t_e within the thesis'
figure, t_c <= 10 s, peak RSS <= 300 MB, t_e <= 1.3 t_TOPP (t_TOPP of the result's own path;
reported only for spline results).

With `--no-shortcut` the scenarios get `[planner.trajectory] shortcut = false` (temporary
copies): the thesis-faithful pipeline, the spline through the GA's grid sequence itself.

Usage: cargo build --release --bin plan && python3 benches/trajectory_targets.py
           [--seeds N] [--cases a,b,...] [--indirect] [--no-shortcut] [--no-readme]

Prints Markdown tables and rewrites the `trajectory_targets` section of benches/README.md
(`trajectory_targets_no_shortcut` with `--no-shortcut`) with them, the command and the
machine facts (`--no-readme`: print only).
"""

import argparse
import json
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile

from readme_section import command_line, write_section

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLAN = ROOT / "target" / "release" / "plan"
# (scenario, thesis t_e in s or None when the thesis only reports "solved").
CASES = [
    ("example1_none", 1.552),
    ("example1_sphere1", 1.80759),
    ("example1_sphere2", 1.96055),
    ("example1_sphere3", 2.67079),
    ("example1_cyl1", None),
    ("example1_cyl2", None),
    ("example1_cyl3", None),
    ("example1_plate1", None),
    ("example1_plate2", None),
    ("example1_plate3", None),
    ("example3", 1.42842),
    ("example4_free", 2.42217),
    ("example4", 3.85854),
]
TC_TARGET = 10.0
RSS_TARGET_MB = 300.0
TOPP_RATIO_TARGET = 1.3


NO_SHORTCUT = False


def run(scenario, seed, method):
    with tempfile.TemporaryDirectory() as out:
        if NO_SHORTCUT and method == "trajectory":
            text = pathlib.Path(scenario).read_text()
            scenario = pathlib.Path(out) / pathlib.Path(scenario).name
            scenario.write_text(text + "\n[planner.trajectory]\nshortcut = false\n")
        cmd = ["/usr/bin/time", "-v", str(PLAN), str(scenario), "--method", method,
               "--seed", str(seed), "--out", out, "--quiet", "--json"]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode not in (0, 3):
            sys.exit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr}")
        m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr)
        r = json.loads(p.stdout)
        r["rss_mb"] = int(m.group(1)) / 1024.0 if m else float("nan")
        return r


def ok(r):
    v = r["verification"]
    return r["solved"] and v["collision_free"] and all(x for _, x in v["limits"])


def fmt(x, f="{:.4f}"):
    return "-" if x is None or x != x else f.format(x)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--cases", type=str, default="")
    ap.add_argument("--indirect", action="store_true",
                    help="also run the indirect method on Example 1 with 0-3 spheres (Table 4.3)")
    ap.add_argument("--no-shortcut", action="store_true",
                    help="thesis-faithful: no off-grid shortcuts before the spline stage")
    ap.add_argument("--no-readme", action="store_true",
                    help="do not rewrite this script's section of benches/README.md")
    args = ap.parse_args()
    global NO_SHORTCUT
    NO_SHORTCUT = args.no_shortcut
    wanted = set(args.cases.split(",")) if args.cases else None
    rows = []

    def out(line):
        print(line)
        sys.stdout.flush()
        rows.append(line)

    out("Direct method (--method trajectory%s), seeds 0-%d; torque limits 140, 180, 140, 80, 80, 40 N·m. "
        "Targets: every seed verified, t_e within the thesis' figure, t_c <= %g s, peak RSS <= %g MB, "
        "t_e <= %g t_TOPP.\n"
        % (", shortcut = false" if NO_SHORTCUT else "", args.seeds - 1, TC_TARGET, RSS_TARGET_MB,
           TOPP_RATIO_TARGET))
    out("| scenario | thesis t_e s | t_e median (worst) s | t_e/t_TOPP median (worst) | interpolation "
        "| t_c median (worst) s | peak RSS MB | all verified | targets |")
    out("|---|---|---|---|---|---|---|---|---|")
    direct = {}
    for name, thesis in CASES:
        if wanted and name not in wanted:
            continue
        rs = [run(ROOT / "scenarios" / "thesis" / f"{name}.toml", s, "trajectory")
              for s in range(args.seeds)]
        direct[name] = rs
        solved = [r for r in rs if ok(r)]
        te = [r["metrics"]["t_e"] for r in solved]
        ratio = [r["metrics"]["te_over_ttopp"] for r in solved if r["metrics"]["te_over_ttopp"]]
        tc = [r["metrics"]["t_c"] for r in rs]
        rss = max(r["rss_mb"] for r in rs)
        interp = sorted({r.get("interpolation") or "-" for r in solved})
        all_ok = len(solved) == len(rs)
        hit = all_ok and max(tc) <= TC_TARGET and rss <= RSS_TARGET_MB
        if thesis is not None and te:
            hit = hit and max(te) <= thesis
        if ratio and len(ratio) == len(solved):
            hit = hit and max(ratio) <= TOPP_RATIO_TARGET
        out(f"| {name} | {fmt(thesis)} | "
            f"{fmt(statistics.median(te)) if te else '-'} ({fmt(max(te)) if te else '-'}) | "
            f"{fmt(statistics.median(ratio), '{:.3f}') if ratio else '-'} "
            f"({fmt(max(ratio), '{:.3f}') if ratio else '-'}) | {'/'.join(interp)} | "
            f"{statistics.median(tc):.1f} ({max(tc):.1f}) | {rss:.0f} | "
            f"{'yes' if all_ok else f'{len(solved)}/{len(rs)}'} | {'met' if hit else 'NOT met'} |")
    if args.indirect:
        out("\nDirect vs indirect (Table 4.3), Example 1, medians over the seeds:\n")
        out("| obstacles | indirect t_e s | indirect d_s m | indirect t_c s | direct t_e s "
            "| direct d_s m | direct t_c s | thesis indirect / direct t_e s |")
        out("|---|---|---|---|---|---|---|---|")
        thesis = {"example1_none": (2.00408, 1.68652), "example1_sphere1": (2.11442, 1.80759),
                  "example1_sphere2": (2.37418, 1.96055), "example1_sphere3": (3.36064, 2.67079)}
        for name, (ti, td) in thesis.items():
            if wanted and name not in wanted:
                continue
            ind = [run(ROOT / "scenarios" / "thesis" / f"{name}.toml", s, "indirect")
                   for s in range(args.seeds)]
            dr = direct.get(name) or [run(ROOT / "scenarios" / "thesis" / f"{name}.toml", s,
                                          "trajectory") for s in range(args.seeds)]

            def med(rs, key):
                xs = [r["metrics"][key] for r in rs if ok(r) and r["metrics"][key] is not None]
                return statistics.median(xs) if xs else None

            out(f"| {name} | {fmt(med(ind, 't_e'))} | {fmt(med(ind, 'd_s'))} | "
                f"{fmt(med(ind, 't_c'), '{:.1f}')} | {fmt(med(dr, 't_e'))} | {fmt(med(dr, 'd_s'))} | "
                f"{fmt(med(dr, 't_c'), '{:.1f}')} | {ti} / {td} |")
    if not args.no_readme:
        section = "trajectory_targets_no_shortcut" if NO_SHORTCUT else "trajectory_targets"
        write_section(section, "cargo build --release --bin plan && " + command_line(__file__),
                      "\n".join(rows))


if __name__ == "__main__":
    main()
