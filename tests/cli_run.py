"""The command line run in the test's own process: ``main(argv)`` with its output captured.

A subprocess (``python -m validation.cli ...``) pays the interpreter start and the imports
(about 1.6 s of CPU each) for every call; tests about a command's contract (exit status,
JSON keys, files written, bad input as one line) get the same answer from ``main``, which is
what ``python -m validation.cli`` and the installed ``gearbox-floquet`` script call (the
program itself is still run as a subprocess by tests/test_cli.py, tests/test_batch.py and
.ci/run).  An uncaught exception propagates into the test, so a traceback fails it as it
did in the subprocess's stderr.
"""

from __future__ import annotations

import io
import subprocess
from contextlib import redirect_stderr, redirect_stdout


def run_main(*args) -> subprocess.CompletedProcess:
    """``validation.cli.main.main(args)``: a ``CompletedProcess`` with its exit status
    (argparse's refusals included: its ``SystemExit`` code) and the text it wrote to
    stdout and stderr."""
    from validation.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse: --help, bad options
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())
