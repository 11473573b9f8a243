"""The command line: JSON contracts of the commands, files written, bad input as one line."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from cli_run import run_main as cli

from models import load_gearbox, testbed


def test_info_json_gives_the_testbed_kinematics():
    """The program itself (``python -m validation.cli``, a subprocess); the other tests call
    its ``main`` in this process (tests/cli_run.py)."""
    r = subprocess.run([sys.executable, "-m", "validation.cli", "info", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["shaft_speeds_hz"] == pytest.approx([28.5, 11.4, 8.55], rel=1e-12)
    assert d["mesh_frequencies_hz"] == pytest.approx([912.0, 547.2], rel=1e-12)
    assert d["fundamental_hz"] == pytest.approx(182.4, rel=1e-12)
    assert all(2 < e < 3 for e in d["contact_ratios"])
    assert all(1e8 < k < 1e9 for k in d["mean_mesh_stiffness_n_per_m"])


def test_config_round_trip_and_modes_json(tmp_path):
    path = tmp_path / "g.toml"
    assert cli("config", "--out", str(path)).returncode == 0
    assert load_gearbox(path) == testbed()
    r = cli("modes", "--config", str(path), "--json", "--modes-per-plane", "4")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # default enriched basis: 6 torsional + 2 planes x (3 shafts x 4 modes + 2 shapes at
    # each of the 10 gears and bearings); the testbed's motor is speed-driven: its angle is
    # held (one torsional DOF fewer, no rigid-body mode), as in simulate and identify
    assert d["model"] == "amm" and d["rigid_body_modes"] == 0 and d["n_dof"] == 5 + 2 * (12 + 20)
    assert d["motor"] == "held" and "motor.drive = 'speed'" in d["motor_note"]
    f = np.array(d["frequencies_hz"])
    assert np.all(np.diff(f) > 0) and f[0] > 1.0
    # --free-drive: the free drive train, named in the output
    r = cli("modes", "--config", str(path), "--json", "--modes-per-plane", "4", "--free-drive")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["model"] == "amm" and d["rigid_body_modes"] == 1 and d["n_dof"] == 6 + 2 * (12 + 20)
    assert d["motor"] == "free" and "--free-drive" in d["motor_note"]


def test_floquet_json_keys():
    r = cli("floquet", "--json", "--harmonics", "12", "--basis", "modes")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("model", "method", "fundamental_hz", "harmonics", "hill_size", "frequencies_hz",
                "exponents", "multipliers_abs", "stable"):
        assert key in d, key
    assert d["harmonics"] == 12 and d["hill_size"] == (2 * 12 + 1) * 2 * 23
    assert d["fundamental_hz"] == pytest.approx(182.4)
    assert len(d["exponents"]) == len(d["multipliers_abs"]) == 46
    assert all(len(e) == 2 for e in d["exponents"]) and d["stable"] is True


@pytest.mark.parametrize("model", ["amm", "exudyn-modal"])
def test_simulate_writes_time_series_and_spectra(tmp_path, model):
    out = tmp_path / "sim"
    r = cli("simulate", "--model", model, "--duration", "0.05", "--out", str(out))
    assert r.returncode == 0, r.stderr
    for name in ("timeseries.csv", "spectra.csv", "summary.json", "spectra.png"):
        assert (out / name).stat().st_size > 0, name
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header.startswith("t_s,")
    for col in ("gear1.angular_velocity", "gear2.z", "stage1.deflection", "stage2.force",
                "input-far.force_y"):
        assert col in header.split(","), col


@pytest.mark.parametrize("edit, field", [
    (("teeth = 32", "teeth = 0"), "gears[0].teeth = 0"),
    (("length = 0.25", "lenght = 0.25"), "shafts[0].lenght"),
    (("stiffness_ratio = 0.0", "stiffness_ratio = 1.5"), "meshes[0].stiffness_ratio = 1.5"),
    (("position = 0.16", "position = 0.9"), "gears[0].position = 0.9"),
])
def test_bad_description_is_one_line_without_traceback(tmp_path, edit, field):
    text = (tmp_path / "g.toml")
    assert cli("config", "--out", str(text)).returncode == 0
    text.write_text(text.read_text().replace(*edit, 1))
    r = cli("info", "--config", str(text))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in r.stderr


def test_bad_arguments_exit_nonzero_and_write_nothing(tmp_path):
    r = cli("modes", "--modes-per-plane", "0")
    assert r.returncode != 0 and "--modes-per-plane" in r.stderr
    r = cli("modes", "--model", "fem")
    assert r.returncode != 0 and "fem" in r.stderr
    out = tmp_path / "nothing"
    r = cli("simulate", "--config", str(tmp_path / "missing.toml"), "--out", str(out))
    assert r.returncode == 2 and "missing.toml" in r.stderr and not out.exists()


def test_floquet_text_says_when_stability_is_not_determined():
    # H = 8 leaves 1e-3 of the basis energy on the truncation harmonics: the Hill basis is
    # not resolved, so its stability verdict must not read as "stable" nor "UNSTABLE"
    r = cli("floquet", "--harmonics", "8", "--basis", "modes", "--method", "hill")
    assert r.returncode == 0, r.stderr
    assert "stability NOT DETERMINED" in r.stdout.splitlines()[0]
    r = cli("floquet", "--harmonics", "8", "--basis", "modes", "--method", "hill", "--json")
    d = json.loads(r.stdout)
    assert d["stability_determined"] is False and d["success"] is False
