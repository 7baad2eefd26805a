"""Many plans at once: on the local cores (the default), on any
:class:`concurrent.futures.Executor`, on a Ray cluster or on a Dask ``distributed.Client``.

Every pumaga object pickles exactly, so the problems travel to other processes and machines
and come back as the results a sequential loop gives (the same seed gives the same result
whatever the thread count).
"""

import concurrent.futures
import os
import sys
import threading
from typing import Any, Callable, Dict, Iterable, List, Optional, Tuple, Union

from . import _native

__all__ = ["plan_batch"]

Job = Tuple[Any, Dict[str, Any]]


class _Cancelled(Exception):
    """Raised in a plan's progress callback to stop it (the batch was interrupted)."""


def _plan_one(job: Job) -> Any:
    """Runs one plan; an exception is returned, not raised (it travels back pickled)."""
    target, kwargs = job
    try:
        return _native.plan(target, **kwargs)
    except Exception as e:  # noqa: BLE001 - every per-problem error is a value of the batch
        return e


def _jobs(problems: Iterable[Any], common: Dict[str, Any]) -> List[Job]:
    jobs = []
    for i, p in enumerate(problems):
        kw = dict(common)
        if isinstance(p, dict):
            p = dict(p)
            if "target" in p and "robot" in p:
                raise ValueError(f"`problems[{i}]`: give either 'target' or 'robot', not both")
            target = p.pop("target", p.pop("robot", None))
            if target is None:
                raise ValueError(
                    f"`problems[{i}]`: a dict needs 'robot' (with 'start', 'goal', ...) "
                    "or 'target'"
                )
            kw.update(p)
        elif isinstance(p, (_native.Scenario, _native.PlanningProblem)):
            target = p
        else:
            raise TypeError(
                f"`problems[{i}]`: expected a Scenario, a PlanningProblem or a dict of "
                f"pumaga.plan arguments, got {type(p).__name__}"
            )
        kw["raise_on_failure"] = False
        kw.setdefault("threads", 1)
        jobs.append((target, kw))
    return jobs


def _reporter(progress: Any, total: int) -> Optional[Callable[[int], None]]:
    if progress is None or progress is False:
        return None
    if progress is True:
        def line(done: int) -> None:
            sys.stderr.write(f"pumaga: {done}/{total} problems planned\n")
        return line
    if callable(progress):
        return lambda done: progress(done, total)
    raise TypeError(f"`progress`: expected True, False or a callable(done, total), got {progress!r}")


def _local(jobs: List[Job], workers: Optional[int], report: Any) -> List[Any]:
    """Threads of this process (planning releases the GIL); Ctrl-C stops every plan."""
    stop = threading.Event()

    def cancel_check(_generation: int, _best: float) -> None:
        if stop.is_set():
            raise _Cancelled()

    watched = []
    for target, kw in jobs:
        kw = dict(kw)
        kw.setdefault("progress", cancel_check)
        watched.append((target, kw))
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1)
    try:
        futures = [pool.submit(_plan_one, job) for job in watched]
        done = 0
        for _ in concurrent.futures.as_completed(futures):
            done += 1
            if report:
                report(done)
        return [f.result() for f in futures]
    except BaseException:
        stop.set()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    finally:
        pool.shutdown(wait=True)


def _ray(jobs: List[Job], report: Any) -> List[Any]:
    try:
        import ray
    except ImportError as e:
        raise ImportError("executor='ray' needs Ray: pip install pumaga[ray]") from e
    if not ray.is_initialized():
        ray.init()  # RAY_ADDRESS names the cluster; a local one otherwise
    remote = ray.remote(_plan_one)
    refs = [remote.options(num_cpus=job[1]["threads"] or 1).remote(job) for job in jobs]
    try:
        pending, done = list(refs), 0
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            done += len(ready)
            if report:
                report(done)
        return ray.get(refs)
    except BaseException:
        for r in refs:
            ray.cancel(r, force=True)
        raise


def _submitted(jobs: List[Job], executor: Any, report: Any) -> List[Any]:
    """Any object with ``submit(fn, arg)`` returning a future: a concurrent.futures
    Executor, or a Dask distributed Client (its tasks marked impure: run every one)."""
    dask = type(executor).__module__.split(".")[0] == "distributed"
    if dask:
        futures = [executor.submit(_plan_one, job, pure=False) for job in jobs]
    else:
        futures = [executor.submit(_plan_one, job) for job in jobs]
    try:
        if dask:
            import distributed

            finished: Iterable[Any] = distributed.as_completed(futures)
        else:
            finished = concurrent.futures.as_completed(futures)
        done = 0
        for _ in finished:
            done += 1
            if report:
                report(done)
        return [f.result() for f in futures]
    except BaseException:
        for f in futures:
            f.cancel()
        raise


def plan_batch(
    problems: Iterable[Any],
    executor: Union[None, str, Any] = None,
    *,
    max_workers: Optional[int] = None,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
    **kwargs: Any,
) -> List[Any]:
    """Plans every problem and returns the results in the order of ``problems``.

    ``problems``: Scenarios, PlanningProblems, or dicts of :func:`pumaga.plan` arguments
    (``{"robot": r, "start": q0, "goal": q1, "scene": s, "method": "path"}``; ``"target"``
    for a scenario or problem with overrides). ``kwargs`` (``method``, ``seed``,
    ``time_budget``, ``path={...}``, ...) apply to every problem, a dict's own keys win. Each
    plan runs on one thread unless ``threads=`` says otherwise: the problems are what runs in
    parallel.

    ``executor``: ``None`` — threads of this process, ``max_workers`` of them (default: one
    per core); ``"ray"`` — tasks on the Ray cluster that ``RAY_ADDRESS`` names (or a local
    one; ``pip install pumaga[ray]``); a Dask ``distributed.Client``; or any
    :class:`concurrent.futures.Executor` (e.g. a ``ProcessPoolExecutor``).

    Each entry of the returned list is a :class:`pumaga.Result` (``solved`` False with its
    ``reason`` when no plan was found) or the exception that problem raised (bad input:
    ``ValueError``); nothing is raised for one problem. ``progress``: True prints a line per
    finished problem on standard error; a callable gets ``(done, total)``. Ctrl-C stops the
    running plans and raises KeyboardInterrupt.
    """
    jobs = _jobs(problems, kwargs)
    report = _reporter(progress, len(jobs))
    if executor is None:
        return _local(jobs, max_workers, report)
    if max_workers is not None:
        raise ValueError("`max_workers`: only for the local executor (executor=None)")
    if isinstance(executor, str):
        if executor == "ray":
            return _ray(jobs, report)
        raise ValueError(f"`executor`: unknown name {executor!r} (\"ray\", or an executor object)")
    if not callable(getattr(executor, "submit", None)):
        raise TypeError(
            "`executor`: expected None, \"ray\", a concurrent.futures.Executor or a Dask "
            f"distributed.Client, got {type(executor).__name__}"
        )
    return _submitted(jobs, executor, report)
