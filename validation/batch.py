"""Batch sweeps: run every case of a sweep file on a process pool or a Dask cluster.

Output directory layout::

    DIR/sweep.json          the checked sweep definition (base description included)
    DIR/cases/<hash>.json   one file per finished case: definition, status, result or error
    DIR/summary.csv         one row per finished case: hash, status, grid values, scalars

Every file is written atomically (:mod:`validation.io`) by the parent process alone, as
each case completes, so a killed sweep loses no finished case and never leaves a partial
result behind.  A rerun computes only the cases without a result file and leaves the
others byte-identical; failed cases are recorded with their error and are recomputed
only with ``retry_failed=True`` (``--retry-failed``).  Results are made JSON-ready in the
worker (:func:`jsonable`); a non-finite number is stored as ``null`` and its place listed
under ``non_finite`` in the case file, never written as if it were a valid value.

Executors: ``workers=1`` runs in this process (easy debugging); more workers use a
``concurrent.futures.ProcessPoolExecutor`` (spawned processes, single-threaded BLAS so
that workers do not oversubscribe the cores); ``scheduler=ADDRESS`` submits the same task
function to a Dask distributed cluster (the ``distributed`` extra; the workers need this
package installed).

Faults: a case whose own run raises is recorded as failed, with its error.  A worker
process that dies (killed, crashed, out of memory) breaks a local pool: the cases it had
not finished never ran, so they are not failures; the pool is restarted and they go on.
The cases that may have been running when it broke run again alone, so a case that kills
its worker once more is failed by itself and no other case is charged.  After
:data:`MAX_POOL_RESTARTS` breaks the rest is left not run (a rerun computes it).  A Dask
sweep whose cluster has had no worker for ``dask_timeout_s`` stops with
:class:`SweepAbortError`, the finished cases kept.  A result file that does not hold a
complete record of its case (hash, analysis, model, a result or an error) does not count
as finished.  Grids above ``max_cases`` (:data:`MAX_CASES`) are refused before anything
is expanded or written.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import sys
import tempfile
import time
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path

from .io import write_json_atomic, write_text_atomic
from .jsonify import jsonable  # the one converter (validation.jsonify), importable from here
from .sweepfile import (
    Case,
    SweepAbortError,
    SweepError,
    SweepSpec,
    gearbox_for,
    load_sweep,
    loads_sweep,
    sweep_from_dict,
)

__all__ = [
    "SweepAbortError",
    "MAX_CASES",
    "MAX_POOL_RESTARTS",
    "DASK_TIMEOUT_S",
    "CaseOutcome",
    "SweepResult",
    "run_sweep",
    "run_sweep_file",
    "run_case",
    "jsonable",
    "parallel_efficiency",
    "host_parallel_efficiency",
    "N_FREQUENCY_COLUMNS",
]

MAX_CASES = 10_000  # larger grids need max_cases= / --max-cases
MAX_POOL_RESTARTS = 10  # pool breaks tolerated before the rest is left not run
DASK_TIMEOUT_S = 60.0  # a Dask cluster without workers this long aborts the sweep
N_FREQUENCY_COLUMNS = 6  # f1..fN columns of the summary (lowest distinct frequencies)
SUMMARY_INTERVAL_S = 1.0  # summary.csv is rewritten at most this often (and at the end)
_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
               "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class CaseOutcome:
    """One case of a sweep after the run.

    ``status`` is ``"ok"`` or ``"failed"``; ``computed`` tells whether it ran in this call
    (False: its result file existed and was left untouched).
    """

    hash: str
    index: int
    grid: dict
    status: str
    computed: bool
    wall_time_s: float
    path: Path
    error: str | None = None


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    n_cases : int
        Cases in the sweep.
    n_done : int
        Cases computed in this run (succeeded or failed).
    n_skipped : int
        Cases whose result file already existed and were not recomputed.
    n_failed : int
        Cases whose recorded status is ``failed`` after the run (recomputed or not).
    out : Path
        The output directory.
    wall_time_s : float
        Wall time of the whole call.
    cases : tuple of CaseOutcome
        Per case, in grid order.
    executor : str
        ``"in-process"``, ``"processes(N)"`` or ``"dask(ADDRESS)"``.
    """

    n_cases: int
    n_done: int
    n_skipped: int
    n_failed: int
    out: Path
    wall_time_s: float
    cases: tuple
    executor: str = "in-process"
    name: str = "sweep"
    n_not_run: int = 0
    pool_restarts: int = 0

    @property
    def n_ok(self) -> int:
        return self.n_cases - self.n_failed

    def summary_text(self) -> str:
        """A few lines for the terminal: counts, time, where the files are, failures."""
        lines = [
            f"sweep {self.name!r}: {self.n_cases} case(s), {self.n_done} computed, "
            f"{self.n_skipped} already done, {self.n_failed} failed"
            f"{f', {self.n_not_run} not run' if self.n_not_run else ''}; "
            f"{self.wall_time_s:.1f} s on {self.executor}",
            f"  results: {self.out / 'cases'}/  summary: {self.out / 'summary.csv'}",
        ]
        failed = [c for c in self.cases if c.status == "failed"]
        for c in failed[:10]:
            grid = ", ".join(f"{k}={v!r}" for k, v in c.grid.items())
            lines.append(f"  FAILED {c.hash} ({grid}): {c.error}")
        if len(failed) > 10:
            lines.append(f"  ... and {len(failed) - 10} more failed case(s)")
        if failed:
            lines.append("  failed cases are kept; rerun with --retry-failed to recompute them")
        if self.pool_restarts:
            lines.append(f"  the worker pool broke {self.pool_restarts} time(s) (a worker "
                         "process died) and was restarted")
        if self.n_not_run:
            lines.append(f"  {self.n_not_run} case(s) not run (no result, not failed): rerun "
                         "the sweep to compute them")
        return "\n".join(lines)


