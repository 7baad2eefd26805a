#!/usr/bin/env python3
"""Side-by-side comparison of pumaga's planners with OMPL (RRT-Connect + simplification,
BIT*) and TOPP-RA timing, on the same robot model, obstacles and collision checker.

    python benches/compare/run.py --seeds 0-4 --out benches/compare/results.md

Every planner gets the same problem (a pumaga scenario file). OMPL plans in joint space
with pumaga's clearance as its state validity checker and pumaga's conservative
`Scene.motion_is_free` as its motion validator; every returned path (OMPL's and pumaga's) is
verified again here with `motion_is_free`, and measured the same way pumaga measures its
own: d_s / d_e summed over the joint-linear path resampled so that no significant point
moves more than 5 mm between samples. The untimed paths are timed with TOPP-RA under the
scenario's limits (torques through pumaga's RNEA), as is usual with sampling planners;
pumaga's `indirect` method reports its own spline-GA time and TOPP-RA's time of its path.

OMPL and TOPP-RA are extras of this script (benches/compare/requirements.txt), never
dependencies of pumaga. See benches/compare/README.md.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import pumaga

ROOT = Path(__file__).resolve().parents[2]
RESOLUTION = 0.005  # m: the metric resolution of pumaga (DESIGN.md)

DEFAULT_ENVS = [
    "example1_none",
    "example1_sphere1",
    "example1_sphere2",
    "example1_sphere3",
    "example1_cyl1",
    "example1_cyl2",
    "example1_cyl3",
    "example1_plate1",
    "example1_plate2",
    "example1_plate3",
    "example3",
]
PUMAGA_METHODS = ["path", "indirect", "astar", "uniform_cost", "greedy"]
OMPL_METHODS = ["rrtconnect", "bitstar"]


# ---------------------------------------------------------------------------------------
# Problem, metrics, verification (pumaga's Python module).


class Env:
    """A scenario loaded through pumaga's Python module."""

    def __init__(self, path: Path):
        self.path = path
        self.name = path.stem
        s = pumaga.load_scenario(str(path))
        self.scenario = s
        self.robot = s.robot
        self.scene = s.scene
        self.start = np.asarray(s.start, dtype=float)
        self.goal = np.asarray(s.goal, dtype=float)
        self.limits = s.limits
        self.self_collision = s.self_collision
        self.sig = list(self.robot.significant_points)
        self.joint_limits = np.asarray(self.robot.joint_limits, dtype=float)

    def sig_points(self, q) -> np.ndarray:
        p = self.robot.points(np.asarray(q, dtype=float))
        return np.array([p[n] for n in self.sig])

    def valid(self, q) -> bool:
        q = np.asarray(q, dtype=float)
        if not self.robot.within_limits(q):
            return False
        if self.scene.clearance(self.robot, q) <= 0.0:
            return False
        if self.self_collision and self.robot.self_clearance(q) <= 0.0:
            return False
        return True

    def motion_free(self, qa, qb) -> bool:
        return self.scene.motion_is_free(
            self.robot,
            np.asarray(qa, dtype=float),
            np.asarray(qb, dtype=float),
            self_collision=self.self_collision,
        )

    def verify(self, path) -> bool:
        """Joint limits, exact endpoints, conservative motion check of every motion."""
        if len(path) < 2:
            return False
        if not (np.allclose(path[0], self.start, atol=1e-9) and np.allclose(path[-1], self.goal, atol=1e-9)):
            return False
        if not all(self.robot.within_limits(np.asarray(q)) for q in path):
            return False
        return all(self.motion_free(a, b) for a, b in zip(path[:-1], path[1:]))

    def lengths(self, path) -> tuple[float, float]:
        """d_s, d_e (eq. 3.6) on the joint-linear path resampled to RESOLUTION (as
        pumaga.result::path_lengths: bisection until no significant point moves more)."""
        ds = de = 0.0
        for qa, qb in zip(path[:-1], path[1:]):
            qa, qb = np.asarray(qa, float), np.asarray(qb, float)
            pa = self.sig_points(qa)
            stack = [(0.0, 1.0)]
            while stack:
                s0, s1 = stack.pop()
                pb = self.sig_points(qa + s1 * (qb - qa))
                step = np.linalg.norm(pb - pa, axis=1)
                if step.max() > RESOLUTION and s1 - s0 > 1e-9:
                    mid = 0.5 * (s0 + s1)
                    stack.append((mid, s1))
                    stack.append((s0, mid))
                    continue
                ds += step.sum()
                de += step[-1]
                pa = pb
        return ds, de


