"""``gearbox-floquet validate``, ``sweep`` and ``bench``: the commands that run many cases.

Their runners (:mod:`validation.suite.run`, :mod:`validation.sweep.batch`,
:mod:`validation.bench.run`) are imported by name when their command runs, from
:data:`RUNNERS` (``importlib.import_module``): imported with this module they would add
their start-up to every command, ``--help`` included.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from validation.cli.options import (
    add_config_option,
    add_set_option,
    gearbox_from_args,
    json_text,
    positive_int,
)

__all__ = ["RUNNERS", "register", "cmd_validate", "cmd_sweep", "cmd_bench"]

#: command -> the module that runs it, imported when the command runs
RUNNERS = {
    "validate": "validation.suite.run",
    "sweep": "validation.sweep.batch",
    "bench": "validation.bench.run",
}


def _runner(command: str):
    """The runner module of ``command`` (:data:`RUNNERS`)."""
    return importlib.import_module(RUNNERS[command])


def cmd_validate(args) -> int:
    """Run the validation suite; exit status 0 when every check passed."""
    gb = gearbox_from_args(args)
    res = _runner("validate").run_suite(gb, quick=args.quick, out=Path(args.out))
    print(res.summary_text())
    return 0 if res.passed else 1


def cmd_sweep(args) -> int:
    """Run a sweep file; exit status 0 when every case finished without error."""
    batch = _runner("sweep")
    try:
        res = batch.run_sweep_file(args.sweep, out=Path(args.out), workers=args.workers,
                                   scheduler=args.scheduler, retry_failed=args.retry_failed,
                                   quiet=args.quiet, max_cases=args.max_cases)
    except batch.SweepAbortError as exc:  # finished cases are kept; a rerun computes the rest
        print(f"gearbox-floquet: error: {exc}", file=sys.stderr)
        return 1
    print(res.summary_text())
    return 0 if res.n_failed == 0 and res.n_not_run == 0 else 1


def cmd_bench(args) -> int:
    """Measure the benchmarks (all, or those of ``--only``); exit status 0."""
    d = _runner("bench").run_bench(quick=args.quick, only=args.only or None)
    if args.json:
        print(json_text(d["figures"]))
    else:
        print(d["table"])
    return 0


def register(subparsers) -> None:
    """Add ``validate``, ``sweep`` and ``bench`` to the CLI's subparsers."""
    sp = subparsers.add_parser("validate", help="the cross-validation suite and its report")
    add_config_option(sp)
    add_set_option(sp)
    sp.add_argument("--quick", action="store_true", help="short runs (CI); every check runs")
    sp.add_argument("--out", default="out/validate", metavar="DIR")
    sp.set_defaults(func=cmd_validate)

    sp = subparsers.add_parser("sweep", help="batch of cases from a sweep file")
    sp.add_argument("sweep", metavar="SWEEP.toml",
                    help="[sweep] analysis, model, options; [grid] description paths = lists")
    sp.add_argument("--out", default="out/sweep", metavar="DIR",
                    help="output folder: cases/<hash>.json, summary.csv, sweep.json")
    sp.add_argument("--workers", type=positive_int("--workers"), default=None, metavar="N",
                    help="local worker processes (default: the core count; 1: in-process)")
    sp.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="Dask distributed scheduler address (e.g. tcp://host:8786)")
    sp.add_argument("--retry-failed", action="store_true",
                    help="recompute the cases recorded as failed")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.add_argument("--max-cases", type=positive_int("--max-cases"), default=None,
                    metavar="N", help="run grids of more than 10000 cases (default limit)")
    sp.set_defaults(func=cmd_sweep)

    sp = subparsers.add_parser("bench", help="performance figures measured side by side")
    sp.add_argument("--quick", action="store_true")
    sp.add_argument("--json", action="store_true")
    sp.add_argument("--only", action="append", default=[], metavar="NAME",
                    help="run only the benchmark NAME (repeatable; an unknown name lists "
                    "the valid ones)")
    sp.set_defaults(func=cmd_bench)
