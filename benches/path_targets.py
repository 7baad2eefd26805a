#!/usr/bin/env python3
"""Wall time and path length of the GA path planner on the thesis path table: the Example 1
environments and Example 3 (scenarios/thesis), seeds 0-4, 1 and 2 threads.

Usage: cargo build --release --bin plan   (--no-readme: print only)
       python3 benches/path_targets.py [--plan BIN] [--seeds N] [--repeat R] [--cases a,b]
       python3 benches/path_targets.py --ab OLD NEW [--seeds N] [--repeat R] [--cases a,b]

Every run is one whole `plan` process (start, scenario loading, planning, verification,
result.json and the PNG plots), timed with perf_counter around it; each (environment, seed,
thread count) runs `--repeat` times (default 5) and the median wall time counts. All runs of
one seed must give the identical path. The table is printed as Markdown on stdout and
written to its section of benches/README.md (`path_targets`, or `path_targets_ab` for `--ab`).

One binary (default target/release/plan): per environment d_s (median and worst over the
seeds) against its bar (the lower of the thesis figure and OMPL BIT*), the 2- and 1-thread
wall times and `2thr/1thr` (summed over the seeds). The 2-, 1- and 1+1-thread runs are
interleaved. `machine bound`: two 1-thread processes of the same plan run at once, and half
their wall time over the 1-thread time is the ratio a plan split perfectly in two would reach
on the machine at that time (0.5 when the two cores do not slow each other down). `steal %`:
the share of the machine's CPU time during the row that a virtual machine's host took from
its vCPUs (/proc/stat).

`--ab OLD NEW`: two binaries, interleaved run by run (OLD, NEW, OLD, NEW, ... for each
environment, seed and thread count), so that a drift of the machine's speed touches both
alike. Per environment: the median over the seeds of OLD's and NEW's wall times at 1 and at
2 threads, and NEW/OLD (the seeds' wall times summed); the last row sums all environments.
`same path`: both binaries gave the same path for every seed and thread count.
"""

import argparse
import builtins
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

from readme_section import command_line, write_section

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLAN = ROOT / "target" / "release" / "plan"
# (scenario, bar on d_s in m: the lower of the thesis figure and OMPL BIT*)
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


def scenario(name):
    return ROOT / "scenarios" / "thesis" / f"{name}.toml"