# ----------------------------------------------------------------------------- task
def run_case(task: dict) -> dict:
    """Run one case (the worker function; plain data in, plain data out).

    ``task`` is :meth:`Case.task`.  Never raises for a failing case: the error type,
    message and traceback are returned with ``status = "failed"``.
    """
    from .analyses import run_analysis
    from .limits import check_request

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


def _case_record(case: Case, outcome: dict) -> dict:
    rec = {
        "hash": case.hash,
        "analysis": case.analysis,
        "model": case.model,
        "options": case.options,
        "grid": case.grid,
        "status": outcome["status"],
        "wall_time_s": outcome["wall_time_s"],
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "version": _version(),
    }
    if outcome["status"] == "ok":
        rec["result"] = outcome["result"]
        if outcome.get("non_finite"):
            rec["non_finite"] = outcome["non_finite"]
    else:
        rec["error"] = outcome["error"]
    if outcome.get("warnings"):
        rec["warnings"] = outcome["warnings"]
    return rec


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("gearbox-floquet")
    except PackageNotFoundError:
        return "unknown"


def _error_text(err: dict | None) -> str | None:
    if not err:
        return None
    return f"{err.get('type', 'Error')}: {err.get('message', '')}"


# ----------------------------------------------------------------------------- summary
def _scalars(result: dict) -> dict:
    """Top-level numbers, bools and strings of a result, plus f1..fN (lowest distinct
    frequencies) from ``frequencies_hz``."""
    out = {}
    for k, v in result.items():
        if isinstance(v, bool | int | float | str):
            out[k] = v
    f = result.get("frequencies_hz")
    if isinstance(f, list) and all(isinstance(x, int | float) for x in f):
        distinct = []
        for x in sorted(abs(x) for x in f):
            if not distinct or x - distinct[-1] > 1e-9 * max(1.0, x):
                distinct.append(x)
        for i, x in enumerate(distinct[:N_FREQUENCY_COLUMNS]):
            out[f"f{i + 1}"] = x
    return out