# ---------------------------------------------------------------------------------------
# TOPP-RA timing with pumaga's RNEA.


def topp_time(env: Env, path) -> float | None:
    """Duration of the time-optimal parameterisation (TOPP-RA) of a cubic spline through
    the path's configurations under the scenario's torque (RNEA), velocity and acceleration
    limits. The spline is checked for collisions at samples (every ~5 mm of point motion);
    when it leaves the free space the path is densified (midpoints) and tried again.
    None when TOPP-RA fails."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    way = [np.asarray(q, float) for q in path]
    for _ in range(4):
        w = np.array(way)
        seg = np.linalg.norm(np.diff(w, axis=0), axis=1)
        keep = np.concatenate([[True], seg > 1e-9])
        w = w[keep]
        ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
        if len(w) < 2:
            return 0.0
        pth = ta.SplineInterpolator(ss, w, bc_type="clamped")
        n_check = max(200, int(env.lengths([w[0], w[-1]])[0] / RESOLUTION))
        qs = pth(np.linspace(0.0, ss[-1], min(n_check, 3000)))
        if all(env.valid(q) for q in qs):
            break
        dense = [way[0]]
        for a, b in zip(way[:-1], way[1:]):
            dense += [0.5 * (a + b), b]
        way = dense
    else:
        return None
    cons = []
    lim = env.limits
    if lim.get("torque") is not None:
        tau = np.asarray(lim["torque"], float)
        robot = env.robot

        def inv_dyn(q, qd, qdd):
            return np.asarray(robot.rnea(q, qd, qdd))

        cons.append(
            constraint.JointTorqueConstraint(
                inv_dyn,
                np.stack([-tau, tau], axis=1),
                np.zeros(len(tau)),
                discretization_scheme=constraint.DiscretizationType.Interpolation,
            )
        )
    if lim.get("velocity") is not None:
        v = np.asarray(lim["velocity"], float)
        cons.append(constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)))
    if lim.get("acceleration") is not None:
        a = np.asarray(lim["acceleration"], float)
        cons.append(
            constraint.JointAccelerationConstraint(
                np.stack([-a, a], axis=1),
                discretization_scheme=constraint.DiscretizationType.Interpolation,
            )
        )
    if not cons:
        return None
    inst = algo.TOPPRA(cons, pth, gridpoints=np.linspace(0.0, ss[-1], 401), parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0, 0)
    if traj is None:
        return None
    return float(traj.duration)


# ---------------------------------------------------------------------------------------
# pumaga's planners. One function, so that the lead can switch it to pumaga.plan (the
# Python planning API) when it lands; today it drives the `plan` CLI (--json).


def run_pumaga(env: Env, method: str, seed: int, plan_bin: Path, time_budget: float | None) -> dict:
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(plan_bin), str(env.path), "--method", method, "--seed", str(seed), "--json", "--quiet", "--out", out]
        if time_budget:
            cmd += ["--time-budget", str(time_budget)]
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        try:
            r = json.loads(Path(out, "result.json").read_text())
        except (OSError, json.JSONDecodeError):
            return {"solved": False, "reason": (p.stderr or p.stdout).strip()[-200:], "t_c": wall}
    m = r.get("metrics", {})
    return {
        "solved": bool(r.get("solved")),
        "reason": r.get("reason"),
        "q": r.get("q") or [],
        "d_s": m.get("d_s"),
        "d_e": m.get("d_e"),
        "t_c": m.get("t_c", wall),
        "t_e": m.get("t_e"),
    }


# ---------------------------------------------------------------------------------------
# OMPL.


_OMPL_SEEDED = False


def run_ompl(env: Env, planner: str, seed: int, bitstar_time: float, rrt_time: float) -> dict:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    global _OMPL_SEEDED
    if not _OMPL_SEEDED:
        # OMPL's seed can be set once per process, before any sampling: the runs of one
        # invocation are reproducible as a sequence (same --seeds, same order).
        ou.RNG.setSeed(seed + 1)
        _OMPL_SEEDED = True
    ou.setLogLevel(ou.LOG_WARN)
    n = len(env.start)
    space = ob.RealVectorStateSpace(n)
    b = ob.RealVectorBounds(n)
    for i, (lo, hi) in enumerate(env.joint_limits):
        b.setLow(i, float(lo))
        b.setHigh(i, float(hi))
    space.setBounds(b)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()

    def to_q(s):
        return np.array([s[i] for i in range(n)])

    ss.setStateValidityChecker(lambda s: env.valid(to_q(s)))

    class Validator(ob.MotionValidator):
        def checkMotion(self, s1, s2, *rest):
            return env.motion_free(to_q(s1), to_q(s2))

    validator = Validator(si)
    si.setMotionValidator(validator)
    start, goal = space.allocState(), space.allocState()
    for i in range(n):
        start[i] = float(env.start[i])
        goal[i] = float(env.goal[i])
    ss.setStartAndGoalStates(start, goal)
    if planner == "rrtconnect":
        ss.setPlanner(og.RRTConnect(si))
        budget = rrt_time
    else:
        ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        ss.setPlanner(og.BITstar(si))
        budget = bitstar_time
    t0 = time.perf_counter()
    if planner == "rrtconnect":
        status = ss.solve(budget)
    else:
        # Asymptotically optimal: use the whole budget.
        status = ss.solve(ob.timedPlannerTerminationCondition(budget))
    ok = ss.haveExactSolutionPath()
    if ok and planner == "rrtconnect":
        ss.simplifySolution()
    t_c = time.perf_counter() - t0
    if not ok:
        return {"solved": False, "reason": str(status), "t_c": t_c}
    pg = ss.getSolutionPath()
    q = [to_q(pg.getState(i)).tolist() for i in range(pg.getStateCount())]
    # OMPL's interpolate/simplify keep start and goal exactly as given.
    q[0], q[-1] = env.start.tolist(), env.goal.tolist()
    return {"solved": True, "q": q, "t_c": t_c}


# ---------------------------------------------------------------------------------------


def parse_seeds(s: str) -> list[int]:
    out = []
    for part in s.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def med(v):
    v = [x for x in v if x is not None and math.isfinite(x)]
    return statistics.median(v) if v else None


def fmt(x, d=3):
    return "—" if x is None else f"{x:.{d}f}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0-4", help="seeds, e.g. 0-4 or 0,3")
    ap.add_argument("--envs", default=",".join(DEFAULT_ENVS), help="scenario names in scenarios/thesis, or paths")
    ap.add_argument("--planners", default=",".join(PUMAGA_METHODS + OMPL_METHODS))
    ap.add_argument("--bitstar-time", type=float, default=10.0, help="BIT* budget, s (default 10)")
    ap.add_argument("--rrt-time", type=float, default=10.0, help="RRT-Connect budget, s (it stops at its first path)")
    ap.add_argument("--time-budget", type=float, default=None, help="time budget of pumaga's planners, s")
    ap.add_argument("--plan-bin", default=str(ROOT / "target" / "release" / "plan"))
    ap.add_argument("--no-topp", action="store_true", help="skip TOPP-RA timing")
    ap.add_argument("--out", default=None, help="write the markdown table here")
    ap.add_argument("--json", default=None, help="write every run's figures here")
    a = ap.parse_args()

    seeds = parse_seeds(a.seeds)
    planners = [p for p in a.planners.split(",") if p]
    plan_bin = Path(a.plan_bin)
    if any(p in PUMAGA_METHODS for p in planners) and not plan_bin.exists():
        print(f"building {plan_bin} (cargo build --release --bin plan)", file=sys.stderr)
        subprocess.run(["cargo", "build", "--release", "--bin", "plan"], cwd=ROOT, check=True)
    envs = []
    for e in a.envs.split(","):
        p = Path(e)
        if not p.suffix:
            p = ROOT / "scenarios" / "thesis" / f"{e}.toml"
        envs.append(Env(p))
    robots_dir = ROOT / "scenarios" / "robots"
    if a.envs == ",".join(DEFAULT_ENVS) and robots_dir.is_dir():
        envs += [Env(p) for p in sorted(robots_dir.glob("*.toml"))]

    runs = []
    for env in envs:
        for planner in planners:
            for seed in seeds:
                try:
                    if planner in PUMAGA_METHODS:
                        r = run_pumaga(env, planner, seed, plan_bin, a.time_budget)
                    elif planner in OMPL_METHODS:
                        r = run_ompl(env, planner, seed, a.bitstar_time, a.rrt_time)
                    else:
                        raise ValueError(f"unknown planner {planner!r}")
                except ValueError:
                    raise
                except Exception as e:  # a peer's failure is a failed run, not a crash
                    r = {"solved": False, "reason": f"{type(e).__name__}: {e}", "t_c": None}
                q = r.get("q") or []
                ok = bool(r["solved"]) and env.verify(q)
                if ok:
                    r["d_s"], r["d_e"] = env.lengths(q)
                    if r.get("t_e") is None and not a.no_topp:
                        try:
                            r["t_e"] = topp_time(env, q)
                        except Exception as e:
                            print(f"TOPP-RA failed: {e}", file=sys.stderr)
                            r["t_e"] = None
                else:
                    r["d_s"] = r["d_e"] = r["t_e"] = None
                rec = {
                    "env": env.name,
                    "planner": planner,
                    "seed": seed,
                    "ok": ok,
                    "d_s": r.get("d_s"),
                    "d_e": r.get("d_e"),
                    "t_e": r.get("t_e"),
                    "t_c": r.get("t_c"),
                    "reason": None if ok else r.get("reason"),
                }
                runs.append(rec)
                print(
                    f"{env.name:18s} {planner:13s} seed {seed}: "
                    + (f"d_s {fmt(rec['d_s'])} d_e {fmt(rec['d_e'])} t_e {fmt(rec['t_e'])} t_c {fmt(rec['t_c'], 2)}" if ok else f"FAILED ({rec['reason']})"),
                    file=sys.stderr,
                    flush=True,
                )

    lines = [
        "| environment | planner | success | d_s (m) | d_e (m) | t_e (s) | t_c (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for env in envs:
        for planner in planners:
            rs = [r for r in runs if r["env"] == env.name and r["planner"] == planner]
            good = [r for r in rs if r["ok"]]
            lines.append(
                f"| {env.name} | {planner} | {len(good)}/{len(rs)} | {fmt(med([r['d_s'] for r in good]))} | "
                f"{fmt(med([r['d_e'] for r in good]))} | {fmt(med([r['t_e'] for r in good]))} | "
                f"{fmt(med([r['t_c'] for r in rs]), 2)} |"
            )
    table = "\n".join(lines)
    header = (
        f"Seeds {a.seeds}; medians over the successful seeds (t_c over all); BIT* {a.bitstar_time} s; "
        "t_e: TOPP-RA under the scenario's limits for untimed paths, the spline GA's time for `indirect`.\n\n"
    )
    print(header + table)
    if a.out:
        Path(a.out).write_text(header + table + "\n")
    if a.json:
        Path(a.json).write_text(json.dumps(runs, indent=1))
    return 0


if __name__ == "__main__":
    rc = main()
    # The ompl 2.0 nanobind module reports spurious reference leaks at interpreter exit;
    # everything is written and flushed, so leave without the teardown.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc)
