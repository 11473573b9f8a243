"""The ``dataset`` sweep analysis and its Parquet/HDF5/manifest export.

Checks: the labels and indicators of every case, the signals in HDF5 equal the case files',
the manifest's checksums, resume (a rerun computes nothing), seeded noise (same seed: same
record; another seed: the same steady state, noise of the stated rms), bad options.
"""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest

from models import testbed
from validation.batch import run_sweep
from validation.dataset import LABEL_COLUMNS, dataset_case, export

SWEEP = """
[sweep]
name = "t"
analysis = "dataset"
model = "amm"
fault_type = "crack"
gear = "gear1"
revolutions = 10
max_frequency_hz = 6000.0
[grid]
"sweep.fault_size" = [0.0, 1.0e-3]
"operating.speed_rpm" = [1710.0]
"load.torque" = [40.0]
"sweep.seed" = [3]
"""


def test_sweep_export_and_resume(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    h5py = pytest.importorskip("h5py")
    out = tmp_path / "ds"
    r1 = run_sweep(SWEEP, out, workers=1, progress=False)
    assert r1.n_failed == 0 and r1.n_done == 2
    man = export(out)
    assert man["rows"] == 2
    table = pq.read_table(out / "dataset" / "labels.parquet").to_pylist()
    assert set(LABEL_COLUMNS) <= set(table[0])
    by_size = {row["fault_size"]: row for row in table}
    healthy, cracked = by_size[0.0], by_size[1.0e-3]
    assert healthy["speed_rpm"] == 1710.0 and healthy["load_torque"] == 40.0
    assert healthy["seed"] == 3 and healthy["fault_type"] == "crack"
    # the crack raises FM4 and the sideband energy ratio
    assert cracked["fm4"] > 3 + 4 * math.sqrt(24 / 1024) > healthy["fm4"]
    assert cracked["sideband_energy_ratio"] > 3 * healthy["sideband_energy_ratio"]
    with h5py.File(out / "dataset" / "signals.h5", "r") as h5:
        for row in table:
            case = json.loads((out / "cases" / f"{row['case']}.json").read_text())
            x = h5[row["case"]]["housing_acceleration"][()]
            assert np.array_equal(x, np.asarray(case["result"]["signal"]))
            assert h5[row["case"]]["housing_acceleration"].attrs["fs_hz"] == row["fs_hz"]
    for name, info in man["files"].items():
        assert hashlib.sha256((out / "dataset" / name).read_bytes()).hexdigest() == \
            info["sha256"]
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")}
    r2 = run_sweep(SWEEP, out, workers=1, progress=False)
    assert r2.n_done == 0 and r2.n_skipped == 2
    after = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")}
    assert before == after


def test_seeded_noise_and_bad_options(tmp_path):
    gb = testbed()
    kw = dict(fault_type="crack", fault_size=0.5e-3, revolutions=5, max_frequency_hz=4000.0)
    a = dataset_case(gb, seed=1, **kw)
    b = dataset_case(gb, seed=1, **kw)
    c = dataset_case(gb, seed=2, **kw)
    assert np.array_equal(a["signal"], b["signal"])
    d = np.asarray(a["signal"]) - np.asarray(c["signal"])  # noise difference only
    assert np.std(d) == pytest.approx(math.sqrt(2) * 0.01, rel=0.05)
    with pytest.raises(ValueError, match="fault_type"):
        dataset_case(gb, fault_type="dent", fault_size=1e-3)
    with pytest.raises(ValueError, match="fault_size"):
        dataset_case(gb, fault_size=-1e-3)
    with pytest.raises(ValueError, match="expected finished"):
        export(tmp_path)  # no cases: nothing to export, nothing written
    assert not (tmp_path / "dataset").exists()