def _summary_csv(spec: SweepSpec, records: list[tuple[Case, dict]]) -> str:
    """CSV text: ``hash, status, <grid paths>, case_time_s`` then the scalar outcomes
    (``error`` for failed cases); a result key equal to one of the first columns is
    written as ``result.<key>``."""
    grid_cols = [p for p, _ in spec.grid]
    fixed = ["hash", "status", *grid_cols, "case_time_s"]
    scal: list[str] = []
    rows = []
    for case, rec in records:
        row = {"hash": case.hash, "status": rec["status"],
               "case_time_s": rec.get("wall_time_s")}
        for p in grid_cols:
            v = case.grid[p]
            row[p] = v if isinstance(v, bool | int | float | str) else json.dumps(v)
        if rec["status"] == "ok":
            s = _scalars(rec.get("result") or {})
        else:
            s = {"error": _error_text(rec.get("error"))}
        for k, v in s.items():
            col = f"result.{k}" if k in fixed else k
            if col not in scal:
                scal.append(col)
            row[col] = v
        rows.append(row)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fixed + scal, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    return buf.getvalue()


# ----------------------------------------------------------------------------- files
def _read_record(path: Path, case: Case | None = None) -> dict | None:
    """The record in a case file, or None when it is missing or not a complete record
    (of ``case``): such a file does not count as finished and is recomputed."""
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or rec.get("status") not in ("ok", "failed"):
        return None
    if rec["status"] == "ok" and not (isinstance(rec.get("result"), dict) and rec["result"]):
        return None
    if rec["status"] == "failed" and not isinstance(rec.get("error"), dict):
        return None
    if case is not None and (rec.get("hash") != case.hash or rec.get("analysis") != case.analysis
                             or rec.get("model") != case.model):
        return None
    return rec


