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
from validation.sweep.batch import run_sweep
from validation.sweep.dataset import LABEL_COLUMNS, dataset_case, export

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


SEEDS = SWEEP.replace('"sweep.seed" = [3]', '"sweep.seed" = [3, 4, 5]')


def test_shared_steady_state_same_bits_on_1_and_2_workers_and_on_resume(tmp_path):
    """Cases differing only by seed share one steady state (per-worker cache, sent to one
    worker together): every record equals the one computed afresh by housing_signal with
    that seed, on 1 worker (in-process) and 2 (pool), and when a case is recomputed alone
    on resume."""
    from validation.faults.steady import diagnosis_gearbox, housing_signal
    from validation.sweep.dataset import _CACHE, share_key
    from validation.sweep.file import loads_sweep

    spec = loads_sweep(SEEDS)
    tasks = [c.task(spec.base) for c in spec.cases()]
    assert len({share_key(t) for t in tasks}) == 2  # 2 sizes x 3 seeds: 2 steady states
    r1 = run_sweep(SEEDS, tmp_path / "w1", workers=1, progress=False)
    _CACHE.clear()  # forked workers would start with this process's records
    r2 = run_sweep(SEEDS, tmp_path / "w2", workers=2, progress=False)
    assert (r1.n_done, r1.n_failed, r2.n_done, r2.n_failed) == (6, 0, 6, 0)
    # the 3 seeds of a size ran in one worker (one chunk each; a worker may take both)
    assert sorted(w["cases"] % 3 for w in r2.accounting["workers"].values()) in ([0], [0, 0])
    assert sum(w["cases"] for w in r2.accounting["workers"].values()) == 6

    def results(out):
        return {p.stem: json.loads(p.read_text())["result"]
                for p in (out / "cases").glob("*.json")}

    res1, res2 = results(tmp_path / "w1"), results(tmp_path / "w2")
    assert res1 == res2 and len(res1) == 6
    # independent of the cache: the record of one case by housing_signal with its seed
    g = diagnosis_gearbox(testbed(), [dict(gear="gear1", type="crack", tooth=0,
                                           depth=1.0e-3)], speed_rpm=1710.0, load_torque=40.0)
    fresh = housing_signal(g, "gear1", 10, 1024, noise_rms=0.01, seed=5,
                           max_frequency_hz=6000.0)
    hit = [r for r in res2.values() if r["seed"] == 5 and r["fault_size"] == 1.0e-3]
    assert len(hit) == 1 and np.array_equal(np.asarray(hit[0]["signal"]), fresh.x)
    # resume: a case deleted from the middle of a group is recomputed alone (cold cache)
    victim = next(c for c in r2.cases if c.grid["sweep.seed"] == 4)
    text = victim.path.read_text()
    victim.path.unlink()
    _CACHE.clear()
    r3 = run_sweep(SEEDS, tmp_path / "w2", workers=2, progress=False)
    assert (r3.n_done, r3.n_skipped) == (1, 5)
    assert json.loads(victim.path.read_text())["result"] == json.loads(text)["result"]
