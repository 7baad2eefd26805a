#!/usr/bin/env python3
"""Side-by-side comparison of pumaga's planners with OMPL (RRT-Connect + simplification,
BIT*) and TOPP-RA timing, on the same robot model, obstacles and collision checker.

    python3 benches/compare/run.py --seeds 0-4 --out benches/compare/results.md
    python3 benches/compare/run.py --mbm panda,ur5 --per-set 10 --seeds 0 --bitstar-time 2

With --mbm, the problems are MotionBenchMaker's (`pumaga.mbm_problems`: the spherized robots,
VAMP's self-collision pairs, exact cylinders, the URDF velocity limits and the stated
acceleration limits), the first --per-set of every set whose start and goal VAMP accepts,
read in place from the data directory; the table has a row per set and planner (section
`compare_mbm` of benches/README.md).

The table goes to standard output, to --out, and into the section `compare` of
benches/README.md (`--section NAME` for another section, `--no-readme` for none), with the
exact command and the machine facts.

Run with Python 3.11 (the tested ompl wheels) from a fresh clone: the script first sets up its own virtual
environment (benches/compare/.venv; `--venv` to use another, e.g. the repo's .venv made by
scripts/test.sh), installs benches/compare/requirements.txt and the pumaga wheel (built by
maturin when the sources are newer than the newest wheel in target/wheels), and re-runs itself
inside it.

Every planner gets the same problem (a pumaga scenario file). pumaga's planners run in
process through `pumaga.plan(scenario, method=...)`. OMPL plans in joint space with the checks pumaga's planners
search with (`PlanningProblem.validity_checker()`: `is_valid` as its state validity checker,
the conservative `motion_is_valid` as its motion validator), called from Python. Every returned path, OMPL's and pumaga's, is verified again here:
joint limits, exact endpoints and `motion_is_free` (conservative advancement, continuous) of
every joint-linear motion; a timed pumaga result is re-checked on its samples. Lengths are
measured the same way for everyone: d_s / d_e summed over the joint-linear path resampled so
that no significant point moves more than 5 mm between samples (as pumaga's own metric).
Untimed paths are timed by TOPP-RA (PyPI `toppra`) under the scenario's limits (torques
through pumaga's RNEA) along the clamped chord-length cubic spline through the path's
configurations, after pumaga's own TOPP timing (`method="timing"`,
`interpolation="topp"`) has verified that spline continuously against the obstacles and
inserted knots where it left the free space; pumaga's timed methods report their own time.

OMPL and TOPP-RA are extras of this script (benches/compare/requirements.txt), never
dependencies of pumaga. See benches/compare/README.md.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
DEFAULT_VENV = HERE / ".venv"
STAMP = "pumaga-compare-stamp.txt"

# ---------------------------------------------------------------------------------------
# Bootstrap: venv, requirements, pumaga wheel; then re-exec inside the venv.


def _venv_python(venv: Path) -> Path:
    return venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def _newest_source_mtime() -> float:
    """Newest modification time of anything the wheel is built from."""
    newest = 0.0
    for top in ("crates", "python/pumaga"):
        for p in (ROOT / top).rglob("*"):
            if p.is_file() and p.suffix in (".rs", ".toml", ".py", ".pyi", ".typed"):
                newest = max(newest, p.stat().st_mtime)
    for f in ("Cargo.toml", "Cargo.lock", "pyproject.toml"):
        if (ROOT / f).exists():
            newest = max(newest, (ROOT / f).stat().st_mtime)
    return newest


def _log(msg: str) -> None:
    print(f"[compare] {msg}", file=sys.stderr, flush=True)


def bootstrap(argv: list[str]) -> None:
    """Makes sure this process runs in the comparison venv with requirements and a current
    pumaga wheel; re-executes itself there when it does not."""
    venv = DEFAULT_VENV
    for i, a in enumerate(argv):
        if a == "--venv" and i + 1 < len(argv):
            venv = Path(argv[i + 1]).resolve()
        elif a.startswith("--venv="):
            venv = Path(a.split("=", 1)[1]).resolve()
    py = _venv_python(venv)
    inside = Path(sys.prefix).resolve() == venv.resolve()
    if inside and os.environ.get("PUMAGA_COMPARE_READY") == "1":
        return
    if not py.exists():
        _log(f"creating the virtual environment {venv}")
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = [str(py), "-m", "pip", "--disable-pip-version-check", "-q"]
    req = HERE / "requirements.txt"
    stamp = venv / STAMP
    state = stamp.read_text().splitlines() if stamp.exists() else []
    req_key = f"req {req.stat().st_mtime}"
    if req_key not in state:
        _log(f"installing {req.relative_to(ROOT)}")
        subprocess.run(pip + ["install", "-r", str(req)], check=True)
    src = _newest_source_mtime()
    wheels = sorted((ROOT / "target" / "wheels").glob("pumaga-*.whl"), key=lambda p: p.stat().st_mtime)
    if not wheels or wheels[-1].stat().st_mtime < src:
        _log("building the pumaga wheel (maturin build --release; several minutes from a cold cache)")
        maturin = venv / ("Scripts/maturin.exe" if os.name == "nt" else "bin/maturin")
        subprocess.run(
            [str(maturin), "build", "--release", "--quiet", "--out", str(ROOT / "target" / "wheels")],
            cwd=ROOT,
            check=True,
        )
        wheels = sorted((ROOT / "target" / "wheels").glob("pumaga-*.whl"), key=lambda p: p.stat().st_mtime)
    wheel = wheels[-1]
    wheel_key = f"wheel {wheel.name} {wheel.stat().st_mtime}"
    if wheel_key not in state:
        _log(f"installing {wheel.relative_to(ROOT)}")
        subprocess.run(pip + ["install", "--force-reinstall", "--no-deps", str(wheel)], check=True)
    stamp.write_text(f"{req_key}\n{wheel_key}\n")
    env = dict(os.environ, PUMAGA_COMPARE_READY="1")
    # Leave the source tree's python/ off the path: the installed wheel is what runs.
    r = subprocess.run([str(py), str(Path(__file__).resolve())] + argv, env=env)
    sys.exit(r.returncode)


if __name__ == "__main__":
    bootstrap(sys.argv[1:])

# ---------------------------------------------------------------------------------------
# Everything below runs inside the venv.

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import pumaga  # noqa: E402

sys.path.insert(0, str(ROOT / "benches"))
from readme_section import command_line, write_section  # noqa: E402

RESOLUTION = 0.005  # m: the metric resolution of pumaga (DESIGN.md, result::METRIC_RESOLUTION)

THESIS_ENVS = [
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
ROBOT_ENVS = ["ur5_table", "panda_shelf"]
DEFAULT_ENVS = THESIS_ENVS + ROBOT_ENVS
PUMAGA_METHODS = ["rrt_connect", "path", "indirect", "trajectory", "astar", "uniform_cost", "greedy"]
MBM_PLANNERS = ["rrt_connect", "path", "indirect", "trajectory", "rrtconnect", "bitstar"]
TIMED_METHODS = {"indirect", "trajectory"}
# The graph searches do not depend on the seed (the adjacency solver's random restarts are
# seeded by the lattice key): by default they run once, with the first seed.
SEED_FREE_METHODS = {"astar", "uniform_cost", "greedy"}
OMPL_METHODS = ["rrtconnect", "bitstar"]


def resolve_env(name: str) -> Path:
    """A scenario name (scenarios/thesis/NAME.toml or scenarios/NAME.toml) or a path."""
    p = Path(name)
    if p.suffix:
        return p.resolve()
    for d in (ROOT / "scenarios" / "thesis", ROOT / "scenarios"):
        if (d / f"{name}.toml").exists():
            return d / f"{name}.toml"
    raise SystemExit(f"--envs: no scenario {name!r} in scenarios/thesis/ or scenarios/")


# ---------------------------------------------------------------------------------------
# Problem, metrics, verification (pumaga's Python module).


class Env:
    """A problem through pumaga's Python module: a scenario file, or a `PlanningProblem`
    (`problem`, named `name`, in the table's row `group`)."""

    def __init__(self, path: Path | None = None, *, problem=None, name: str = "", group: str = ""):
        if problem is None:
            assert path is not None
            s = pumaga.load_scenario(str(path))
            self.scenario = s
            problem = s.problem
            name = path.stem
        else:
            # pumaga.plan takes a PlanningProblem where it takes a Scenario.
            self.scenario = problem
        self.name = name
        self.group = group or name
        self.robot = problem.robot
        self.scene = problem.scene
        self.start = np.asarray(problem.start, dtype=float)
        self.goal = np.asarray(problem.goal, dtype=float)
        self.limits = problem.limits
        self.self_collision = problem.self_collision
        self.checker = problem.validity_checker()
        self.sig = list(self.robot.significant_points)
        self.joint_limits = np.asarray(self.robot.joint_limits, dtype=float)

    def sig_points(self, q) -> np.ndarray:
        p = self.robot.points(np.asarray(q, dtype=float))
        return np.array([p[n] for n in self.sig])

    def valid(self, q) -> bool:
        """OMPL's state validity: the check pumaga's planners search with (joint limits,
        every obstacle and self-collision pair farther than the planners' margin)."""
        return self.checker.is_valid(np.asarray(q, dtype=float))

    def motion_valid(self, qa, qb) -> bool:
        """OMPL's motion validator: the conservative motion check pumaga's planners search
        with (whatever it accepts, `motion_free` accepts)."""
        return self.checker.motion_is_valid(np.asarray(qa, dtype=float), np.asarray(qb, dtype=float))

    def motion_free(self, qa, qb) -> bool:
        """pumaga's conservative (continuous) check of the joint-linear motion qa → qb."""
        return self.scene.motion_is_free(
            self.robot,
            np.asarray(qa, dtype=float),
            np.asarray(qb, dtype=float),
            self_collision=self.self_collision,
        )

    def verify(self, path) -> tuple[bool, str | None]:
        """Joint limits, exact endpoints, conservative motion check of every motion."""
        path = [np.asarray(q, float) for q in path]
        if len(path) < 2:
            return False, "fewer than 2 configurations"
        if not (np.allclose(path[0], self.start, atol=1e-9) and np.allclose(path[-1], self.goal, atol=1e-9)):
            return False, "endpoints differ from start/goal"
        for i, q in enumerate(path):
            if not self.robot.within_limits(q):
                return False, f"configuration {i} outside the joint limits"
        for i, (a, b) in enumerate(zip(path[:-1], path[1:])):
            if not self.motion_free(a, b):
                return False, f"motion {i} -> {i + 1} collides (motion_is_free)"
        return True, None

    def verify_samples(self, res) -> tuple[bool, str | None]:
        """Second opinion on a timed pumaga result (pumaga verified the spline motion
        itself): its samples, at most ~1 ms apart, are within the joint limits and each chord
        between consecutive samples passes motion_is_free."""
        dur = res.duration or 0.0
        s = res.sample(max(dur / 2000.0, 1e-4))
        q = np.asarray(s["q"])
        if not (np.allclose(q[0], self.start, atol=1e-6) and np.allclose(q[-1], self.goal, atol=1e-6)):
            return False, "samples do not start/end at start/goal"
        for i, qi in enumerate(q):
            if not self.robot.within_limits(qi):
                return False, f"sample {i} outside the joint limits"
        for i in range(len(q) - 1):
            if not self.motion_free(q[i], q[i + 1]):
                return False, f"sampled chord {i} collides"
        return True, None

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
# Timing of untimed paths: pumaga's verified TOPP spline, then TOPP-RA (toppra) on it.


def dedup(path) -> np.ndarray:
    w = np.array([np.asarray(q, float) for q in path])
    seg = np.linalg.norm(np.diff(w, axis=0), axis=1)
    return w[np.concatenate([[True], seg > 1e-9])]


def pumaga_topp(env: Env, path) -> dict:
    """pumaga's own TOPP timing of the chord-length clamped cubic through `path`
    (`plan(scenario, method="timing", knots=path, timing={"interpolation": "topp"})`): the
    spline motion is checked continuously against the obstacles, with knots inserted where it
    leaves the free space. Returns the verified knots (the spline toppra then times) and
    pumaga's TOPP duration."""
    w = dedup(path)
    if len(w) < 2:
        return {"ok": False, "reason": "degenerate path"}
    r = pumaga.plan(
        env.scenario,
        method="timing",
        knots=w,
        raise_on_failure=False,
        timing={"interpolation": "topp"},
    )
    v = r.verification
    return {
        "ok": bool(v["collision_free"]) and bool(v["within_joint_limits"]),
        "limits_ok": bool(r.solved),
        "knots": np.asarray(r.q),
        "t_e": r.duration,
        "reason": r.reason,
    }


def toppra_time(env: Env, knots) -> float | None:
    """Duration of TOPP-RA's time-optimal parameterisation of the clamped cubic spline through
    `knots`, parameterised by joint-space chord length (the same curve as pumaga's TOPP
    spline), under the scenario's torque limits (pumaga's RNEA as the inverse dynamics) and
    velocity / acceleration limits if any. None when TOPP-RA fails."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    w = dedup(knots)
    if len(w) < 2:
        return 0.0
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
    pth = ta.SplineInterpolator(ss, w, bc_type="clamped")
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
# pumaga's planners, in process.


def run_pumaga(env: Env, method: str, seed: int, time_budget: float | None, threads: int | None) -> dict:
    t0 = time.perf_counter()
    r = pumaga.plan(
        env.scenario,
        method=method,
        seed=seed,
        time_budget=time_budget,
        threads=threads,
        raise_on_failure=False,
    )
    wall = time.perf_counter() - t0
    m = r.metrics
    out = {
        "solved": bool(r.solved),
        "reason": r.reason,
        "q": np.asarray(r.q).tolist(),
        "t_c": m["t_c"],
        "wall": wall,
        "n_configs": m["n_configs"],
        "min_clearance": m["min_clearance"],
    }
    if method in TIMED_METHODS:
        out.update(t_e=r.duration, d_s=m["d_s"], d_e=m["d_e"], t_topp=m["t_topp"], result=r)
    return out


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
            return env.motion_valid(to_q(s1), to_q(s2))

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
        # Asymptotically optimal: BIT* runs for the whole budget unless it proves its
        # solution optimal (the joint-space straight line, when that is free).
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
    return {"solved": True, "q": q, "t_c": t_c, "n_configs": len(q)}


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


def one_run(env: Env, planner: str, seed: int, a) -> dict:
    try:
        if planner in PUMAGA_METHODS:
            r = run_pumaga(env, planner, seed, a.time_budget, a.threads)
        else:
            r = run_ompl(env, planner, seed, a.bitstar_time, a.rrt_time)
    except Exception as e:  # a planner's failure is a failed run, not a crash
        r = {"solved": False, "reason": f"{type(e).__name__}: {e}", "t_c": None}
    rec = {
        "env": env.name,
        "planner": planner,
        "seed": seed,
        "ok": False,
        "d_s": None,
        "d_e": None,
        "t_e": None,
        "t_e_pumaga_topp": None,
        "q_len": None,
        "timing": None,
        "t_c": r.get("t_c"),
        "wall": r.get("wall"),
        "n_configs": r.get("n_configs"),
        "reason": r.get("reason"),
    }
    if not r["solved"]:
        return rec
    q = r.get("q") or []
    ok, why = env.verify(q)
    if ok and planner in TIMED_METHODS:
        ok, why = env.verify_samples(r["result"])
    if not ok:
        rec["reason"] = f"independent check failed: {why}"
        return rec
    rec["ok"] = True
    rec["reason"] = None
    w = np.asarray(q, float)
    rec["q_len"] = float(np.sum(np.linalg.norm(np.diff(w, axis=0), axis=1)))
    if planner in TIMED_METHODS:
        # pumaga's own metrics of the timed motion (d_s/d_e on the spline's samples).
        rec.update(d_s=r["d_s"], d_e=r["d_e"], t_e=r["t_e"], timing="pumaga spline GA", t_e_pumaga_topp=r.get("t_topp"))
        return rec
    rec["d_s"], rec["d_e"] = env.lengths(q)
    if a.no_topp:
        return rec
    try:
        pt = pumaga_topp(env, q)
        rec["t_e_pumaga_topp"] = pt.get("t_e") if pt["ok"] else None
        if pt["ok"]:
            rec["t_e"] = toppra_time(env, pt["knots"])
            rec["timing"] = "toppra on pumaga-verified spline"
            rec["timing_knots"] = len(pt["knots"])
        else:
            rec["timing"] = f"spline not verified: {pt.get('reason')}"
    except Exception as e:
        rec["timing"] = f"timing failed: {type(e).__name__}: {e}"
    return rec


def cycle_time_summary(runs, group_of, groups, planners) -> str:
    """Per pumaga timed method: in how many rows its median t_e is at most BIT* + TOPP-RA's
    (problems both solved), with the median ratio."""
    if "bitstar" not in planners:
        return ""
    out = []
    for m in [p for p in planners if p in TIMED_METHODS]:
        wins, rows, ratios = 0, 0, []
        for g in groups:
            by = {}
            for r in runs:
                if group_of[r["env"]] == g and r["ok"] and r["t_e"] is not None:
                    by.setdefault(r["planner"], {})[(r["env"], r["seed"])] = r["t_e"]
            both = sorted(set(by.get(m, {})) & set(by.get("bitstar", {})))
            if not both:
                continue
            rows += 1
            ours = statistics.median(by[m][k] for k in both)
            theirs = statistics.median(by["bitstar"][k] for k in both)
            wins += ours <= theirs
            ratios += [by[m][k] / by["bitstar"][k] for k in both]
        if rows:
            out.append(
                f"- `{m}`: median t_e ≤ BIT* + TOPP-RA's in {wins} of {rows} rows (on the problems both "
                f"solved); median per-problem ratio {statistics.median(ratios):.3f}."
            )
    return ("\n\n" + "\n".join(out)) if out else ""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0-4", help="seeds, e.g. 0-4 or 0,3 (default 0-4)")
    ap.add_argument(
        "--envs",
        default=",".join(DEFAULT_ENVS),
        help="scenario names (scenarios/thesis/NAME.toml or scenarios/NAME.toml) or paths, comma separated "
        "(default: Example 1's ten environments, Example 3, ur5_table, panda_shelf)",
    )
    ap.add_argument("--planners", default=None,
                    help="planners, comma separated (default: all; with --mbm: " + ",".join(MBM_PLANNERS) + ")")
    ap.add_argument("--mbm", default=None, help="MotionBenchMaker robots (panda,ur5) instead of --envs")
    ap.add_argument("--per-set", type=int, default=10, help="with --mbm: problems per set (default 10)")
    ap.add_argument("--sets", default=None, help="with --mbm: sets to run, comma separated (default all)")
    ap.add_argument("--bitstar-time", type=float, default=10.0, help="BIT* budget, s (default 10)")
    ap.add_argument("--rrt-time", type=float, default=10.0, help="RRT-Connect budget, s (it stops at its first path)")
    ap.add_argument("--time-budget", type=float, default=None, help="time budget of pumaga's planners, s (default none)")
    ap.add_argument("--threads", type=int, default=None, help="pumaga's worker threads (default: all cores)")
    ap.add_argument("--no-topp", action="store_true", help="skip the timing of untimed paths")
    ap.add_argument(
        "--search-every-seed",
        action="store_true",
        help="run the graph searches (seed-independent) for every seed, not only the first",
    )
    ap.add_argument("--out", default=None, help="write the markdown table here")
    ap.add_argument("--json", default=None, help="write every run's figures here (default: OUT with .json)")
    ap.add_argument("--venv", default=str(DEFAULT_VENV), help="virtual environment to set up and run in")
    ap.add_argument("--section", default=None,
                    help="section of benches/README.md to rewrite with the table "
                    "(default: compare, with --mbm compare_mbm)")
    ap.add_argument("--no-readme", action="store_true", help="do not rewrite benches/README.md")
    a = ap.parse_args()

    seeds = parse_seeds(a.seeds)
    if a.planners is None:
        a.planners = ",".join(MBM_PLANNERS if a.mbm else PUMAGA_METHODS + OMPL_METHODS)
    if a.section is None:
        a.section = "compare_mbm" if a.mbm else "compare"
    planners = [p for p in a.planners.split(",") if p]
    for p in planners:
        if p not in PUMAGA_METHODS + OMPL_METHODS:
            raise SystemExit(f"--planners: unknown planner {p!r} (available: {', '.join(PUMAGA_METHODS + OMPL_METHODS)})")
    if a.mbm:
        envs = []
        for robot in [r for r in a.mbm.split(",") if r]:
            sets = [x for x in a.sets.split(",") if x] if a.sets else None
            for e in pumaga.mbm_problems(robot, sets=sets, per_set=a.per_set):
                if e["problem"] is None:
                    _log(f"{robot}/{e['set']}/{e['index']}: unusable ({e['error']})")
                    continue
                envs.append(Env(problem=e["problem"], name=f"{robot}/{e['set']}/{e['index']}",
                                group=f"{robot}/{e['set']}"))
    else:
        envs = [Env(resolve_env(e)) for e in a.envs.split(",") if e]
    def seeds_of(planner):
        if planner in SEED_FREE_METHODS and not a.search_every_seed:
            return seeds[:1]
        return seeds

    total = len(envs) * sum(len(seeds_of(p)) for p in planners)
    _log(
        f"{len(envs)} environments x {len(planners)} planners x {len(seeds)} seeds = {total} runs; "
        f"pumaga {pumaga.__version__}, Python {platform.python_version()}"
    )

    runs = []
    t_start = time.perf_counter()
    for env in envs:
        for planner in planners:
            for seed in seeds_of(planner):
                t0 = time.perf_counter()
                rec = one_run(env, planner, seed, a)
                rec["harness_s"] = time.perf_counter() - t0
                runs.append(rec)
                done = len(runs)
                el = time.perf_counter() - t_start
                eta = el / done * (total - done)
                status = (
                    f"d_s {fmt(rec['d_s'])} d_e {fmt(rec['d_e'])} t_e {fmt(rec['t_e'])} t_c {fmt(rec['t_c'], 2)}"
                    if rec["ok"]
                    else f"FAILED ({(rec['reason'] or '')[:160]})"
                )
                _log(
                    f"[{done}/{total} {el / 60:.1f} min, ~{eta / 60:.0f} min left] "
                    f"{env.name:16s} {planner:12s} seed {seed}: {status}"
                )

    lines = [
        "| environment | planner | success | d_s (m) | d_e (m) | joint length (rad) | t_e (s) "
        "| t_TOPP pumaga (s) | t_c (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    group_of = {env.name: env.group for env in envs}
    groups = list(dict.fromkeys(env.group for env in envs))
    for g in groups:
        for planner in planners:
            rs = [r for r in runs if group_of[r["env"]] == g and r["planner"] == planner]
            good = [r for r in rs if r["ok"]]
            lines.append(
                f"| {g} | {planner} | {len(good)}/{len(rs)} | {fmt(med([r['d_s'] for r in good]))} | "
                f"{fmt(med([r['d_e'] for r in good]))} | {fmt(med([r['q_len'] for r in good]), 2)} | "
                f"{fmt(med([r['t_e'] for r in good]))} | "
                f"{fmt(med([r['t_e_pumaga_topp'] for r in good]))} | "
                f"{fmt(med([r['t_c'] for r in rs]), 3 if a.mbm else 2)} |"
            )
    table = "\n".join(lines) + cycle_time_summary(runs, group_of, groups, planners)
    header = (
        f"Seeds {a.seeds}; BIT* {a.bitstar_time:g} s; medians over the successful seeds (t_c over all "
        "seeds)"
        + (f"; {a.per_set} problems per MotionBenchMaker set, medians over problems and seeds"
           if a.mbm else "")
        + f"; pumaga's time budget {a.time_budget if a.time_budget is not None else 'none'}"
        + f", threads {a.threads or os.cpu_count()}"
        + ". The graph searches (astar, uniform_cost, greedy) do not depend on the seed"
        + ("" if a.search_every_seed else " and ran once")
        + ". Success: the planner's path passed the harness' own check (joint limits, endpoints, "
        "pumaga's continuous motion check of every motion). t_e: TOPP-RA (toppra) under the "
        "scenario's limits (torques by pumaga's RNEA) for untimed paths, along the chord-length "
        "clamped cubic through the path's configurations that pumaga verified collision-free; "
        "pumaga's own time for `indirect` and `trajectory` (spline GA). t_TOPP pumaga: pumaga's own "
        "TOPP-RA of the same geometric path (for `indirect`/`trajectory`: the bound t_topp of their spline). "
        f"Total harness time {(time.perf_counter() - t_start) / 60:.1f} min on "
        f"{platform.machine()} with {os.cpu_count()} cores.\n\n"
    )
    print(header + table)
    if a.out:
        Path(a.out).write_text(header + table + "\n")
    if not a.no_readme:
        write_section(a.section, command_line(__file__), header + table)
    jpath = a.json or (str(Path(a.out).with_suffix(".json")) if a.out else None)
    if jpath:
        Path(jpath).write_text(json.dumps(runs, indent=1, default=float))
    return 0


if __name__ == "__main__":
    rc = main()
    # The ompl 2.0 nanobind module reports spurious reference leaks at interpreter exit;
    # everything is written and flushed, so leave without the teardown.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc)
