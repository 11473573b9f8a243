"""Executors of a sweep's cases: in this process or on a local process pool.

:func:`run_case` is the worker function (plain data in, plain data out; a failing case is
recorded, never raised); :func:`pool_case` adds the worker-side JSON encoding and CPU
accounting.  :func:`iter_pool` runs the cases on a ``ProcessPoolExecutor`` and survives dead
workers (see :mod:`validation.sweep.batch`); cases whose analysis gives them a share key
(:mod:`validation.sweep.registry`) go to one worker together.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import multiprocessing
import os
import sys
import threading
import time
import traceback
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from validation.common.jsonify import jsonable
from validation.common.limits import check_request
from validation.sweep.file import gearbox_for
from validation.sweep.records import lost_outcome, summary_part
from validation.sweep.registry import WARM_ALL, analysis_for, run_analysis

__all__ = ["MAX_POOL_RESTARTS", "MAX_CHUNK", "START_METHOD", "run_case", "pool_case",
           "run_chunk", "iter_in_process", "grouped", "chunked", "iter_pool",
           "single_threaded_blas_env", "share_key_of", "warm_modules"]

MAX_POOL_RESTARTS = 10  # pool breaks tolerated before the rest is left not run
MAX_CHUNK = 4  # cases sharing a model (same share key) sent to one worker together, at most
START_METHOD = "auto"  # of the pool's worker processes: "auto" (see _mp_context), "spawn", "fork"
_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


def run_case(task: dict) -> dict:
    """Run one case (the worker function; plain data in, plain data out).

    ``task`` is :meth:`Case.task`.  Never raises for a failing case: the error type,
    message and traceback are returned with ``status = "failed"``.
    """
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:  # kept in the case file
        warnings.simplefilter("always")
        try:
            gb = gearbox_for(task)
            check_request(gb, task["analysis"], dict(task["options"], model=task["model"]))
            non_finite: list[str] = []
            result = jsonable(run_analysis(gb, task["analysis"],
                                           dict(task["options"], model=task["model"])),
                              non_finite=non_finite)
        except Exception as exc:  # a failing case is recorded, the sweep goes on
            tb = traceback.format_exception(type(exc), exc, exc.__traceback__)
            out = {"status": "failed", "wall_time_s": time.perf_counter() - t0,
                   "error": {"type": type(exc).__name__,
                             "message": str(exc).splitlines()[0] if str(exc) else "",
                             "traceback": "".join(tb[-12:])}}
        else:
            out = {"status": "ok", "wall_time_s": time.perf_counter() - t0, "result": result}
            if non_finite:  # stored as null, listed so that no NaN passes for a number
                out["non_finite"] = non_finite
    texts = list(dict.fromkeys(f"{w.category.__name__}: {str(w.message).splitlines()[0]}"
                               for w in caught if str(w.message)))
    if texts:
        out["warnings"] = texts[:20]
    return out


def pool_case(task: dict) -> dict:
    """The worker function of the pool and Dask executors: :func:`run_case`, with the
    result's JSON text (``result_json``, the case file's ``result`` member) encoded here
    in the worker, not in the parent, the result itself reduced to what the summary needs,
    and the worker's CPU accounting (``_worker``)."""
    cpu0, t0 = time.process_time(), time.time()
    out = run_case(task)
    if out["status"] == "ok":
        try:
            text = json.dumps(out["result"], indent=2, allow_nan=False)
        except (TypeError, ValueError) as exc:  # not storable: recorded as failed
            out = dict(lost_outcome(exc, "result not storable"), warnings=out.get("warnings"))
        else:
            out["result_json"] = text
            out["result"] = summary_part(out["result"])
    out["_worker"] = {"pid": os.getpid(), "cpu_at_start_s": cpu0,
                      "cpu_s": time.process_time() - cpu0, "start": t0, "end": time.time()}
    return out


def run_chunk(fn, tasks: list) -> list:
    """Several cases in one worker, one after the other (cases that share a model)."""
    return [fn(task) for task in tasks]



@contextlib.contextmanager
def single_threaded_blas_env():
    """Worker processes started inside this block get one BLAS/OpenMP thread each."""
    saved = {k: os.environ.get(k) for k in _THREAD_ENV}
    for k in _THREAD_ENV:
        os.environ.setdefault(k, "1")
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


