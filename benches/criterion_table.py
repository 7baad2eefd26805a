#!/usr/bin/env python3
"""Turns the medians of the last criterion run into the tables of benches/README.md.

Usage (after the benchmarks; criterion keeps its estimates in target/criterion/):
    cargo bench -p pumaga-bench --bench core && python3 benches/criterion_table.py core
    cargo bench -p pumaga-bench --bench planners && python3 benches/criterion_table.py planners

Reads target/criterion/<id>/new/estimates.json ($CARGO_TARGET_DIR honoured) of each benchmark of the group (core.rs or
planners.rs), prints a Markdown table of the medians and rewrites the `criterion_core` or
`criterion_planners` section of benches/README.md with it, the command and the machine facts
(`--no-readme`: print only). A benchmark without estimates is listed as not run.
"""

import argparse
import json
import os
import pathlib
import sys

from readme_section import write_section

ROOT = pathlib.Path(__file__).resolve().parents[1]
CRITERION = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "criterion"

# (criterion id, what it measures, target) per bench file, in the order of the table.
GROUPS = {
    "core": [
        ("fk_puma560_8_points", "FK, Puma 560, frames + 8 points + tool", "≤ 0.25 µs"),
        ("point_jacobians_puma560_8_points", "point Jacobians of the 8 points", ""),
        ("ik_puma560_closed_form_8_branches", "closed-form IK, 8 branches", ""),
        ("rnea_puma560", "RNEA, 6 joints", "≤ 0.5 µs"),
        ("mass_matrix_puma560", "mass matrix", ""),
        ("clearance_puma560_10_primitives",
         "clearance, 7 capsules vs 10 primitives (Example 1's 3 spheres, 3 cylispheres, "
         "3 plates + 1 sphere) at Example 1's start", "≤ 0.5 µs"),
        ("clearance_puma560_10_primitives_rotated",
         "the same, scene and robot base turned 30° about z (general bounds)", ""),
        ("fk_and_clearance_puma560_10_primitives", "FK + that clearance", ""),
        ("motion_check_puma560_small_step_3_spheres", "motion check, small step (3 spheres)", ""),
        ("motion_check_puma560_start_to_goal_3_spheres",
         "motion check, Example 1 start → goal (3 spheres)", ""),
        ("validity_panda_table_pick/config_valid",
         "search check of a valid configuration: spherized Panda (59 spheres, 690 pairs), "
         "MBM table_pick scene 0 (12 obstacles)", ""),
        ("validity_panda_table_pick/config_valid_by_clearance",
         "the same by FK + clearance + self-clearance", ""),
        ("validity_panda_table_pick/config_invalid", "search check of an invalid configuration", ""),
        ("validity_panda_table_pick/motion_free",
         "search motion check, free 0.5 rad motion (ValidityChecker::motion_valid)", ""),
        ("validity_panda_table_pick/motion_free_by_motion_is_free", "the same by motion_is_free", ""),
        ("validity_panda_table_pick/motion_colliding", "search motion check, colliding motion", ""),
        ("validity_panda_table_pick/motion_colliding_by_motion_is_free",
         "the same by motion_is_free", ""),
    ],
    "planners": [
        ("planners/adjacent_configuration_example1_sphere1",
         "one uncached adjacent-configuration solve (§3.1), Example 1 one sphere, from C^i", ""),
        ("planners/path_ga_example1_cyl3", "path GA (§3.2), Example 1 with three cylispheres", ""),
        ("planners/time_optimizer_tse_wang",
         "GA time optimizer (§3.4), Tse & Wang knots under Table 3.8's limits", ""),
        ("planners/trajectory_example1_sphere1",
         "direct trajectory planner (§4.1–4.2 + spline second stage), Example 1 one sphere", ""),
    ],
}


def fmt_ns(ns):
    """Criterion's style: 4-5 significant digits in ns, µs, ms or s."""
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.4g} {unit}"
    return f"{ns:.5g} ns"


def median_ns(bench_id):
    f = CRITERION / bench_id / "new" / "estimates.json"
    if not f.exists():
        return None
    return json.loads(f.read_text())["median"]["point_estimate"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("group", choices=sorted(GROUPS))
    ap.add_argument("--no-readme", action="store_true", help="print only")
    args = ap.parse_args()
    rows = ["| benchmark | median | target |", "|---|---|---|"]
    for bench_id, what, target in GROUPS[args.group]:
        m = median_ns(bench_id)
        rows.append(f"| {what} | {'not run' if m is None else fmt_ns(m)} | {target} |")
    table = "\n".join(rows)
    print(table)
    if not args.no_readme:
        write_section(f"criterion_{args.group}",
                      f"cargo bench -p pumaga-bench --bench {args.group} && "
                      f"python3 benches/criterion_table.py {args.group}",
                      "Criterion medians of one run.\n\n" + table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
