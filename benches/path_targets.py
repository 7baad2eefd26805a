#!/usr/bin/env python3
"""Measures the GA path planner on the thesis scenarios (issue #3, item 8): for each
environment and seeds 0-4, d_s, d_e, wall time and peak resident memory of one `plan` process
with 1 and with 2 threads, and checks that both thread counts give the identical path.

Usage: cargo build --release --bin plan && python3 benches/path_targets.py [--seeds N] [--repeat R]
       [--cases a,b] [--profile] [--no-readme]
Prints a Markdown table (median and worst over the seeds) and rewrites the `path_targets`
section of benches/README.md with it, the command and the machine facts (`--no-readme`:
print only).

How the 2-thread / 1-thread ratio is measured: the column `2thr/1thr` is the summed wall time
of the five 2-thread processes over the summed wall time of the five 1-thread processes, each
the whole `plan` process (start, scenario loading, planning, verification, result.json and
the PNG plots the CLI draws), timed with perf_counter around the process. Each (seed, thread
count) runs `--repeat` times (default 5; 2-thread and 1-thread runs interleaved, after an
untimed warm-up pair) and the median of its wall times counts; all repeats must give the
identical path.

The column `machine bound` is what the machine allows at the time: interleaved with the
others, two 1-thread processes of the same plan run at once (nothing shared but the machine),
and half their wall time (until both end) over the 1-thread wall time is the ratio a plan
split perfectly in two halves would reach. It is 0.5 on a machine whose two cores do not
slow each other down; on this virtual machine it has read 0.50-0.62, moving with the host's
load. Wall times are only meaningful on an otherwise idle machine; on a virtual
machine they also move with the host's load (repeat the table to see by how much). The
column `steal %` is the share of the machine's CPU time during the row that the host took
from its vCPUs (/proc/stat): a stolen vCPU stalls a 2-thread plan at the other thread's next
dependency, so the 2-thread ratio suffers more from it than the machine bound does.
`--profile` adds a table that does not depend on the load: each plan runs again with
`PUMAGA_PROFILE=1` (the planner then reports per phase the thread CPU time of its serial parts
and of every parallel task, see crates/ga/src/engine/profile.rs) and the process CPU time is
read from getrusage. With T1 = CPU time of the 1-thread process, P = the CPU time of its
parallel regions (the island GA, the relaxation sweeps) and S = T1 - P
everything serial (process start, loading, migration, shortcuts, verification, output), the
ideal 2-thread time is S + L, L = the regions' tasks scheduled longest-first on 2 threads
(Amdahl with the real task sizes), and the observed one S + C, C = the CPU time of the busier
of the 2 threads in each region of the 2-thread run (the regions' critical path: less than L
when the second thread got little of the work, e.g. woken too late for regions of tens of
microseconds on a loaded machine). The ratios (S + L) / T1 and (S + C) / T1 are printed.
"""

import argparse
import json
import os
import pathlib
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

from readme_section import command_line, write_section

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


def run(scenario, seed, threads, copies=1):
    """One `plan` process (or `copies` identical ones started together, each with its own
    output folder): its wall time (perf_counter around the process; with copies, until the
    last one ends) and peak RSS (its own rusage, from wait4)."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(PLAN), str(scenario), "--method", "path", "--seed", str(seed),
               "--threads", str(threads), "--quiet", "--json"]
        outs = [(tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+"))
                for _ in range(copies)]
        t0 = time.perf_counter()
        procs = [subprocess.Popen(cmd + ["--out", f"{out}/{i}"], stdout=so, stderr=se, text=True)
                 for i, (so, se) in enumerate(outs)]
        ends = [os.wait4(p.pid, 0) for p in procs]
        wall = time.perf_counter() - t0
        results = []
        for p, (_, status, usage), (so, se) in zip(procs, ends, outs):
            p.returncode = os.waitstatus_to_exitcode(status)
            so.seek(0)
            se.seek(0)
            if p.returncode not in (0, 3):
                sys.exit(f"{' '.join(cmd)} failed ({p.returncode}): {se.read()}")
            r = json.loads(so.read())
            so.close()
            se.close()
            results.append({
                "solved": r["solved"] and r["verification"]["collision_free"],
                "d_s": r["metrics"]["d_s"],
                "d_e": r["metrics"]["d_e"],
                "wall": wall,
                "rss_mb": usage.ru_maxrss / 1024.0,
                "q": r["q"],
            })
        return results[0]


def cpu_ticks():
    """(steal, all) jiffies of the machine's CPUs so far (/proc/stat; None elsewhere)."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal [guest guest_nice: within user]
    return v[7], sum(v[:8])


def steal_percent(t0, t1):
    """Share of the CPU time between two `cpu_ticks` that the host took from this virtual
    machine (its vCPUs were ready to run but not running), in per cent."""
    if t0 is None or t1 is None or t1[1] == t0[1]:
        return float("nan")
    return 100.0 * (t1[0] - t0[0]) / (t1[1] - t0[1])


def summary(runs):
    """The first run's result with the median wall time of all and their largest RSS."""
    assert all(r["q"] == runs[0]["q"] for r in runs), "same seed, different path"
    r = dict(runs[0])
    r["wall"] = statistics.median(x["wall"] for x in runs)
    r["rss_mb"] = max(x["rss_mb"] for x in runs)
    return r