@contextlib.contextmanager
def _lock(out: Path):
    """Refuse a second sweep writing into the same directory at the same time."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    fh = open(out / ".lock", "a")  # noqa: SIM115 - held for the whole run
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise SweepError(f"out = {str(out)!r}: another sweep is writing there") from None
        yield
    finally:
        fh.close()


def _remove_stale_temporaries(cases_dir: Path) -> None:
    # left by a process killed inside write_bytes_atomic; never read as results
    for p in cases_dir.glob(".*.tmp"):
        with contextlib.suppress(OSError):
            p.unlink()


@contextlib.contextmanager
def _single_threaded_blas_env():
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
def _iter_in_process(todo):
    for case, task in todo:
        yield case, run_case(task)


def _iter_pool(todo, workers, fn=None, max_restarts: int = MAX_POOL_RESTARTS,
               stats: dict | None = None):
    """Yield ``(case, outcome)`` from a local process pool, surviving dead workers.

    A worker that dies breaks the pool: its unfinished cases never ran and are not
    failures.  The pool is restarted; the cases that may have been running (the first
    ``workers + 1`` unfinished in submission order: the running ones and the one queued
    ahead) run alone next, so a case that kills its worker again is failed by itself.
    After ``max_restarts`` breaks the remaining cases are not yielded (not run).
    ``stats`` receives ``restarts`` and ``not_run``.
    """
    fn = run_case if fn is None else fn
    stats = {} if stats is None else stats
    stats.update(restarts=0, not_run=0)
    queue = list(todo)
    suspects: set[str] = set()
    while queue:
        alone = [item for item in queue if item[0].hash in suspects]
        done: set[str] = set()
        if alone:  # each suspect in a pool of its own, side by side: a break is its own
            yield from _alone_round(alone, fn, done)
            suspects.clear()
            queue = [item for item in queue if item[0].hash not in done]
            continue
        broke = yield from _pool_round(queue, min(workers, len(queue)), fn, done)
        unfinished = [item[0].hash for item in queue if item[0].hash not in done]
        queue = [item for item in queue if item[0].hash not in done]
        if broke:
            stats["restarts"] += 1
            suspects.update(unfinished[: min(workers, len(unfinished)) + 1])
            if stats["restarts"] > max_restarts:
                stats["not_run"] = len(queue)
                return


def _alone_round(items, fn, done):
    """Run each case in a one-worker pool of its own, all at once; a case whose pool
    breaks has killed its worker by itself and is failed."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("spawn")
    pools = []
    try:
        with _single_threaded_blas_env():
            futures = {}
            for case, task in items:
                ex = ProcessPoolExecutor(max_workers=1, mp_context=ctx,
                                         initializer=_worker_init, initargs=(os.getpid(),))
                pools.append(ex)
                futures[ex.submit(fn, task)] = case
        for fut in as_completed(futures):
            case = futures[fut]
            try:
                outcome = fut.result()
            except BrokenProcessPool:
                outcome = _lost(RuntimeError("worker process died"),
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


def _pool_round(batch, workers, fn, done):
    """One pool's life: yields the finished cases (adding their hashes to ``done``);
    returns True when the pool broke (a worker died)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("spawn")
    broke = False
    with _single_threaded_blas_env():
        ex = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                 initializer=_worker_init, initargs=(os.getpid(),))
        try:
            futures = {ex.submit(fn, task): case for case, task in batch}
            for fut in as_completed(futures):
                case = futures[fut]
                try:
                    outcome = fut.result()
                except BrokenProcessPool:  # never ran to the end: not a failure of its own
                    broke = True
                    continue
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


def _watch_parent(parent_pid: int, interval_s: float = 0.5) -> None:
    while os.getppid() == parent_pid:
        time.sleep(interval_s)
    os._exit(1)  # the sweep process is gone (killed): do not linger as an orphan


def _worker_init(parent_pid: int) -> None:
    """Pool worker start-up: exit when the parent sweep process dies (a SIGKILLed
    parent cannot shut its pool down, and idle workers would wait forever)."""
    import threading

    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                     name="gearbox-floquet-parent-watch").start()


def _lost(exc, what):
    return {"status": "failed", "wall_time_s": 0.0,
            "error": {"type": type(exc).__name__, "message": f"{what}: {exc}",
                      "traceback": ""}}


def _dask_client(scheduler):
    try:
        from distributed import Client
    except ImportError:
        raise SweepError("scheduler: the Dask path needs the 'distributed' extra "
                         "(pip install 'gearbox-floquet[distributed]')") from None
    if isinstance(scheduler, Client):
        return scheduler, False, str(scheduler.scheduler.address)  # caller's client
    address = getattr(scheduler, "scheduler_address", scheduler)  # a cluster object
    if not isinstance(address, str) or not address:
        raise SweepError(f"scheduler = {scheduler!r}: expected a Dask scheduler address")
    try:
        client = Client(address, timeout="20s")
    except OSError as exc:
        raise SweepError(f"scheduler = {address!r}: cannot connect ({exc})") from None
    return client, True, address


def _iter_dask(todo, client, timeout_s: float = DASK_TIMEOUT_S, poll_s: float = 1.0):
    """Yield ``(case, outcome)`` from a Dask cluster; raise :class:`SweepAbortError` when the
    cluster has had no worker for ``timeout_s`` (the finished cases are already yielded)."""
    import uuid

    from distributed import wait

    run = uuid.uuid4().hex[:8]  # fresh keys: a reused client may still know old ones
    futures = {}
    for case, task in todo:
        fut = client.submit(run_case, task, key=f"gearbox-floquet-case-{case.hash}-{run}",
                            pure=False, retries=0)
        futures[fut] = case
    pending = set(futures)
    n_done = 0
    no_workers_since = None
    try:
        while pending:
            try:
                done, pending = wait(pending, timeout=poll_s, return_when="FIRST_COMPLETED")
            except Exception as exc:  # distributed's TimeoutError (its class varies)
                if "Timeout" not in type(exc).__name__:
                    raise
                done = set()
            for fut in done:
                case = futures[fut]
                try:
                    outcome = fut.result()
                except Exception as exc:  # task killed with its workers: recorded as failed
                    outcome = _lost(exc, "the Dask task failed")
                n_done += 1
                yield case, outcome
            if not pending:
                break
            if client.nthreads():
                no_workers_since = None
            elif no_workers_since is None:
                no_workers_since = time.monotonic()
            elif time.monotonic() - no_workers_since > timeout_s:
                raise SweepAbortError(
                    f"scheduler: no Dask worker for {timeout_s:g} s; {len(pending)} case(s) "
                    f"not run, {n_done} finished in this run kept (rerun to compute the rest)")
    finally:
        client.cancel(list(futures))


# ----------------------------------------------------------------------------- run
def _as_spec(spec_or_path) -> SweepSpec:
    if isinstance(spec_or_path, SweepSpec):
        return spec_or_path
    if isinstance(spec_or_path, dict):
        return sweep_from_dict(spec_or_path)
    if isinstance(spec_or_path, str) and "\n" in spec_or_path:
        return loads_sweep(spec_or_path)
    return load_sweep(spec_or_path)


def run_sweep(spec_or_path, out, workers: int | None = None, scheduler=None,
              retry_failed: bool = False, progress: bool | None = None,
              pool: bool = False, max_cases: int | None = None,
              dask_timeout_s: float = DASK_TIMEOUT_S) -> SweepResult:
    """Run a sweep; write ``out/sweep.json``, ``out/cases/<hash>.json``, ``out/summary.csv``.

    Parameters
    ----------
    spec_or_path : SweepSpec, path, dict or str
        A checked spec, a sweep file, its parsed tables, or its TOML text.
    out : path
        Output directory (created).  Nothing is written when the sweep is malformed.
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``, capped at the number of cases
        to compute); ``workers=1`` runs the cases in this process (with this process's
        BLAS threads; pool workers get one BLAS thread each).
    scheduler : str, distributed.Client or cluster, optional
        Send the cases to this Dask distributed scheduler instead of a local pool.
    retry_failed : bool
        Recompute cases recorded as failed (default: keep their record).
    progress : bool, optional
        Progress bar on stderr; default: only when stderr is a terminal.
    pool : bool
        Use the process pool even for one worker (default: ``workers=1`` runs in-process).
    max_cases : int, optional
        Largest grid run (default :data:`MAX_CASES`); larger ones are refused before
        their cases are expanded.
    dask_timeout_s : float
        Abort a Dask sweep whose cluster has had no worker this long (s).

    Returns
    -------
    SweepResult

    Raises
    ------
    SweepError
        A malformed sweep (before anything is written), or an unusable scheduler.
    SweepAbortError
        The Dask cluster lost all its workers (finished cases are kept).
    """
    t0 = time.perf_counter()
    spec = _as_spec(spec_or_path)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SweepError(f"workers = {workers!r}: expected an integer >= 1")
    limit = MAX_CASES if max_cases is None else max_cases
    if spec.n_cases > limit:  # counted, not expanded
        sizes = " x ".join(str(len(v)) for _, v in spec.grid)
        raise SweepError(f"grid: {spec.n_cases} cases ({sizes}): expected at most {limit} "
                         f"(--max-cases {spec.n_cases} runs them)")
    cases = spec.cases()
    client, own_client, address = (None, False, "") if scheduler is None \
        else _dask_client(scheduler)  # an unusable scheduler fails before any writing
    try:
        return _run(spec, cases, Path(out), workers, client, address, retry_failed,
                    progress, pool, t0, dask_timeout_s)
    finally:
        if own_client:
            client.close()


def _run(spec, cases, out, workers, client, address, retry_failed, progress, pool, t0,
         dask_timeout_s=DASK_TIMEOUT_S):
    if out.exists() and not out.is_dir():
        raise SweepError(f"out = {str(out)!r}: expected a folder (a file of that name exists)")
    cases_dir = out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    with _lock(out):
        _remove_stale_temporaries(cases_dir)
        _remove_stale_temporaries(out)
        definition = json.dumps(jsonable(spec.to_dict()), indent=2) + "\n"
        sweep_json = out / "sweep.json"
        if not sweep_json.exists() or sweep_json.read_text() != definition:
            write_text_atomic(sweep_json, definition)

        records: dict[str, dict] = {}
        todo = []
        for case in cases:
            rec = _read_record(cases_dir / f"{case.hash}.json", case)
            if rec is not None and (rec["status"] == "ok" or not retry_failed):
                records[case.hash] = rec
            else:
                todo.append((case, case.task(spec.base)))
        skipped = set(records)

        summary_csv = out / "summary.csv"

        def write_summary():
            done = [(c, records[c.hash]) for c in cases if c.hash in records]
            text = _summary_csv(spec, done)
            if not summary_csv.exists() or summary_csv.read_text() != text:
                write_text_atomic(summary_csv, text)

        n_workers = (os.cpu_count() or 1) if workers is None else workers
        n_workers = max(1, min(n_workers, len(todo)))
        pool_stats: dict = {}
        if not todo:
            executor = "nothing to compute"
            stream = iter(())
        elif client is not None:
            executor = f"dask({address})"
            stream = _iter_dask(todo, client, timeout_s=dask_timeout_s)
        elif workers == 1 and not pool:  # asked for: in-process (debugging)
            executor = "in-process"
            stream = _iter_in_process(todo)
        else:
            executor = f"processes({n_workers})"
            stream = _iter_pool(todo, n_workers, stats=pool_stats)

        from tqdm import tqdm

        show = sys.stderr.isatty() if progress is None else bool(progress)
        bar = tqdm(total=len(todo), disable=not show or not todo, file=sys.stderr,
                   unit="case", desc=spec.name)
        last_summary = 0.0
        n_failed_now = 0
        try:
            write_summary()
            for case, outcome in stream:
                rec = _case_record(case, outcome)
                try:
                    write_json_atomic(cases_dir / f"{case.hash}.json", rec)
                except (TypeError, ValueError) as exc:  # not storable: record the failure
                    rec = _case_record(case, _lost(exc, "result not storable"))
                    write_json_atomic(cases_dir / f"{case.hash}.json", rec)
                records[case.hash] = rec
                n_failed_now += rec["status"] == "failed"
                bar.update(1)
                bar.set_postfix(failed=n_failed_now, refresh=False)
                now = time.perf_counter()
                if now - last_summary >= SUMMARY_INTERVAL_S:
                    write_summary()
                    last_summary = now
        finally:
            bar.close()
            if hasattr(stream, "close"):
                stream.close()
            write_summary()

    outcomes = []
    for case in cases:
        rec = records.get(case.hash)
        if rec is None:  # interrupted before this case finished
            continue
        outcomes.append(CaseOutcome(
            hash=case.hash, index=case.index, grid=case.grid, status=rec["status"],
            computed=case.hash not in skipped, wall_time_s=float(rec.get("wall_time_s", 0.0)),
            path=cases_dir / f"{case.hash}.json", error=_error_text(rec.get("error"))))
    return SweepResult(
        n_cases=len(cases),
        n_done=sum(c.computed for c in outcomes),
        n_skipped=len(skipped),
        n_failed=sum(c.status == "failed" for c in outcomes),
        out=out,
        wall_time_s=time.perf_counter() - t0,
        cases=tuple(outcomes),
        executor=executor,
        name=spec.name,
        n_not_run=pool_stats.get("not_run", 0),
        pool_restarts=pool_stats.get("restarts", 0),
    )


def run_sweep_file(path, out, workers: int | None = None, scheduler=None,
                   retry_failed: bool = False, quiet: bool = False,
                   max_cases: int | None = None) -> SweepResult:
    """The CLI entry: :func:`run_sweep` on a sweep file (progress bar unless ``quiet``)."""
    return run_sweep(load_sweep(path), out, workers=workers, scheduler=scheduler,
                     retry_failed=retry_failed, progress=False if quiet else None,
                     max_cases=max_cases)


# ----------------------------------------------------------------------------- bench
def bench_spec(n_cases: int = 8, analysis: str = "floquet", harmonics: int = 10,
               duration: float = 0.2) -> SweepSpec:
    """A sweep of ``n_cases`` similar cases of about 1-3 s each (motor speeds 1200-2400
    rpm on the testbed, AMM model) for :func:`parallel_efficiency`."""
    speeds = [1200.0 + 1200.0 * i / max(1, n_cases - 1) for i in range(n_cases)]
    sweep = {"analysis": analysis, "model": "amm", "name": f"bench-{analysis}"}
    if analysis == "floquet":
        sweep["harmonics"] = harmonics
    elif analysis == "simulate":
        sweep["duration"] = duration
    return sweep_from_dict({"sweep": sweep, "grid": {"operating.speed_rpm": speeds}})


def parallel_efficiency(n_cases: int = 8, analysis: str = "floquet", harmonics: int = 10,
                        duration: float = 0.2, workers: int = 2, repeats: int = 1,
                        host_check: bool = True) -> dict:
    """Measure the same sweep on 1 and on ``workers`` local worker processes.

    Both runs use the process pool (``workers`` processes vs one worker process, each
    with single-threaded BLAS) into fresh temporary directories, so the ratio measures
    the executor's scaling (process start-up included) and not BLAS threading.  With
    ``repeats > 1`` the two runs alternate and the shortest time of each is kept.  On a
    host whose cores are busy with other work the efficiency is bounded by the free
    cores: ``host_efficiency`` measures that bound.

    Parameters
    ----------
    n_cases : int
        Cases in the sweep (:func:`bench_spec`: motor speeds 1200-2400 rpm).
    analysis : str
        ``floquet`` (default: Hill at ``harmonics``, about 1.2 s a case at H = 10),
        ``simulate`` (``duration`` s of the AMM time response, about 1.4 s a case at
        0.2 s) or ``modes`` (too short: process start-up dominates).  Measured on an
        otherwise idle 2-core host: floquet H = 10 t1 = 10.0 s, t2 = 5.6 s (efficiency
        0.90); simulate 0.2 s t1 = 11.6 s, t2 = 7.0 s (0.83).
    workers : int
        Worker processes of the parallel run.
    repeats : int
        Alternating repetitions of the pair of runs.
    host_check : bool
        Also measure :func:`host_parallel_efficiency` (before and after; about 2 s each).

    Returns
    -------
    dict
        ``t1_s``, ``tN_s`` and ``t{workers}_s`` (wall times), ``workers``, ``n_cases``,
        ``speedup`` = t1 / tN, ``efficiency`` = t1 / (workers tN), ``case_time_s`` (mean
        per-case time of the serial run), ``analysis`` and, with ``host_check``,
        ``host_efficiency`` (the same ratio for a pure-Python busy loop, mean of before
        and after: the ceiling the host allowed) and ``relative_efficiency`` =
        efficiency / host_efficiency.
    """
    spec = bench_spec(n_cases, analysis, harmonics, duration)
    host = [host_parallel_efficiency(workers)] if host_check else []
    times: dict[int, list[float]] = {1: [], workers: []}
    case_time = 0.0
    for _ in range(max(1, repeats)):
        for w in (1, workers):
            with tempfile.TemporaryDirectory(prefix="gearbox-sweep-bench-") as tmp:
                t = time.perf_counter()
                # one worker process (not in-process) so both runs start processes alike
                res = run_sweep(spec, Path(tmp), workers=w, progress=False, pool=True)
                times[w].append(time.perf_counter() - t)
            if res.n_failed:
                bad = next(c for c in res.cases if c.status == "failed")
                raise RuntimeError(f"benchmark sweep had {res.n_failed} failed case(s): "
                                   f"{bad.error}")
            if w == 1:
                case_time = sum(c.wall_time_s for c in res.cases) / max(1, len(res.cases))
    t1, tn = min(times[1]), min(times[workers])
    out = {"analysis": analysis, "n_cases": n_cases, "workers": workers,
           "t1_s": t1, "tN_s": tn, f"t{workers}_s": tn, "speedup": t1 / tn,
           "efficiency": t1 / (workers * tn), "case_time_s": case_time}
    if host_check:
        host.append(host_parallel_efficiency(workers))
        out["host_efficiency"] = sum(host) / len(host)
        out["relative_efficiency"] = out["efficiency"] / out["host_efficiency"]
    return out


def _spin(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def host_parallel_efficiency(workers: int = 2, seconds: float = 1.0) -> float:
    """Efficiency of ``workers`` processes running a pure-Python busy loop vs one.

    A control for :func:`parallel_efficiency`: on a host whose cores are busy with
    other work it is well below 1, and no executor can do better than it.  (With Linux
    scheduler autogroups, ``/proc/sys/kernel/sched_autogroup_enabled``, CPU time is shared
    per session: while another session keeps the cores busy, a sweep gets its share and
    extra worker processes do not add to it; the control then reads about 0.5.)
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    t = time.perf_counter()
    _spin(200_000)
    n = max(100_000, int(200_000 * seconds / max(time.perf_counter() - t, 1e-6) / 2))
    ctx = multiprocessing.get_context("spawn")
    times = {}
    for w in (1, workers):
        with ProcessPoolExecutor(max_workers=w, mp_context=ctx) as ex:
            list(ex.map(_spin, [1000] * w))  # start the processes first
            t = time.perf_counter()
            list(ex.map(_spin, [n] * (2 * workers)))
            times[w] = time.perf_counter() - t
    return times[1] / (workers * times[workers])
