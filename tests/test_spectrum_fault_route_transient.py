"""`fault_route` with the transient excitation on a faulted description: checked before the
routes split and handed to the faulted transient spectrum (before, it was ignored there:
`--fault-route harmonic-balance --excitation transient` ran the knot route, and a bad value
passed unchecked).  Plumbing only: the routes themselves are tested in
tests/test_spectrum_faulted_transient.py and tests/test_localmodal.py."""

from __future__ import annotations

import pytest

import validation.spectrum.faulted_transient as sft
from models import testbed
from models.description.gearbox import gearbox_from_dict, gearbox_to_dict
from validation.cli.main import main
from validation.spectrum.healthy import SpectrumInputError, predict_spectrum


def _cracked():
    d = gearbox_to_dict(testbed())
    d["faults"] = [dict(gear="gear1", type="crack", tooth=0, depth=1e-3)]
    return gearbox_from_dict(d)


@pytest.mark.parametrize("fault_route, route", [("auto", None), ("knots", "knots"),
                                                ("harmonic-balance", "series")])
def test_transient_takes_the_fault_route(fault_route, route, monkeypatch):
    seen = {}

    def fake(*args, **kwargs):
        seen.update(kwargs)
        return "result"

    monkeypatch.setattr(sft, "faulted_transient_spectrum", fake)
    r = predict_spectrum(_cracked(), excitation="transient", fault_route=fault_route)
    assert r == "result" and seen["route"] == route


def test_transient_bad_fault_route_is_one_clear_error():
    with pytest.raises(SpectrumInputError, match="fault_route = 'series'"):
        predict_spectrum(_cracked(), excitation="transient", fault_route="series")


def test_cli_transient_harmonic_balance_route_is_the_series_route(tmp_path, monkeypatch,
                                                                   capsys):
    seen = {}

    def fake(*args, **kwargs):
        seen.update(kwargs)
        raise ValueError("stop here")

    monkeypatch.setattr(sft, "faulted_transient_spectrum", fake)
    path = tmp_path / "faulted.toml"
    assert main(["config", "--out", str(path)]) == 0
    with open(path, "a") as fh:
        fh.write('\n[[faults]]\ngear = "gear1"\ntype = "crack"\ntooth = 0\ndepth = 1e-3\n')
    capsys.readouterr()
    rc = main(["spectrum", "--config", str(path), "--excitation", "transient",
               "--fault-route", "harmonic-balance"])
    assert rc == 2 and seen["route"] == "series"
    assert capsys.readouterr().err.strip().endswith("stop here")
