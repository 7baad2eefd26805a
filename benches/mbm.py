#!/usr/bin/env python3
"""MotionBenchMaker (VAMP's export of the 7 sets x 100 problems per robot, read in place from
../shared/external/mbm or $PUMAGA_MBM_DIR) planned with pumaga's RRT-Connect on the
spherized Panda and UR5, one thread, a 1 s budget per problem: problems solved (path found
and verified by the conservative motion check), median seconds to the first path, to the
shortened path, and with the final verification, the median joint-space length, and the
minimum-time trajectory along the shortened path (TOPP-RA through pumaga's timing under the
URDF velocity limits and the acceleration limits of pumaga_core::mbm::acceleration_limits, verified): its
t_e and the whole planning time, path and trajectory; beside VAMP's RRT-Connect figures on
the same problems. A table per set gives medians and 95th percentiles.

Usage: cargo build --release -p pumaga-bench --bin mbm
       python3 benches/mbm.py [--budget S] [--threads N] [--per-set N] [--no-readme]
Writes the `mbm` section of benches/README.md (`--no-readme`: print only).

VAMP's figures (its resources/README.md and the VAMP benchmark built and run on this 2-core
machine, loaded): Panda 699/699 solved, median 140 us planning, 465 us with simplification,
UR5 689/689, 146 and 561 us; median path lengths 4.90 rad (Panda) and 6.55 rad (UR5).
"""

import argparse
import builtins
import json
import pathlib
import statistics
import subprocess
import sys

from readme_section import command_line, write_section

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release" / "mbm"
VAMP = {
    "panda": {"solved": "699/699", "plan_ms": 0.140, "total_ms": 0.465, "length": 4.90},
    "ur5": {"solved": "689/689", "plan_ms": 0.146, "total_ms": 0.561, "length": 6.55},
}


def run(robot, args):
    cmd = [args.bin, robot, "--budget", str(args.budget), "--threads", str(args.threads)]
    if args.per_set:
        cmd += ["--per-set", str(args.per_set)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr}")
    return [json.loads(line) for line in p.stdout.splitlines() if line.strip()]


def quantile(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * len(v)))] if v else float("nan")


def med_ms(rows, key, q=None):
    v = [r[key] for r in rows if r.get(key) is not None]
    if not v:
        return "-"
    m = f"{1e3 * statistics.median(v):.1f}"
    return m if q is None else f"{m} / {1e3 * quantile(v, q):.1f}"


def with_totals(rows):
    return [dict(r, t_total=r["t_plan"] + r["t_verify"],
                 t_all=r["t_plan"] + r["t_verify"] + r.get("t_time", 0.0)) for r in rows]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--budget", type=float, default=1.0, help="seconds per problem")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--per-set", type=int, default=0, help="first N problems of each set")
    ap.add_argument("--bin", default=str(BIN), help="the mbm binary")
    ap.add_argument("--no-readme", action="store_true")
    args = ap.parse_args()
    rows = []

    def out(line=""):
        builtins.print(line, flush=True)
        rows.append(line)

    out("| robot | problems | usable | solved | first path ms | shortened ms | with verification ms "
        "| length rad (raw) | timed | t_e s | path + trajectory ms | VAMP solved | VAMP plan ms "
        "| VAMP total ms | VAMP length rad |")
    out("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    per_set = {}
    for robot in ("panda", "ur5"):
        res = run(robot, args)
        usable = [r for r in res if r["usable"]]
        solved = [r for r in usable if r["solved"]]
        total = with_totals(solved)
        timed = [r for r in total if r.get("timed")]
        length = statistics.median(r["length"] for r in solved) if solved else float("nan")
        raw = statistics.median(r["raw_length"] for r in solved) if solved else float("nan")
        v = VAMP[robot]
        out(f"| {robot} | {len(res)} | {len(usable)} | {len(solved)} ({100 * len(solved) / max(1, len(usable)):.1f} %) "
            f"| {med_ms(solved, 't_first')} | {med_ms(solved, 't_plan')} | {med_ms(total, 't_total')} "
            f"| {length:.2f} ({raw:.2f}) | {len(timed)} "
            f"| {statistics.median(r['t_e'] for r in timed) if timed else float('nan'):.2f} "
            f"| {med_ms(timed, 't_all')} | {v['solved']} | {v['plan_ms']:.3f} | {v['total_ms']:.3f} "
            f"| {v['length']:.2f} |")
        for r in res:
            per_set.setdefault((robot, r["set"]), []).append(r)
        for r in usable:
            if not r["solved"]:
                print(f"not solved: {robot} {r['set']} {r['index']}", file=sys.stderr)
        for r in res:
            if not r["usable"]:
                print(f"not usable: {robot} {r['set']} {r['index']}: {r['reason']}", file=sys.stderr)
    out()
    out("Per set: medians / 95th percentiles over the solved problems (times in ms).")
    out()
    out("| robot | set | problems | usable | solved | first path | shortened | with verification "
        "| length rad | timed | t_e s | path + trajectory |")
    out("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (robot, s), res in sorted(per_set.items()):
        usable = [r for r in res if r["usable"]]
        solved = with_totals([r for r in usable if r["solved"]])
        timed = [r for r in solved if r.get("timed")]
        med = lambda rows, k: statistics.median(r[k] for r in rows) if rows else float("nan")
        out(f"| {robot} | {s} | {len(res)} | {len(usable)} | {len(solved)} "
            f"| {med_ms(solved, 't_first', 0.95)} | {med_ms(solved, 't_plan', 0.95)} "
            f"| {med_ms(solved, 't_total', 0.95)} | {med(solved, 'length'):.2f} | {len(timed)} "
            f"| {med(timed, 't_e'):.2f} | {med_ms(timed, 't_all', 0.95)} |")
    if not args.no_readme:
        write_section("mbm", "cargo build --release -p pumaga-bench --bin mbm && "
                      + command_line(__file__),
                      f"{args.threads} thread(s), {args.budget} s budget per problem; times are "
                      "medians over the solved problems.\n\n" + "\n".join(rows))


if __name__ == "__main__":
    main()
