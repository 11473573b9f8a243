"""The command line ``gearbox-floquet``: a module per command group, the shared options in
:mod:`validation.cli.options`.  The entry point is :func:`validation.cli.main.main` (the
function is not re-exported here: ``validation.cli.main`` stays the module)."""

from validation.cli.main import build_parser

__all__ = [
    "build_parser",
]