# ----------------------------------------------------------------------------- executors
def iter_in_process(todo):
    """Yield ``(case, outcome)`` of each ``(case, task)`` of ``todo``, run in this process
    (:func:`pool_case`), in order."""
    for case, task in todo:
        yield case, pool_case(task)


def grouped(todo, key):
    """``todo`` with the items of equal ``key(task)`` next to each other (groups in the
    order of their first item, items in their order)."""
    if key is None:
        return list(todo)
    groups: dict = {}
    for item in todo:
        groups.setdefault(key(item[1]), []).append(item)
    return [item for items in groups.values() for item in items]


def chunked(queue, key, max_chunk: int = MAX_CHUNK) -> list[list]:
    """Consecutive items of equal ``key(task)`` in chunks of at most ``max_chunk`` (one
    item each without a key): each chunk runs in one worker, so the cases of a chunk
    share that worker's cached model."""
    out: list[list] = []
    last = object()
    for item in queue:
        k = None if key is None else key(item[1])
        if key is not None and out and k == last and len(out[-1]) < max_chunk:
            out[-1].append(item)
        else:
            out.append([item])
        last = k
    return out


def iter_pool(todo, workers, fn=None, max_restarts: int = MAX_POOL_RESTARTS,
               stats: dict | None = None, key=None, max_chunk: int = MAX_CHUNK,
               warm: tuple = (), info: dict | None = None):
    """Yield ``(case, outcome)`` from a local process pool, surviving dead workers.

    A worker that dies breaks the pool: its unfinished cases never ran and are not
    failures.  The pool is restarted; the cases that may have been running (the first
    ``workers + 1`` unfinished in submission order: the running ones and the one queued
    ahead) run alone next, so a case that kills its worker again is failed by itself.
    After ``max_restarts`` breaks the remaining cases are not yielded (not run).
    ``stats`` receives ``restarts`` and ``not_run``.

    With ``key`` (a function of the task), cases of equal key are sent to one worker
    together, in chunks of at most ``max_chunk`` (:func:`chunks`), so that they share
    its cached model; a break then makes every unfinished case of the first
    ``workers + 1`` unfinished chunks a suspect.  ``warm``: modules every worker
    imports when it starts (so that its start-up, not its first case, pays for them).
    ``info`` receives the ``start_method`` of the first pool.
    """
    fn = pool_case if fn is None else fn
    stats = {} if stats is None else stats
    stats.update(restarts=0, not_run=0)
    queue = grouped(todo, key)
    suspects: set[str] = set()
    while queue:
        alone = [item for item in queue if item[0].hash in suspects]
        done: set[str] = set()
        if alone:  # each suspect in a pool of its own, side by side: a break is its own
            yield from _alone_round(alone, fn, done, width=workers + 1, warm=warm)
            suspects.clear()
            queue = [item for item in queue if item[0].hash not in done]
            continue
        chunks = chunked(queue, key, max_chunk)
        broke = yield from _pool_round(chunks, min(workers, len(chunks)), fn, done, warm,
                                       info)
        unfinished = [[item[0].hash for item in chunk if item[0].hash not in done]
                      for chunk in chunks]
        unfinished = [hashes for hashes in unfinished if hashes]
        queue = [item for item in queue if item[0].hash not in done]
        if broke:
            stats["restarts"] += 1
            for hashes in unfinished[: min(workers, len(unfinished)) + 1]:
                suspects.update(hashes)
            if stats["restarts"] > max_restarts:
                stats["not_run"] = len(queue)
                return


def _alone_round(items, fn, done, width: int | None = None, warm: tuple = ()):
    """Run each case in a one-worker pool of its own, ``width`` at once (default all);
    a case whose pool breaks has killed its worker by itself and is failed."""
    width = len(items) if width is None else max(1, int(width))
    for i in range(0, len(items), width):
        yield from _alone_wave(items[i: i + width], fn, done, warm)