def timed_pair(scenario, seed, repeat):
    """`repeat` runs with 2 threads, `repeat` with 1 and `repeat` of two 1-thread processes
    at once, interleaved (2, 1, 1+1, 2, 1, 1+1, ...) so that a drift of the machine's speed
    touches all alike; their `summary`s."""
    two, one, both = [], [], []
    for _ in range(repeat):
        two.append(run(scenario, seed, 2))
        one.append(run(scenario, seed, 1))
        both.append(run(scenario, seed, 1, copies=2))
    return summary(two), summary(one), summary(both)


WORK = re.compile(r"work: serial ([0-9.]+) ms \+ parallel ([0-9.]+) ms .*critical path ([0-9.]+) ms"
                  r".*2 threads \(lpt\) ([0-9.]+) ms")


def profiled(scenario, seed, threads):
    """(process CPU s, in-planner serial s, parallel s, critical-path s, lpt2 s) of one run."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(PLAN), str(scenario), "--method", "path", "--seed", str(seed),
               "--threads", str(threads), "--out", out, "--quiet", "--json"]
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        p = subprocess.run(cmd, capture_output=True, text=True,
                           env={**os.environ, "PUMAGA_PROFILE": "1"})
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if p.returncode not in (0, 3):
            sys.exit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr}")
        m = WORK.search(p.stderr)
        serial, par, crit, lpt = (float(x) / 1e3 for x in m.groups())
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        # `critical path` and `lpt` include the planner's serial part.
        return cpu, serial, par, crit - serial, lpt - serial


def profile_table(cases, seeds):
    print()
    print("| environment | 1 thr CPU ms | parallel ms | serial ms (in planner) | ideal 2thr/1thr | observed critical path 2thr/1thr |")
    print("|---|---|---|---|---|---|")
    for name, _ in cases:
        scen = ROOT / "scenarios" / "thesis" / f"{name}.toml"
        t1 = s_in = p1 = l1 = c2 = 0.0
        for s in range(seeds):
            cpu, serial, par, _, lpt = profiled(scen, s, 1)
            _, _, _, crit, _ = profiled(scen, s, 2)
            t1 += cpu
            s_in += serial
            p1 += par
            l1 += lpt
            c2 += crit
        n = seeds
        print(f"| {name} | {1e3 * t1 / n:.1f} | {1e3 * p1 / n:.1f} | {1e3 * (t1 - p1) / n:.1f} ({1e3 * s_in / n:.1f}) "
              f"| {(t1 - p1 + l1) / t1:.2f} | {(t1 - p1 + c2) / t1:.2f} |")
        sys.stdout.flush()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--profile", action="store_true",
                    help="also the CPU-time (Amdahl) estimate of the 2-thread ratio")
    ap.add_argument("--profile-only", action="store_true", help="only that table")
    ap.add_argument("--repeat", type=int, default=5,
                    help="runs per seed and thread count; their median wall time counts")
    ap.add_argument("--cases", help="comma-separated environments (default: all)")
    ap.add_argument("--no-readme", action="store_true",
                    help="do not rewrite the path_targets section of benches/README.md")
    args = ap.parse_args()
    cases = [c for c in CASES if not args.cases or c[0] in args.cases.split(",")]
    if args.profile_only:
        profile_table(cases, args.seeds)
        return
    rows = []

    def out(line):
        print(line)
        sys.stdout.flush()
        rows.append(line)

    out("| environment | d_s median (worst) m | bar | met | wall 2 thr median (worst) s | wall 1 thr median s | 2thr/1thr | machine bound | steal % | peak RSS MB | same result 1/2 thr |")
    out("|---|---|---|---|---|---|---|---|---|---|---|")
    # Untimed warm-up: the first processes after a build page the binary and the font in.
    for t in (2, 1):
        run(ROOT / "scenarios" / "thesis" / f"{cases[0][0]}.toml", 0, t)
    for name, bar in cases:
        scen = ROOT / "scenarios" / "thesis" / f"{name}.toml"
        two, one, both = [], [], []
        ticks = cpu_ticks()
        for s in range(args.seeds):
            a, b, c = timed_pair(scen, s, args.repeat)
            two.append(a)
            one.append(b)
            both.append(c)
        steal = steal_percent(ticks, cpu_ticks())
        ds = [r["d_s"] for r in two]
        med = statistics.median(ds)
        w2 = [r["wall"] for r in two]
        w1 = [r["wall"] for r in one]
        w11 = [r["wall"] for r in both]
        same = all(a["q"] == b["q"] == c["q"] for a, b, c in zip(one, two, both))
        solved = all(r["solved"] for r in two + one)
        out(f"| {name} | {med:.4f} ({max(ds):.4f}) | {bar} | {'yes' if med <= bar and solved else 'NO'} "
            f"| {statistics.median(w2):.3f} ({max(w2):.3f}) | {statistics.median(w1):.3f} "
            f"| {sum(w2) / sum(w1):.3f} | {0.5 * sum(w11) / sum(w1):.3f} | {steal:.1f} "
            f"| {max(r['rss_mb'] for r in two + one):.0f} | {'yes' if same else 'NO'} |")
    if not args.no_readme:
        write_section("path_targets", "cargo build --release --bin plan && " + command_line(__file__),
                      f"Seeds 0-{args.seeds - 1}, {args.repeat} repeats per seed and thread count.\n\n"
                      + "\n".join(rows))
    if args.profile:
        profile_table(cases, args.seeds)


if __name__ == "__main__":
    main()
