"""The Dask executor of a sweep: the same worker function on a distributed cluster.

Needs the ``distributed`` extra, imported when a scheduler is given.
"""

from __future__ import annotations

import time

from validation.sweep.file import SweepAbortError, SweepError
from validation.sweep.pool import pool_case
from validation.sweep.records import lost_outcome

__all__ = ["DASK_TIMEOUT_S", "dask_client", "iter_dask"]

DASK_TIMEOUT_S = 60.0  # a Dask cluster without workers this long aborts the sweep


def dask_client(scheduler):
    """``(client, owned, address)`` for ``scheduler`` (an address, a cluster object or a
    ``distributed.Client``); ``owned``: this call opened the client (close it after).
    SweepError for a missing extra, a bad address or a scheduler that cannot be reached."""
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


def iter_dask(todo, client, timeout_s: float = DASK_TIMEOUT_S, poll_s: float = 1.0):
    """Yield ``(case, outcome)`` from a Dask cluster; raise :class:`SweepAbortError` when the
    cluster has had no worker for ``timeout_s`` (the finished cases are already yielded)."""
    import uuid

    from distributed import wait

    run = uuid.uuid4().hex[:8]  # fresh keys: a reused client may still know old ones
    futures = {}
    for case, task in todo:
        fut = client.submit(pool_case, task, key=f"gearbox-floquet-case-{case.hash}-{run}",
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
                    outcome = lost_outcome(exc, "the Dask task failed")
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

