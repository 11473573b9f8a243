"""The command line ``gearbox-floquet``: a module per command group, shared options."""

from validation.cli.main import (
    build_parser,
    main,
)

__all__ = [
    "main",
    "build_parser",
]
