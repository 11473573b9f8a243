"""Bearing-fault datasets: the ``bearing_dataset`` sweep analysis, its export with the bearing
labels, the example's SKF 6205 against the published characteristic frequencies, and bad
sweep options refused before anything runs."""

import json
from pathlib import Path

import numpy as np
import pytest

from models.bearings.description import rolling_frequencies
from models.description import load_gearbox
from validation.sweep.batch import run_sweep
from validation.sweep.file import SweepError, load_sweep, loads_sweep

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_example_bearing_is_the_published_skf_6205():
    gb = load_gearbox(EXAMPLES / "bearing_6205.toml")
    b = next(b for b in gb.bearings if b.rolling is not None)
    assert b.name == "input-motor-side"
    # the Case Western Reserve bearing data centre's table for the 6205-2RS JEM SKF drive-end
    # bearing: BPFO 3.5848, BPFI 5.4152, BSF 2.3571 (FTF 0.39828) x shaft speed; quoted to
    # the three decimals of the issue (BPFO 3.585, BPFI 5.415, BSF 2.357)
    o = rolling_frequencies(b.rolling, 1.0).orders()
    assert abs(o["bpfo"] - 3.585) < 5e-4 and abs(o["bpfi"] - 5.415) < 5e-4
    assert abs(o["bsf"] - 2.357) < 5e-4 and abs(o["ftf"] - 0.398) < 5e-4
    # negative control: one ball fewer (8) moves BPFO to 3.187, far outside the digits
    import dataclasses
    o8 = rolling_frequencies(dataclasses.replace(b.rolling, elements=8), 1.0).orders()
    assert abs(o8["bpfo"] - 3.585) > 0.3
    spec = load_sweep(EXAMPLES / "bearing_dataset.toml")
    assert spec.analysis == "bearing_dataset" and spec.n_cases == 12


def _small_sweep(**replace):
    text = (EXAMPLES / "bearing_dataset.toml").read_text()
    text = text.replace('config = "bearing_6205.toml"',
                        f'config = "{(EXAMPLES / "bearing_6205.toml").as_posix()}"')
    text = text.replace("duration = 0.25", "duration = 0.06")
    text = text.replace('"sweep.location" = ["outer", "inner", "element"]',
                        '"sweep.location" = ["outer"]')
    text = text.replace('"operating.speed_rpm" = [1710.0, 1797.0]',
                        '"operating.speed_rpm" = [1797.0]')
    for a, b in replace.items():
        text = text.replace(a, b)
    return text


@pytest.mark.slow
def test_bearing_dataset_sweep_and_export(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    h5py = pytest.importorskip("h5py")
    from validation.sweep.dataset import export

    out = tmp_path / "ds"
    res = run_sweep(_small_sweep(), out, workers=1, progress=False)
    assert res.n_done == 2 and res.n_failed == 0
    man = export(out)
    assert man["rows"] == 2 and "rolling-element forces" in man["signal"]
    rows = {r["fault_size"]: r for r in pq.read_table(out / "dataset" / "labels.parquet")
            .to_pylist()}
    healthy, spall = rows[0.0], rows[20e-6]
    for r in (healthy, spall):
        assert r["fault_type"] == "bearing_outer" and r["location"] == "outer"
        assert r["bearing"] == "input-motor-side" and r["load_torque"] == 40.0
        assert r["speed_rpm"] == 1797.0 and r["shaft_hz"] == pytest.approx(29.95)
        assert r["bpfo"] / r["shaft_hz"] == pytest.approx(3.5848, abs=5e-4)
        assert r["fs_hz"] == 12000.0 and r["n_samples"] == 721
    assert spall["width_deg"] == 10.0 and healthy["width_deg"] == 0.0
    # the spall's impacts: the record's RMS several times the healthy bearing's (which has
    # only its varying compliance, the mesh and the sensor noise) and a larger kurtosis
    assert spall["rms"] > 5 * healthy["rms"] and spall["kurtosis"] > healthy["kurtosis"]
    with h5py.File(out / "dataset" / "signals.h5", "r") as h5:
        for r in rows.values():
            case = json.loads((out / "cases" / f"{r['case']}.json").read_text())
            ds = h5[r["case"]]["housing_acceleration"]
            assert np.array_equal(ds[()], np.asarray(case["result"]["signal"]))
            assert ds.attrs["location"] == "outer" and ds.attrs["bpfo"] == r["bpfo"]


@pytest.mark.parametrize("a, b, words", [
    ("width_deg = 10.0 ", "width_deg = 45.0 ", ["sweep.width_deg = 45.0", "360 / Z = 40"]),
    ('"sweep.location" = ["outer"]', '"sweep.location" = ["outer", "cage"]',
     ['grid."sweep.location" = \'cage\'', "'element'"]),
    ('bearing = "input-motor-side"', 'bearing = "nope"', ["sweep.bearing = 'nope'"]),
    ('[0.0, 20.0e-6]', '[-1.0e-6]', ['grid."sweep.fault_size" = -1e-06', ">= 0"]),
    ('model = "amm"', 'model = "exudyn-beam"', ["sweep.model = 'exudyn-beam'", "'amm'"]),
])
def test_bearing_sweep_bad_options_one_line(tmp_path, a, b, words):
    text = _small_sweep(**{a: b})
    assert b in text
    with pytest.raises((SweepError, ValueError)) as exc:
        loads_sweep(text)
    msg = str(exc.value)
    assert all(w in msg for w in words) and "\n" not in msg, msg
    with pytest.raises((SweepError, ValueError)):
        run_sweep(text, tmp_path / "out", workers=1, progress=False)
    assert not (tmp_path / "out").exists()


def test_healthy_cases_share_one_record(monkeypatch):
    # a healthy record does not depend on the requested location, spall width, slip or
    # seed (the seed only seeds the sensor noise added afterwards): the example's healthy
    # cases go to one worker (share_key) and are integrated once there (healthy_record)
    import validation.sweep.bearing_dataset as bd

    spec = load_sweep(EXAMPLES / "bearing_dataset.toml")
    tasks = [c.task(spec.base) for c in spec.cases()]
    keys = {}
    for t in tasks:
        keys.setdefault(bd.share_key(t), []).append(t)
    healthy = [g for g in keys.values() if g[0]["options"].get("fault_size") == 0]
    # 3 locations x 2 speeds healthy: one group per speed; every spall case alone
    assert sorted(len(g) for g in healthy) == [3, 3]
    assert len(keys) == 2 + 6
    assert len({t["grid"]["operating.speed_rpm"] for t in healthy[0]}) == 1
    calls = []
    real = bd.bearing_fault_record  # the integration (and its anti-alias filter)

    def counted(*a, **k):
        calls.append(k)
        return real(*a, **k)

    monkeypatch.setattr(bd, "bearing_fault_record", counted)
    monkeypatch.setattr(bd, "_CACHE", {})
    gb = load_gearbox(EXAMPLES / "bearing_6205.toml")
    kw = {"bearing": "input-motor-side", "fault_size": 0.0, "duration": 0.01, "fs": 12000.0}
    a = bd.bearing_dataset_case(gb, location="outer", seed=0, **kw)
    b = bd.bearing_dataset_case(gb, location="inner", seed=0, slip_percent=1.0, **kw)
    c = bd.bearing_dataset_case(gb, location="element", seed=3, noise_rms=0.05, **kw)
    assert len(calls) == 1
    assert np.array_equal(a.signal, b.signal) and b.fault_type == "bearing_inner"
    assert not np.array_equal(a.signal, c.signal) and c.noise_rms == 0.05
    # the noise-free part is the same record: the difference is the seeded noise alone
    assert abs(np.std(c.signal - a.signal) - 0.05) < 0.02
    # negative control: another tolerance is another record, integrated afresh
    d = bd.bearing_dataset_case(gb, location="outer", rtol=1e-7, **kw)
    assert len(calls) == 2 and not np.array_equal(a.signal, d.signal)


def _hann_amplitudes(v):
    """Amplitude spectrum with the periodic Hann window of the record's own length, so that
    a record and a finer sampling of the same times estimate the same window integral."""
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(v.size) / v.size)
    return np.abs(np.fft.rfft((v - v.mean()) * w)) * 2 / w.sum()


