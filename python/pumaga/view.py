"""Writes a result as a self-contained 3-D HTML page (``pip install pumaga[viz]``).

Usage::

    python -m pumaga.view out/result.json scenario.toml -o motion.html

The scenario gives the robot and the obstacles, result.json (the CLI's, or
``Result.to_json()``) the motion; the page (meshcat's viewer inlined, no server, no
network) shows the robot's collision capsules, the obstacles and the tool path, and plays
the motion in real time (an untimed path at ``--rate`` configurations per second). Exit
code 2 on bad input (a missing or invalid file), 1 when meshcat is not installed.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from typing import List, Optional

import pumaga


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m pumaga.view",
        description="Writes a pumaga result as a self-contained 3-D HTML page (meshcat).",
    )
    p.add_argument("result", type=pathlib.Path,
                   help="result.json (the pumaga CLI's or Result.to_json())")
    p.add_argument("scenario", type=pathlib.Path, help="the scenario file planned (TOML)")
    p.add_argument("-o", "--output", type=pathlib.Path, default=None,
                   help="HTML file to write (default: motion.html next to result.json)")
    p.add_argument("--fps", type=float, default=30.0,
                   help="animation keyframes per second (default 30)")
    p.add_argument("--rate", type=float, default=None,
                   help="configurations per second of an untimed path (default: in 4 s)")
    p.add_argument("--no-loop", action="store_true", help="play the motion once")
    return p


def main(argv: Optional[List[str]] = None) -> int:
    """Command-line entry point; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    for name, f in (("result", args.result), ("scenario", args.scenario)):
        if not f.is_file():
            parser.error(f"{name} file not found: {f}")
    if args.fps <= 0:
        parser.error("--fps must be > 0")
    if args.rate is not None and args.rate <= 0:
        parser.error("--rate must be > 0")
    out = args.output if args.output is not None else args.result.with_name("motion.html")
    if not out.parent.is_dir():
        parser.error(f"output directory not found: {out.parent}")
    try:
        from pumaga import viz
    except ImportError as e:
        print(f"python -m pumaga.view: {e}", file=sys.stderr)
        return 1
    try:
        scenario = pumaga.load_scenario(args.scenario)
    except (ValueError, OSError) as e:
        parser.error(f"scenario {args.scenario}: {e}")
    try:
        result = pumaga.load_result(args.result, scenario.robot)
    except (ValueError, OSError) as e:
        parser.error(f"result {args.result}: {e}")
    if len(result.q) == 0:
        parser.error(f"result {args.result}: no configurations (the planner found no path)")
    if result.q.shape[1] != scenario.robot.dof:
        parser.error(f"result {args.result}: {result.q.shape[1]} joints, the scenario's robot "
                     f"has {scenario.robot.dof}")
    try:
        viz.to_html(out, scenario.robot, result, scene=scenario.scene, fps=args.fps,
                    rate=args.rate, loop=not args.no_loop)
    except ValueError as e:
        parser.error(str(e))
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
