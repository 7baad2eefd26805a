#!/usr/bin/env python3
"""Runs every scenario of scenarios/thesis/ through `plan` with each method it is measured
with (seeds 0-2) and stores result.json (without the wall-clock fields) and the PNG plots,
so that two builds can be compared byte for byte.

Usage: cargo build --release --bin plan   (PUMAGA_PLAN=path/to/plan to use another binary)
       python3 scripts/identity.py record DIR      # run and store into DIR
       python3 scripts/identity.py compare A B     # byte-compare two stored runs
Example 1 and Example 3 run with path, indirect and trajectory; Example 4 with trajectory;
the Tse & Wang data with timing. The wall-clock fields (metrics.t_c, t_first and every
`*_s` timing field) are removed before storing; nothing else is.
"""
import json
import pathlib
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

ROOT = pathlib.Path(__file__).resolve().parents[1]
import os
PLAN = pathlib.Path(os.environ.get("PUMAGA_PLAN", ROOT / "target" / "release" / "plan"))
WALL_CLOCK = {"t_c", "t_first", "timings"}


def cases():
    for f in sorted((ROOT / "scenarios" / "thesis").glob("*.toml")):
        name = f.stem
        if name.startswith("example1") or name == "example3":
            methods = ["path", "indirect", "trajectory"]
        elif name.startswith("example4"):
            methods = ["trajectory"]
        else:
            methods = ["timing"]
        for m in methods:
            for seed in range(3):
                yield f, m, seed


def strip(d):
    if isinstance(d, dict):
        return {k: strip(v) for k, v in d.items() if k not in WALL_CLOCK}
    if isinstance(d, list):
        return [strip(v) for v in d]
    return d


def run_one(args):
    f, m, seed, dest = args
    out = dest / f"{f.stem}.{m}.{seed}"
    if out.exists():
        shutil.rmtree(out)
    subprocess.run([str(PLAN), str(f.relative_to(ROOT)), "--method", m, "--seed", str(seed),
                    "--threads", "2", "--quiet", "--out", str(out)], cwd=ROOT,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    res = out / "result.json"
    if res.exists():
        d = strip(json.loads(res.read_text()))
        res.write_text(json.dumps(d, indent=1, sort_keys=True))
    return out


def record(dest):
    dest = pathlib.Path(dest).resolve()
    dest.mkdir(parents=True, exist_ok=True)
    todo = [(f, m, s, dest) for f, m, s in cases()]
    # One plan at a time: plans use both cores themselves.
    for i, o in enumerate(map(run_one, todo)):
        print(f"[{i + 1}/{len(todo)}] {o.name}", flush=True)


def compare(a, b):
    a, b = pathlib.Path(a), pathlib.Path(b)
    bad = 0
    n = 0
    for da in sorted(p for p in a.iterdir() if p.is_dir()):
        db = b / da.name
        fa = sorted(p.name for p in da.iterdir() if p.suffix in (".json", ".png"))
        fb = sorted(p.name for p in db.iterdir() if p.suffix in (".json", ".png")) if db.exists() else []
        if fa != fb:
            print(f"DIFF {da.name}: files {fa} vs {fb}")
            bad += 1
            continue
        for name in fa:
            n += 1
            if (da / name).read_bytes() != (db / name).read_bytes():
                print(f"DIFF {da.name}/{name}")
                bad += 1
    print(f"{n} files compared, {bad} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "record":
        record(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    else:
        print(__doc__)
        sys.exit(2)