def _alone_wave(items, fn, done, warm=()):
    pools = []
    try:
        with single_threaded_blas_env():
            futures = {}
            for case, task in items:  # the pools started before run threads: spawn then
                ex = ProcessPoolExecutor(max_workers=1, mp_context=_mp_context(warm),
                                         initializer=_worker_init, initargs=(os.getpid(), warm))
                pools.append(ex)
                futures[ex.submit(fn, task)] = case
        for fut in as_completed(futures):
            case = futures[fut]
            try:
                outcome = fut.result()
            except BrokenProcessPool:
                outcome = lost_outcome(RuntimeError("worker process died"),
                                "its worker process died while running this case alone "
                                "(killed, crashed or out of memory)")
            done.add(case.hash)
            yield case, outcome
    except BaseException:  # interrupted: do not wait for the workers
        for ex in pools:
            processes = list((getattr(ex, "_processes", None) or {}).values())
            ex.shutdown(wait=False, cancel_futures=True)
            for proc in processes:
                with contextlib.suppress(Exception):
                    proc.terminate()
        raise
    for ex in pools:
        ex.shutdown(wait=True)


def _pool_round(chunks, workers, fn, done, warm=(), info=None):
    """One pool's life over ``chunks`` (lists of ``(case, task)``, each run in one
    worker): yields the finished cases (adding their hashes to ``done``); returns True
    when the pool broke (a worker died)."""
    ctx = _mp_context(warm)
    if info is not None:
        info.setdefault("start_method", ctx.get_start_method())
    broke = False
    with single_threaded_blas_env():
        ex = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                 initializer=_worker_init, initargs=(os.getpid(), warm))
        try:
            futures = {}
            for chunk in chunks:
                if len(chunk) == 1:
                    futures[ex.submit(fn, chunk[0][1])] = chunk
                else:
                    futures[ex.submit(run_chunk, fn, [task for _, task in chunk])] = chunk
            for fut in as_completed(futures):
                chunk = futures[fut]
                try:
                    outcomes = fut.result()
                except BrokenProcessPool:  # never ran to the end: not a failure of its own
                    broke = True
                    continue
                if len(chunk) == 1:
                    outcomes = [outcomes]
                for (case, _), outcome in zip(chunk, outcomes, strict=True):
                    done.add(case.hash)
                    yield case, outcome
        except BaseException:  # interrupted (or closed early): do not wait for the workers
            # (the running cases have no result file yet; a rerun computes them)
            processes = list((getattr(ex, "_processes", None) or {}).values())
            ex.shutdown(wait=False, cancel_futures=True)
            for proc in processes:
                with contextlib.suppress(Exception):
                    proc.terminate()
            raise
        ex.shutdown(wait=True)
    return broke


def _mp_context(warm=()):
    """The start method of the pool's workers: ``fork`` on Linux when this process runs
    no other thread and single-threaded BLAS (:data:`START_METHOD` ``"auto"``): a worker
    then starts with this process's imports (the ``warm`` modules imported here first)
    instead of importing them again, and exits without tearing them down; else ``spawn``
    (a fresh interpreter: macOS, Windows, a threaded parent, threaded BLAS)."""
    method = START_METHOD
    if method == "auto":
        blas_one = all(os.environ.get(k, "1") == "1" for k in _THREAD_ENV)
        method = "fork" if (sys.platform.startswith("linux") and blas_one
                            and threading.active_count() == 1) else "spawn"
    if method == "fork":
        for name in warm:
            with contextlib.suppress(Exception):
                importlib.import_module(name)
    return multiprocessing.get_context(method)


def _watch_parent(parent_pid: int, interval_s: float = 0.5) -> None:
    while os.getppid() == parent_pid:
        time.sleep(interval_s)
    os._exit(1)  # the sweep process is gone (killed): do not linger as an orphan


def _worker_init(parent_pid: int, warm: tuple = ()) -> None:
    """Pool worker start-up: exit when the parent sweep process dies (a SIGKILLed
    parent cannot shut its pool down, and idle workers would wait forever); import the
    ``warm`` modules (a failing import is left to the case that needs it)."""
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                     name="gearbox-floquet-parent-watch").start()
    for name in warm:
        with contextlib.suppress(Exception):
            importlib.import_module(name)





def share_key_of(analysis: str):
    """The function giving the cases of ``analysis`` that share a model the same key
    (they go to one worker together), or None."""
    return analysis_for(analysis).share_key


def warm_modules(analysis: str) -> tuple[str, ...]:
    """The modules a pool worker of an ``analysis`` sweep imports when it starts."""
    return WARM_ALL + analysis_for(analysis).warm
