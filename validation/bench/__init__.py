"""Benchmarks: every performance figure, each a ratio measured side by side in one run.

:func:`validation.bench.run.run_bench` runs them through one registry
(:data:`validation.bench.run.BENCHMARKS`).  Nothing is imported here, so that the dense Hill
process (:mod:`validation.bench.dense_hill`) loads only what it measures.
"""

__all__: list[str] = []