def run(plan, scen, seed, threads, copies=1):
    """One `plan` process (or `copies` identical ones started together, each with its own
    output folder): its wall time (with copies, until the last one ends), peak RSS (from
    wait4) and result."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(plan), str(scen), "--method", "path", "--seed", str(seed),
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
    """Share of the CPU time between two `cpu_ticks` that the host took, in per cent."""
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


def warm_up(plans, name):
    """Untimed runs: the first processes after a build page the binary and the font in."""
    for plan in plans:
        for t in (2, 1):
            run(plan, scenario(name), 0, t)


def one_binary(plan, cases, seeds, repeat, print=print):
    print("| environment | d_s median (worst) m | bar | met | wall 2 thr median (worst) s "
          "| wall 1 thr median s | 2thr/1thr | machine bound | steal % | peak RSS MB "
          "| same result 1/2 thr |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    warm_up([plan], cases[0][0])
    for name, bar in cases:
        scen = scenario(name)
        two, one, both = [], [], []
        ticks = cpu_ticks()
        for s in range(seeds):
            runs = ([], [], [])
            for _ in range(repeat):
                runs[0].append(run(plan, scen, s, 2))
                runs[1].append(run(plan, scen, s, 1))
                runs[2].append(run(plan, scen, s, 1, copies=2))
            two.append(summary(runs[0]))
            one.append(summary(runs[1]))
            both.append(summary(runs[2]))
        steal = steal_percent(ticks, cpu_ticks())
        ds = [r["d_s"] for r in two]
        med = statistics.median(ds)
        w2 = [r["wall"] for r in two]
        w1 = [r["wall"] for r in one]
        w11 = [r["wall"] for r in both]
        same = all(a["q"] == b["q"] == c["q"] for a, b, c in zip(one, two, both))
        solved = all(r["solved"] for r in two + one)
        print(f"| {name} | {med:.4f} ({max(ds):.4f}) | {bar} | {'yes' if med <= bar and solved else 'NO'} "
              f"| {statistics.median(w2):.3f} ({max(w2):.3f}) | {statistics.median(w1):.3f} "
              f"| {sum(w2) / sum(w1):.3f} | {0.5 * sum(w11) / sum(w1):.3f} | {steal:.1f} "
              f"| {max(r['rss_mb'] for r in two + one):.0f} | {'yes' if same else 'NO'} |")
        sys.stdout.flush()


def ab(old, new, cases, seeds, repeat, print=print):
    print(f"A/B: old = `{old}`, new = `{new}`; seeds 0-{seeds - 1}, {repeat} runs each, "
          "interleaved; wall times in s (median over the seeds), new/old from the summed "
          "per-seed medians.")
    print()
    print("| environment | old 1 thr | new 1 thr | new/old 1 thr | old 2 thr | new 2 thr "
          "| new/old 2 thr | steal % | same path |")
    print("|---|---|---|---|---|---|---|---|---|")
    warm_up([old, new], cases[0][0])
    total = {(b, t): 0.0 for b in (old, new) for t in (1, 2)}
    all_same = True
    for name, _ in cases:
        scen = scenario(name)
        # Per (binary, threads): the per-seed median wall times.
        walls = {(b, t): [] for b in (old, new) for t in (1, 2)}
        same = True
        ticks = cpu_ticks()
        for s in range(seeds):
            for t in (1, 2):
                runs = {old: [], new: []}
                for _ in range(repeat):
                    for b in (old, new):
                        runs[b].append(run(b, scen, s, t))
                for b in (old, new):
                    walls[(b, t)].append(summary(runs[b])["wall"])
                same = same and runs[old][0]["q"] == runs[new][0]["q"]
        steal = steal_percent(ticks, cpu_ticks())
        all_same = all_same and same
        cells = []
        for t in (1, 2):
            o, n = walls[(old, t)], walls[(new, t)]
            total[(old, t)] += sum(o)
            total[(new, t)] += sum(n)
            cells += [f"{statistics.median(o):.3f}", f"{statistics.median(n):.3f}",
                      f"{sum(n) / sum(o):.3f}"]
        print(f"| {name} | {' | '.join(cells)} | {steal:.1f} | {'yes' if same else 'NO'} |")
        sys.stdout.flush()
    cells = []
    for t in (1, 2):
        o, n = total[(old, t)], total[(new, t)]
        cells += [f"{o:.3f}", f"{n:.3f}", f"{n / o:.3f}"]
    print(f"| all (sums) | {' | '.join(cells)} | | {'yes' if all_same else 'NO'} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plan", default=str(PLAN), help="the plan binary (one-binary table)")
    ap.add_argument("--ab", nargs=2, metavar=("OLD", "NEW"),
                    help="compare two plan binaries, interleaved")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=5,
                    help="runs per seed and thread count; their median wall time counts")
    ap.add_argument("--cases", help="comma-separated environments (default: all)")
    ap.add_argument("--no-readme", action="store_true",
                    help="print only; do not rewrite the table's section of benches/README.md")
    args = ap.parse_args()
    cases = [c for c in CASES if not args.cases or c[0] in args.cases.split(",")]
    if not cases:
        sys.exit(f"--cases: none of {', '.join(c[0] for c in CASES)}")
    rows = []

    def out(line=""):
        builtins.print(line, flush=True)
        rows.append(line)

    if args.ab:
        ab(*args.ab, cases, args.seeds, args.repeat, print=out)
        section = "path_targets_ab"
    else:
        one_binary(args.plan, cases, args.seeds, args.repeat, print=out)
        section = "path_targets"
    if not args.no_readme:
        write_section(section, "cargo build --release --bin plan && " + command_line(__file__),
                      f"Seeds 0-{args.seeds - 1}, {args.repeat} runs per seed and thread count.\n\n"
                      + "\n".join(rows))


if __name__ == "__main__":
    main()
