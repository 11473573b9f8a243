"""Batch sweeps: run every case of a sweep file on a process pool or a Dask cluster.

Output directory layout::

    DIR/sweep.json          the checked sweep definition (base description included)
    DIR/cases/<hash>.json   one file per finished case: definition, status, result or error
    DIR/summary.csv         one row per finished case: hash, status, grid values, scalars

Every file is written atomically (:mod:`validation.common.io`) by the parent process alone, as
each case completes, so a killed sweep loses no finished case and never leaves a partial
result behind.  A rerun computes only the cases without a result file and leaves the
others byte-identical; failed cases are recorded with their error and are recomputed
only with ``retry_failed=True`` (``--retry-failed``).  Results are made JSON-ready in the
worker (:func:`jsonable`); a non-finite number is stored as ``null`` and its place listed
under ``non_finite`` in the case file, never written as if it were a valid value.

Executors: ``workers=1`` runs in this process (easy debugging); more workers use a
``concurrent.futures.ProcessPoolExecutor`` (single-threaded BLAS so that workers do not
oversubscribe the cores; forked from this process on Linux when it runs no other thread,
so that they do not import the package again, else spawned: :data:`START_METHOD`);
``scheduler=ADDRESS`` submits the same task function to a Dask distributed cluster (the
``distributed`` extra; the workers need this package installed).  The serial part of a
sweep is kept small: workers encode their results' JSON themselves (the parent writes the
text), cases that share a model (:func:`_share_key`: a ``dataset`` case's seeds) go to one
worker together, and :attr:`SweepResult.accounting` tells where the CPU time went.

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
from dataclasses import dataclass, field
from pathlib import Path

from validation.common.io import write_json_atomic, write_text_atomic
from validation.common.jsonify import (
    jsonable,  # the one converter (validation.common.jsonify), importable from here
)
from validation.sweep.file import (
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
    "MAX_CHUNK",
    "cpu_efficiency",
]

MAX_CASES = 10_000  # larger grids need max_cases= / --max-cases
MAX_POOL_RESTARTS = 10  # pool breaks tolerated before the rest is left not run
DASK_TIMEOUT_S = 60.0  # a Dask cluster without workers this long aborts the sweep
N_FREQUENCY_COLUMNS = 6  # f1..fN columns of the summary (lowest distinct frequencies)
SUMMARY_INTERVAL_S = 1.0  # summary.csv is rewritten at most this often (and at the end)
MAX_CHUNK = 4  # cases sharing a model (same share key) sent to one worker together, at most
START_METHOD = "auto"  # of the pool's worker processes: "auto" (see _mp_context), "spawn", "fork"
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
    accounting : dict
        Where the time went, in CPU seconds (robust to other load on the host; see
        :func:`cpu_efficiency`): ``wall_s``; ``parent_cpu_s`` (this process, all its
        threads: set-up, receiving the results, writing the files; the cases excluded
        when they ran in-process) and ``parent_serial_cpu_s`` (its main thread alone);
        ``children_cpu_s`` (the pool's worker processes, start to exit, once they have
        exited); ``case_cpu_s`` (sum over the computed cases, measured in the workers);
        ``workers`` (per process: ``cases``, ``case_cpu_s``, ``startup_cpu_s`` = its CPU
        time before its first case: interpreter start and imports); ``startup_cpu_s``
        (mean over the workers); ``exit_cpu_s`` (mean per worker of the rest of its CPU:
        idle polling and exit); ``tail_s`` (wall from the last case's end to the return);
        ``start_method`` of the first local pool (``fork``, ``spawn``; None without one).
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
    accounting: dict = field(default_factory=dict, compare=False, repr=False)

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
    from validation.analyses import run_analysis
    from validation.common.limits import check_request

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


def _pool_case(task: dict) -> dict:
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
            out = dict(_lost(exc, "result not storable"), warnings=out.get("warnings"))
        else:
            out["result_json"] = text
            out["result"] = _summary_part(out["result"])
    out["_worker"] = {"pid": os.getpid(), "cpu_at_start_s": cpu0,
                      "cpu_s": time.process_time() - cpu0, "start": t0, "end": time.time()}
    return out


def _run_chunk(fn, tasks: list) -> list:
    """Several cases in one worker, one after the other (cases that share a model)."""
    return [fn(task) for task in tasks]


def _summary_part(result: dict) -> dict:
    """The part of a result that :func:`_scalars` reads (top-level scalars and
    ``frequencies_hz``): what the parent keeps of a case encoded in its worker."""
    out = {k: v for k, v in result.items() if isinstance(v, bool | int | float | str)}
    if "frequencies_hz" in result:
        out["frequencies_hz"] = result["frequencies_hz"]
    return out


_RESULT_SLOT = "\x00result-json\x00"


def _record_text(rec: dict, result_json: str | None = None) -> str:
    """The case file's text: ``json.dumps(rec, indent=2)``, with the result's own text
    (``json.dumps(result, indent=2)``, encoded in the worker) spliced in as ``result``;
    the same bytes as encoding the whole record here."""
    if result_json is None:
        return json.dumps(rec, indent=2, allow_nan=False) + "\n"
    text = json.dumps(dict(rec, result=_RESULT_SLOT), indent=2, allow_nan=False)
    token = json.dumps(_RESULT_SLOT)
    if text.count(token) != 1:  # the slot's text elsewhere in the record: encode it all
        return json.dumps(dict(rec, result=json.loads(result_json)), indent=2,
                          allow_nan=False) + "\n"
    return text.replace(token, result_json.replace("\n", "\n  "), 1) + "\n"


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
        yield case, _pool_case(task)


def _grouped(todo, key):
    """``todo`` with the items of equal ``key(task)`` next to each other (groups in the
    order of their first item, items in their order)."""
    if key is None:
        return list(todo)
    groups: dict = {}
    for item in todo:
        groups.setdefault(key(item[1]), []).append(item)
    return [item for items in groups.values() for item in items]


def _chunks(queue, key, max_chunk: int = MAX_CHUNK) -> list[list]:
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


def _iter_pool(todo, workers, fn=None, max_restarts: int = MAX_POOL_RESTARTS,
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
    together, in chunks of at most ``max_chunk`` (:func:`_chunks`), so that they share
    its cached model; a break then makes every unfinished case of the first
    ``workers + 1`` unfinished chunks a suspect.  ``warm``: modules every worker
    imports when it starts (so that its start-up, not its first case, pays for them).
    ``info`` receives the ``start_method`` of the first pool.
    """
    fn = _pool_case if fn is None else fn
    stats = {} if stats is None else stats
    stats.update(restarts=0, not_run=0)
    queue = _grouped(todo, key)
    suspects: set[str] = set()
    while queue:
        alone = [item for item in queue if item[0].hash in suspects]
        done: set[str] = set()
        if alone:  # each suspect in a pool of its own, side by side: a break is its own
            yield from _alone_round(alone, fn, done, width=workers + 1, warm=warm)
            suspects.clear()
            queue = [item for item in queue if item[0].hash not in done]
            continue
        chunks = _chunks(queue, key, max_chunk)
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
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    pools = []
    try:
        with _single_threaded_blas_env():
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


