"""`gearbox-floquet bench --quick --json` on the parallel-stage benchmarks: every figure present
and finite (the new machines' benchmarks: tests/test_bench_machines.py, so that the two halves
run on both test workers).

The targets themselves are not tested (timings depend on the machine); see validation.bench.run.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

#: The benchmarks this file runs (validation.bench.run.BENCHMARKS' parallel-stage ones).
GROUPS = ("floquet", "campbell", "exudyn", "vs_standalone", "batch", "faults", "nonlinear",
          "measure", "spectrum", "hill", "khp", "shafts", "beam_reference")

KEYS = (
    "exudyn.python_over_floor",
    "exudyn.symbolic_over_floor",
    "exudyn.beam_over_modal",
    "exudyn.vs_standalone",
    "floquet.dense_hill_s",
    "floquet.default_s",
    "floquet.speedup",
    "floquet.max_multiplier_error",
    "campbell.per_speed_s",
    "campbell.over_single",
    "batch.parallel_efficiency",
    "memory.peak_mb",
    "hill.default_model_s",
    "hill.modes8_s",
    "hill.assembly_share",
    "floquet.beam_model_s",
    "floquet.beam_model_16_s",
    "floquet.beam_model_error",
    "floquet.small_system_ms",
    "floquet.monodromy_small_ms",
    "floquet.khp_meissner_h32",
    "floquet.khp_meissner_h128",
    "floquet.khp_chain_h7",
    "floquet.khp_chain_h15",
    "exudyn.ancf_over_modal",
    "floquet.long_period_s",
    "floquet.long_period_error",
    "dataset.cases_per_hour",
    "dataset.parallel_efficiency",
    "nonlinear.over_brute_force",
    "identify.frequencies_s",
    "compare.per_minute_of_signal_s",
    "spectrum.steady_state_over_integration",
    "spectrum.psd_over_montecarlo",
)


def quick_bench_figures(groups, timeout: float) -> dict:
    """``gearbox-floquet bench --quick --json --only ...`` in a subprocess: its figures."""
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ)
    env["PYTHONPATH"] = str(root) + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run(
        [sys.executable, "-c", "from validation.cli.main import main; raise SystemExit(main())",
         "bench", "--quick", "--json", *(f"--only={name}" for name in groups)],
        capture_output=True, text=True, env=env, cwd=root, timeout=timeout, check=False,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    lines = out.stdout.splitlines()
    start = max(i for i, line in enumerate(lines) if line == "{")  # engine warnings come first
    return json.loads("\n".join(lines[start:]))


@pytest.mark.slow
@pytest.mark.exudyn
def test_bench_quick_json_has_every_key_finite():
    figures = quick_bench_figures(GROUPS, timeout=600)
    for key in KEYS:
        assert key in figures, key
        assert isinstance(figures[key], int | float) and math.isfinite(figures[key]), (
            key, figures[key])
    assert figures["floquet.default_s"] > 0 and figures["memory.peak_mb"] > 0