def test_dataset_record_is_anti_aliased():
    """A dataset case's record (outer-race spall, 0.1 s at 12 kHz) against the same
    simulation's output at 48 kHz, unfiltered, over the same instants (the truth): in the
    pass band (to 0.45 fs) the spectra agree to the filter's ripple (1e-5 of the strongest
    line), the BPFO lines x1-5 to 1e-5 of themselves, and nowhere up to fs / 2 does the
    record exceed the truth by more than that (the filter only takes away; folded content
    would add).  Negative control: the same 48 kHz output sampled at 12 kHz without the
    filter (the old path) misses all three by > 1e-3 (the Hertzian contact's content above
    fs / 2, ~30 dB under the strongest line, folds into the band)."""
    from models.sensors import HOUSING_MASS_KG
    from validation.amm.antialias import filter_margin
    from validation.amm.rolling import simulate_bearing_fault
    from validation.sweep.bearing_dataset import bearing_dataset_case

    gb = load_gearbox(EXAMPLES / "bearing_6205.toml")
    fs, dur, opts = 12000.0, 0.1, {"bearing": "input-motor-side", "width_deg": 10.0}
    case = bearing_dataset_case(gb, location="outer", duration=dur, fs=fs, **opts)
    assert case["n_samples"] == round(dur * fs) + 1 and case["fs_hz"] == fs  # as unfiltered
    assert case["antialias"].startswith("Kaiser FIR low-pass at 4 x fs")
    assert case["passband_hz"] == 0.45 * fs and case["stopband_db"] == 100.0
    margin = filter_margin(fs)
    ref = simulate_bearing_fault(gb, location="outer", duration=dur + 2 * margin, fs=4 * fs,
                                 rtol=1e-6, **opts)
    start = int(np.searchsorted(ref.t, ref.t[0] + margin - 0.5 / (4 * fs)))
    x, truth48 = case["signal"][:-1], ref.signal / HOUSING_MASS_KG  # 0.1 s: 10 Hz bins
    # the record's first sample is one of the 4 instants at 48 kHz from the margin on: the one
    # where the record is nearest the unfiltered output (elsewhere it is a quarter step off)
    s0 = min(range(start, start + 4),
             key=lambda s: float(np.std(truth48[s:s + 4 * x.size:4] - x)))
    true = _hann_amplitudes(truth48[s0:s0 + 4 * x.size])[:x.size // 2 + 1]
    f = np.fft.rfftfreq(x.size, 1 / fs)
    band = (f > 3 / dur) & (f < 0.45 * fs)        # above the mean's window spread
    top = true[band].max()
    k = np.round(np.arange(1, 6) * case["bpfo"] * dur).astype(int)
    errors = {}
    for name, rec in (("filtered", x), ("plain", truth48[s0:s0 + 4 * x.size:4])):
        a = _hann_amplitudes(rec)
        errors[name] = (np.max(np.abs(a - true)[band]) / top, np.max(a - true) / top,
                        np.max(np.abs(a[k] - true[k]) / true[k]))
    assert max(errors["filtered"]) < 1e-5, errors
    assert min(errors["plain"]) > 1e-3, errors