def _pool_round(chunks, workers, fn, done, warm=(), info=None):
    """One pool's life over ``chunks`` (lists of ``(case, task)``, each run in one
    worker): yields the finished cases (adding their hashes to ``done``); returns True
    when the pool broke (a worker died)."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    ctx = _mp_context(warm)
    if info is not None:
        info.setdefault("start_method", ctx.get_start_method())
    broke = False
    with _single_threaded_blas_env():
        ex = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                 initializer=_worker_init, initargs=(os.getpid(), warm))
        try:
            futures = {}
            for chunk in chunks:
                if len(chunk) == 1:
                    futures[ex.submit(fn, chunk[0][1])] = chunk
                else:
                    futures[ex.submit(_run_chunk, fn, [task for _, task in chunk])] = chunk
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
    import importlib
    import multiprocessing
    import threading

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
    import importlib
    import threading

    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                     name="gearbox-floquet-parent-watch").start()
    for name in warm:
        with contextlib.suppress(Exception):
            importlib.import_module(name)


#: Modules a worker imports at start-up, per analysis (besides :data:`_WARM_ALL`).
_WARM = {"dataset": ("validation.sweep.dataset", "validation.faults.steady",
                     "validation.faults.indicators", "validation.amm.model",
                     "floquet.longperiod.harmonic")}
_WARM_ALL = ("validation.analyses", "validation.common.limits")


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
        fut = client.submit(_pool_case, task, key=f"gearbox-floquet-case-{case.hash}-{run}",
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
    usage0 = _usage()
    serial_cpu0 = time.thread_time()
    worker_rows: list[dict] = []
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
                if rec["status"] == "ok":  # the summary's part: results can be large
                    rec = dict(rec, result=_summary_part(rec["result"]))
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
        pool_info: dict = {}
        if not todo:
            executor = "nothing to compute"
            stream = iter(())
        elif client is not None:
            executor = f"dask({address})"
            stream = _iter_dask(todo, client, timeout_s=dask_timeout_s)
        elif workers == 1 and not pool:  # asked for: in-process (debugging)
            executor = "in-process"
            stream = _iter_in_process(_grouped(todo, _share_key(spec.analysis)))
        else:
            executor = f"processes({n_workers})"
            stream = _iter_pool(todo, n_workers, stats=pool_stats, info=pool_info,
                                key=_share_key(spec.analysis),
                                warm=_WARM_ALL + _WARM.get(spec.analysis, ()))
        t_stream = time.time()

        from tqdm import tqdm

        class _Bar(tqdm):
            monitor_interval = 0  # no monitor thread: the pool may fork this process

        show = sys.stderr.isatty() if progress is None else bool(progress)
        bar = _Bar(total=len(todo), disable=not show or not todo, file=sys.stderr,
                   unit="case", desc=spec.name)
        last_summary = 0.0
        n_failed_now = 0
        try:
            write_summary()
            for case, outcome in stream:
                if "_worker" in outcome:
                    worker_rows.append(outcome.pop("_worker"))
                rec = _case_record(case, outcome)
                try:
                    write_text_atomic(cases_dir / f"{case.hash}.json",
                                      _record_text(rec, outcome.get("result_json")))
                except (TypeError, ValueError) as exc:  # not storable: record the failure
                    rec = _case_record(case, _lost(exc, "result not storable"))
                    write_json_atomic(cases_dir / f"{case.hash}.json", rec)
                if rec["status"] == "ok":
                    rec["result"] = _summary_part(rec["result"])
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
    wall = time.perf_counter() - t0
    return SweepResult(
        n_cases=len(cases),
        n_done=sum(c.computed for c in outcomes),
        n_skipped=len(skipped),
        n_failed=sum(c.status == "failed" for c in outcomes),
        out=out,
        wall_time_s=wall,
        cases=tuple(outcomes),
        executor=executor,
        name=spec.name,
        n_not_run=pool_stats.get("not_run", 0),
        pool_restarts=pool_stats.get("restarts", 0),
        accounting=_accounting(usage0, _usage(), time.thread_time() - serial_cpu0,
                               worker_rows, t_stream, wall,
                               local=client is None and executor.startswith("processes"),
                               in_process=executor == "in-process",
                               start_method=pool_info.get("start_method")),
    )


def _usage() -> tuple[float, float]:
    """CPU seconds (user + system) of this process and of its waited-for children."""
    try:
        import resource
    except ImportError:  # not POSIX: this process only
        return time.process_time(), float("nan")
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, kids.ru_utime + kids.ru_stime


def _accounting(usage0, usage1, serial_cpu, rows, t_stream, wall, local,
                in_process=False, start_method=None) -> dict:
    """The :attr:`SweepResult.accounting` of a run (see there)."""
    workers: dict[str, dict] = {}
    for r in rows:
        w = workers.setdefault(str(r["pid"]), {"cases": 0, "case_cpu_s": 0.0,
                                               "startup_cpu_s": r["cpu_at_start_s"],
                                               "first_start_s": r["start"] - t_stream,
                                               "last_end": r["end"]})
        w["cases"] += 1
        w["case_cpu_s"] += r["cpu_s"]
        w["startup_cpu_s"] = min(w["startup_cpu_s"], r["cpu_at_start_s"])
        w["first_start_s"] = min(w["first_start_s"], r["start"] - t_stream)
        w["last_end"] = max(w["last_end"], r["end"])
    last_end = max((w.pop("last_end") for w in workers.values()), default=None)
    case_cpu = sum(r["cpu_s"] for r in rows)
    parent = usage1[0] - usage0[0]
    if in_process:  # the cases ran on the main thread: not the parent's own part
        serial_cpu = max(0.0, serial_cpu - case_cpu)
        parent = max(0.0, parent - case_cpu)
    children = usage1[1] - usage0[1] if local else float("nan")
    startup = (sum(w["startup_cpu_s"] for w in workers.values()) / len(workers)
               if local and workers else 0.0)
    exit_cpu = (max(0.0, children - case_cpu - startup * len(workers)) / len(workers)
                if local and workers else 0.0)
    return {"wall_s": wall, "parent_cpu_s": parent,
            "parent_serial_cpu_s": serial_cpu, "children_cpu_s": children,
            "case_cpu_s": case_cpu, "n_cases": len(rows), "workers": workers,
            "startup_cpu_s": startup, "exit_cpu_s": exit_cpu,
            "tail_s": (time.time() - last_end) if last_end is not None else 0.0,
            "start_method": start_method}


def cpu_efficiency(accounting: dict, workers: int) -> dict:
    """Parallel efficiency on ``workers`` idle cores estimated from a run's CPU times
    (:attr:`SweepResult.accounting`), by Amdahl's law: independent of other load on the
    host, unlike the wall-clock ratio.

    The serial part ``S`` is what does not shrink with more workers: one worker's start-up
    and exit (every worker pays them, at the same time) and the parent's CPU (set-up,
    receiving the results, writing the files; counted as serial although on a machine
    with a core to spare it overlaps the workers).  The parallel part ``P`` is the cases' CPU.
    ``t1 = S + P``; ``tN = S + max_i P_i`` with the run's own split of the cases over its
    workers when it had ``workers`` of them (load imbalance included), else ``P / workers``.

    Returns
    -------
    dict
        ``serial_s``, ``parallel_s``, ``serial_fraction`` = S / (S + P), ``t1_est_s``,
        ``tN_est_s``, ``imbalance`` = max_i P_i / (P / workers), ``efficiency`` =
        t1 / (workers tN), ``efficiency_balanced`` (the same with P / workers).
    """
    a = accounting
    serial = a["startup_cpu_s"] + a["exit_cpu_s"] + a["parent_cpu_s"]
    par = a["case_cpu_s"]
    split = [w["case_cpu_s"] for w in a["workers"].values()]
    biggest = max(split) if len(split) == workers else par / workers
    t1, tn = serial + par, serial + biggest
    balanced = serial + par / workers
    return {"serial_s": serial, "parallel_s": par,
            "serial_fraction": serial / t1 if t1 > 0 else float("nan"),
            "t1_est_s": t1, "tN_est_s": tn,
            "imbalance": biggest / (par / workers) if par > 0 else float("nan"),
            "efficiency": t1 / (workers * tn) if tn > 0 else float("nan"),
            "efficiency_balanced": t1 / (workers * balanced) if balanced > 0 else float("nan")}


def _share_key(analysis: str):
    """The function giving the cases of ``analysis`` that share a model the same key
    (they go to one worker together), or None."""
    if analysis == "dataset":
        from validation.sweep.dataset import share_key

        return share_key
    return None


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
        ``floquet`` (default: Hill at ``harmonics``), ``simulate`` (``duration`` s of the
        AMM time response) or ``modes``.  Measured earlier on an otherwise idle 2-core
        host with spawned workers, when a floquet case at H = 10 took about 1.2 s:
        t1 = 10.0 s, t2 = 5.6 s (efficiency 0.90); simulate 0.2 s t1 = 11.6 s, t2 = 7.0 s
        (0.83).  Now a floquet case at H = 10 takes about 0.1-0.16 s and forked workers
        start in milliseconds (spawned ones spend about 0.5 s CPU importing the package,
        which dominated a sweep this short).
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
        efficiency / host_efficiency.  From the CPU accounting of the fastest parallel
        run (robust to other load): ``efficiency_cpu`` (:func:`cpu_efficiency`, the
        estimate on ``workers`` idle cores), ``serial_fraction``, ``serial_s`` (one
        worker's start-up and exit + the parent's CPU), ``parallel_s`` (the
        cases' CPU) and ``accounting`` (that run's :attr:`SweepResult.accounting`).
    """
    spec = bench_spec(n_cases, analysis, harmonics, duration)
    for name in _WARM_ALL + _WARM.get(analysis, ()):  # imported before either run
        __import__(name)
    host = [host_parallel_efficiency(workers)] if host_check else []
    times: dict[int, list[float]] = {1: [], workers: []}
    case_time = 0.0
    acct: dict = {}
    for _ in range(max(1, repeats)):
        for w in (1, workers):
            with tempfile.TemporaryDirectory(prefix="gearbox-sweep-bench-") as tmp:
                t = time.perf_counter()
                # one worker process (not in-process) so both runs start processes alike
                res = run_sweep(spec, Path(tmp), workers=w, progress=False, pool=True)
                times[w].append(time.perf_counter() - t)
            if w == workers and times[w][-1] == min(times[w]):
                acct = res.accounting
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
    est = cpu_efficiency(acct, workers)
    out.update(efficiency_cpu=est["efficiency"], serial_fraction=est["serial_fraction"],
               serial_s=est["serial_s"], parallel_s=est["parallel_s"], accounting=acct)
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
