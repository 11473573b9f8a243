"""``simulate`` and ``compare`` on a planetary stage joined to parallel stages (the GRC).

One record for the module: ``gearbox-floquet simulate`` over one carrier revolution
(2.716 s at 4096.3 Hz, DOP853 rtol 1e-7), started on the steady state's own state (no
settling: the static start needs 8 s of settling, ~45 s more CPU; the CLI's default).  The
checks:

- simulate: the record's lines (Hann bin of each line >= 1 % of each sensor's strongest
  dynamic line, 13 sensors) against the quasi-periodic steady state's bins over the same
  samples: measured 3.4e-5 over 2 revolutions; limit 2e-3 (the DOP853 record from the steady
  state's state, 3.6e-5 measured by the chain spectrum's own check).  Control: the same
  written record against the GRC with 4 planets: > 1e-2 off (simulate's success bound).
- compare: the record plus 0.5 N rms white noise on every channel (a sensor floor 4e-4 of
  the weakest sensor's strongest dynamic line) against the chain spectrum's lines: every
  significant peak explained, every check passes.  Control: the same record against the GRC
  with 4 planets fails (unexplained peaks, amplitude mismatches).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import validation.cli.planetary_chain_simulate as pcs
from models.description import load_gearbox, with_value
from validation.amm.planetary_chain_simulate import ChainSimulation
from validation.amm.planetary_simulate import planetary_load_case
from validation.cli.main import main
from validation.spectrum.planetary_chain_check import compare_chain
from validation.spectrum.planetary_chain_spectrum import chain_load_case, chain_spectrum

ROOT = Path(__file__).resolve().parents[1]
GRC = str(ROOT / "models" / "examples" / "grc_750kw.toml")
NOISE_N = 0.5


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def _one_revolution() -> float:
    return 1.0 / planetary_load_case(load_gearbox(GRC)).carrier_hz


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """One carrier revolution of the GRC by ``gearbox-floquet simulate`` (module docstring)."""
    out = tmp_path_factory.mktemp("grc") / "sim"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pcs, "SETTLE_S", 0.0)
        mp.setattr(pcs, "START", "steady")
        code = main(["simulate", "--config", GRC, "--duration", repr(_one_revolution()),
                     "--out", str(out)])
    assert code == 0
    return out


def _table(path):
    with open(path / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], float)


def _noisy(record, folder: Path, seed: int = 1) -> Path:
    """The record with ``NOISE_N`` rms white noise on every sensor channel."""
    head, a = _table(record)
    cols = [i for i, h in enumerate(head) if i and not h.startswith("ring_force_")]
    a[:, cols] += NOISE_N * np.random.default_rng(seed).standard_normal((a.shape[0], len(cols)))
    folder.mkdir()
    with open(folder / "timeseries.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(head)
        w.writerows([[f"{r[0]:.15g}"] + [f"{v:.10g}" for v in r[1:]] for r in a])
    (folder / "measurement.toml").write_text((record / "measurement.toml").read_text())
    return folder / "measurement.toml"


@pytest.mark.slow
def test_simulate_record_against_the_steady_state(record):
    s = json.loads((record / "summary.json").read_text())
    assert s["revolutions"] == 1 and s["success"] is True
    assert abs(s["duration_s"] - _one_revolution()) < 1e-12
    assert s["compared_lines"] >= 40 and s["line_error"] <= 2e-3
    head, a = _table(record)
    gb = load_gearbox(GRC)
    sensors = chain_load_case(gb).sensors
    assert head[:1 + len(sensors)] == ["t_s", *sensors]
    assert a.shape[0] == round(s["fs_hz"] / s["carrier_hz"])  # whole revolution
    spectra = (record / "spectra.csv").read_text()
    assert "intermediate mesh x1 - 1 planet-pass" in spectra
    assert "planetary 1 planet-pass" in spectra
    for name in pcs.CHAIN_SIMULATE_FILES:
        assert (record / name).exists()
    # control: the written record against the GRC with 4 planets, through the same estimator
    sim = ChainSimulation(a[:, 0] + s["settle_s"], {nm: a[:, 1 + i] for i, nm in
                                                     enumerate(sensors)},
                          a[:, 1 + len(sensors):].T, s["settle_s"], s["rtol"], 0.0, 0)
    ok = compare_chain(chain_spectrum(chain_load_case(gb)), simulation=sim)
    assert ok.line_error <= 2e-3  # the record read back from the file
    wrong = chain_spectrum(chain_load_case(with_value(gb, "planetary[0].planet.count", 4)))
    bad = compare_chain(wrong, simulation=sim)
    assert bad.line_error > 1e-2 and not bad.success


@pytest.mark.slow
def test_compare_explains_the_simulated_record(record, tmp_path, capsys):
    meas = _noisy(record, tmp_path / "m")
    code, out, err = run(capsys, "compare", meas, "--config", GRC, "--out", tmp_path / "c")
    assert code == 0, out + err
    d = json.loads((tmp_path / "c" / "compare.json").read_text())
    assert d["success"] and all(v["passed"] for v in d["checks"].values())
    assert set(d["checks"]) >= {"all_peaks_explained"}
    peaks = [p for c in d["channels"].values() for p in c["peaks"]]
    assert len(peaks) > 100 and all(p["status"] == "explained" for p in peaks)
    origins = {p["origin"] for p in d["channels"]["ring_sensor"]["peaks"]}
    assert {"intermediate mesh x1", "planetary mesh x1",
            "planetary mesh x1 + intermediate mesh x1"} <= origins
    # control: the same record against the GRC with 4 planets
    code, out, err = run(capsys, "compare", meas, "--config", GRC, "--set",
                         "planetary[0].planet.count=4", "--json", "--out", "")
    assert code == 1, err
    d = json.loads(out)
    assert not d["success"] and not d["checks"]["all_peaks_explained"]["passed"]
    un = [p for c in d["channels"].values() for p in c["peaks"] if p["status"] == "unexplained"]
    assert len(un) > 50


def test_simulate_refuses_less_than_one_revolution(tmp_path, capsys):
    code, out, err = run(capsys, "simulate", "--config", GRC, "--duration", "2",
                         "--out", tmp_path / "o")
    assert code == 2 and out == "" and err.strip().count("\n") == 0
    assert "--duration = 2: expected >= 2.716 s (one carrier revolution" in err
    assert "s of CPU, plus ~" in err
    assert not (tmp_path / "o").exists()


def test_compare_refuses_unknown_sensor_and_unit(tmp_path, capsys):
    (tmp_path / "r.csv").write_text("t_s,x\n0,0\n0.001,1\n0.002,0\n")
    for sensor, unit, what in (
            ("lss-main.force_y", "N", "channels[0].sensor = 'lss-main.force_y': expected a "
             "sensor of the planetary chain (ring_sensor, sun-a.force_y"),
            ("ring_sensor", "m/s^2", "channels[0].unit = 'm/s^2': expected a unit of force")):
        (tmp_path / "m.toml").write_text(
            "[measurement]\nspeed_rpm = 1200.0\n\n[[channels]]\nfile = \"r.csv\"\n"
            f"column = \"x\"\nsensor = \"{sensor}\"\nunit = \"{unit}\"\ntime_column = \"t_s\"\n")
        code, out, err = run(capsys, "compare", tmp_path / "m.toml", "--config", GRC,
                             "--out", tmp_path / "c")
        assert code == 2 and out == "" and err.strip().count("\n") == 0, err
        assert what in err
        assert not (tmp_path / "c").exists()
