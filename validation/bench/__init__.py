"""Benchmarks: every performance figure, each a ratio measured side by side in one run."""

from validation.bench.run import (
    run_bench,
)

__all__ = [
    "run_bench",
]
