"""``compare`` on a helical description: a record of the AMM's time integration (simulate,
from the static deflection) with axial channels is explained by the predicted lines of the
transient excitation; negative control: the spur twin's prediction (beta = 0, the same DOFs)
has no axial line and fails on the axial channels."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from models import load_gearbox
from models.description.writing import dumps_gearbox
from validation.analyses import simulate_data
from validation.bench.helical import HELICAL_EXAMPLE, spur_twin
from validation.measure.synthetic import ImpactResponse, write_measurement

CHANNELS = ("input-motor-side.force_x", "gear1.x", "stage1.deflection")
FS, DURATION, RESOLUTION = 10000.0, 0.25, 8.0


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    gb = load_gearbox(HELICAL_EXAMPLE)
    d = simulate_data(gb, duration=DURATION, sample_rate_hz=FS)
    r = ImpactResponse(t=d["t"], signals={k: d["signals"][k] for k in CHANNELS}, fs=FS,
                       impact_times=np.zeros(0), min_contact_margin=1.0, gearbox=gb)
    folder = tmp_path_factory.mktemp("helical_compare")
    path = write_measurement(folder, r, gb.operating.speed_rpm, noise=1e-4, seed=4)
    path.write_text(path.read_text().replace("[measurement]",
                                             f"[measurement]\nresolution_hz = {RESOLUTION}"))
    configs = {}
    for name, g in (("helical", gb), ("spur", spur_twin(gb))):
        configs[name] = folder / f"{name}.toml"
        configs[name].write_text(dumps_gearbox(g))
    return path, configs


def _compare(path, config):
    r = subprocess.run([sys.executable, "-m", "validation.cli", "compare", "--config",
                        str(config), str(path), "--excitation", "transient", "--fmax", "2000",
                        "--json"], capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr
    return r.returncode, json.loads(r.stdout)


@pytest.mark.slow  # the 0.25 s simulation (~15 s idle)
def test_simulated_axial_channels_are_explained(record):
    path, configs = record
    rc, res = _compare(path, configs["helical"])
    assert rc == 0 and res["success"], res["message"]
    for ch in CHANNELS:
        peaks = res["channels"][ch]["peaks"]
        assert len(peaks) >= 8 and all(p["status"] == "explained" for p in peaks), peaks
    # the axial channels' mesh lines, explained with their amplitudes (a time integration
    # against the Floquet/harmonic-balance lines: within the forced lines' 3 dB band, and
    # measured to 0.3 dB)
    fx = {round(p["frequency_hz"]): p for p in res["channels"][CHANNELS[0]]["peaks"]}
    for f, origin in ((912, "stage1 mesh x1"), (547, "stage2 mesh x1")):
        assert fx[f]["origin"] == origin and abs(fx[f]["amplitude_ratio_db"]) < 1.0, fx[f]
    # negative control: the spur prediction has no line on the axial channels
    rc, bad = _compare(path, configs["spur"])
    assert rc == 1 and not bad["success"]
    for ch in CHANNELS[:2]:
        assert all(p["status"] == "unexplained" for p in bad["channels"][ch]["peaks"])
