"""``gearbox-floquet spectrum`` on the GRC 750 kW example (a planetary stage joined to two
parallel stages): the housing spectrum under load, its files and its refusals."""

from __future__ import annotations

import json
from importlib.resources import files

import pytest

from validation.cli.main import main

GRC = str(files("models") / "examples" / "grc_750kw.toml")


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_spectrum_json_and_files(capsys, tmp_path):
    """One run: JSON on stdout (success, the lattice checked, lines named by origin at the
    transducer and the bearings) and the three files; the PNG is a figure."""
    out_dir = tmp_path / "o"
    code, out, err = run(capsys, "spectrum", "--config", GRC, "--json", "--out", out_dir)
    assert code == 0, err
    d = json.loads(out)
    assert d["success"] and d["harmonics"] == 5 and d["change"] <= 1e-4
    assert [round(f, 4) for f in d["base_frequencies_hz"]] == [172.5, 660.0, 36.4459]
    tr = d["sensors"]["ring_sensor"]["lines"]
    names = {ln["origin"] for ln in tr}
    assert {"planetary mesh x1 - 1 planet-pass", "intermediate mesh x2",
            "planetary 1 planet-pass"} <= names
    assert any(" + " in n and "planetary mesh" in n and "intermediate mesh" in n
               for n in names)  # combinations named by both stages
    assert "hss-a.force_z" in d["sensors"] and d["fmax_hz"] == pytest.approx(1452.0)
    for f in ("spectrum.json", "lines.csv", "spectrum.png"):
        assert (out_dir / f).is_file()
    assert (out_dir / "spectrum.png").read_bytes()[:4] == b"\x89PNG"
    assert "intermediate mesh x1 + 1 planet-pass" in (out_dir / "lines.csv").read_text()


@pytest.mark.parametrize("argv, text", [
    (["--model", "exudyn-modal"], "--model exudyn-modal: the planetary chain's spectrum"),
    (["--excitation", "noise", "--noise-psd", "1"], "--excitation noise: the planetary"),
    (["--sensor", "nope"], "--sensor nope: unknown; expected one of ring_sensor, "),
    (["--speed-rpm", "0"], "--speed-rpm = 0: expected a speed > 0"),
])
def test_refused_in_one_line_nothing_written(capsys, tmp_path, argv, text):
    out_dir = tmp_path / "o"
    code, out, err = run(capsys, "spectrum", "--config", GRC, *argv, "--out", out_dir)
    assert code == 2 and out == "" and err.strip().count("\n") == 0, err
    assert text in err
    assert not out_dir.exists()
