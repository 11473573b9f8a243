"""A stand-in worker function for the chunked-pool test of tests/test_batch.py, in a module
of its own so that the spawned workers import nothing else."""

from __future__ import annotations

import os

_RAN: list[str] = []


def chunk_case(task: dict) -> dict:
    """``kill`` exits its worker process (as a crash would); the others report their
    process and the cases that process ran before them."""
    if task["what"] == "kill":
        os._exit(9)
    before = list(_RAN)
    _RAN.append(task["name"])
    return {"status": "ok", "wall_time_s": 0.0, "result": {"pid": os.getpid(), "before": before}}
