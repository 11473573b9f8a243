"""validation.spectrum.healthy and ``gearbox-floquet spectrum``: testbed lines against the AMM
time integration, the two steady-state routes on the testbed, JSON layout, bad input."""

import json

import numpy as np
import pytest

from floquet.forced import periodic_response
from models import testbed
from models.sensors import amm_outputs
from validation.amm.model import build_amm
from validation.cli.main import main
from validation.spectrum.healthy import predict_spectrum

BASIS = "modes"  # the 23-DOF basis keeps these tests fast; the physics is the same


@pytest.fixture(scope="module")
def gb():
    return testbed()


def test_testbed_steady_state_routes_agree(gb):
    amm = build_amm(gb, 3, BASIS, fix_motor=gb.motor.drive == "speed")
    system = amm.to_periodic_system(n_harmonics=40)
    a = periodic_response(system, amm.f, "monodromy")
    b = periodic_response(system, amm.f, "hbm")
    assert a.success and b.success
    out = amm_outputs(amm, ["stage1.deflection", "stage2.force",
                            "intermediate-a.housing_acceleration_z"], 40)
    ha, ya = a.outputs(out)
    hb, yb = b.outputs(out)
    for i in range(out.p):
        big = np.abs(yb[:, i]).max()
        for j in range(1, 28):
            assert abs(ya[ha == j, i][0] - yb[hb == j, i][0]) < 1e-8 * big


@pytest.mark.slow
def test_testbed_from_rest_lines_match_the_amm_simulation(gb):
    """Strongest well-separated, narrow (decay time > record) lines of the from-rest
    prediction (forced + free, decay weighted by the Hann window) against the Hann
    spectrum of the AMM integration (validation.amm.simulate, LSODA), within 3 %."""
    from validation.amm.simulate import simulate

    res = predict_spectrum(gb, ["stage1.deflection", "gear1.angular_velocity"],
                           excitation="transient", basis=BASIS, fmax_hz=3000.0)
    assert res.success, res.message
    amm = build_amm(gb, 3, BASIS, fix_motor=gb.motor.drive == "speed")
    fs, Tr = 20000.0, 0.5
    sim = simulate(amm, Tr, dt_out=1 / fs, initial="rest")
    out = amm_outputs(amm, list(res.sensors), 1)
    C0 = np.asarray(out.rows[0]).real
    n = amm.n
    for i, nm in enumerate(res.sensors):
        x = sim.x @ C0[i, :n] + sim.v @ C0[i, n:]
        pad = 8
        w = np.hanning(x.size)
        X = 2 * np.abs(np.fft.rfft((x - x.mean()) * w, pad * x.size)) / w.sum()
        fr = np.fft.rfftfreq(pad * x.size, 1 / fs)
        df = fs / x.size
        lines = res.sensors[nm].lines
        fl = np.array([ln.frequency_hz for ln in lines])
        al = np.array([ln.amplitude for ln in lines])
        t = np.arange(x.size) / fs
        checked = 0
        for ln in lines[:25]:
            d = np.abs(fl - ln.frequency_hz)
            near = (d > 0) & (d < 10 * df) & (al > 1e-2 * ln.amplitude)
            if near.any() or ln.frequency_hz < 5 * df or \
                    ln.decay_rate * Tr > 1:
                continue  # neighbour leakage; a line decaying within the record is broad
            expected = ln.amplitude * np.sum(w * np.exp(-ln.decay_rate * t)) / w.sum()
            sel = np.abs(fr - ln.frequency_hz) <= 1.5 * df
            got = X[sel].max()
            assert abs(got - expected) < 0.03 * expected, (nm, ln, got, expected)
            checked += 1
        assert checked >= 3, nm


def test_cli_json_layout(capsys, gb):
    rc = main(["spectrum", "--basis", BASIS, "--sensor", "stage1.deflection", "--sensor",
               "intermediate-a.housing_acceleration_z", "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert {"speed_rpm", "fundamental_hz", "excitation", "sensors"} <= set(d)
    s = d["sensors"]["stage1.deflection"]
    assert s["unit"] == "m"
    ln = s["lines"][0]
    assert set(ln) >= {"frequency_hz", "amplitude", "origin", "kind", "mode", "harmonic"}
    assert ln["origin"] == "stage1 mesh x1" and ln["kind"] == "mesh"
    assert abs(ln["frequency_hz"] - d["fundamental_hz"] * 5) < 1e-9


@pytest.mark.parametrize("argv, text", [
    (["--sensor", "gear9.y"], "valid names"),
    (["--excitation", "noise"], "--noise-psd"),
    (["--speed-rpm", "0"], "speed > 0"),
])
def test_cli_bad_input(capsys, tmp_path, argv, text):
    out = tmp_path / "spec"
    rc = main(["spectrum", "--basis", BASIS, "--out", str(out)] + argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert text in err and len(err.splitlines()) == 1
    assert not out.exists()
    if "gear9.y" in argv:
        assert "stage1.deflection" in err


def test_noise_psd_and_lines(gb):
    res = predict_spectrum(gb, ["intermediate-a.housing_acceleration_z"], excitation="noise",
                           noise_psd=1.0, basis=BASIS, fmax_hz=2500.0)
    s = res.sensors["intermediate-a.housing_acceleration_z"]
    assert s.psd is not None and s.psd_unit == "(m/s^2)^2/Hz"
    assert np.all(s.psd > 0)
    top = s.lines[0]
    # the strongest PSD peak lies at a basis frequency or one of its sidebands
    assert top.kind in ("basis", "sideband") and top.mode is not None
    fk = res.basis_frequencies_hz[top.mode - 1]
    assert abs(abs(fk + top.harmonic * res.fundamental_hz) - top.frequency_hz) < \
        2 * res.fundamental_hz / 20


def test_exudyn_modal_sensors_match_the_amm(gb):
    """Same Ritz basis: the Exudyn modal model's load lines equal the AMM's (sensor rows
    mapped through the handle's public attributes; independent assembly of the model)."""
    names = ["stage1.deflection", "stage1.force", "intermediate-a.housing_acceleration_z",
             "gear2.angular_velocity", "gear2.z"]
    a = predict_spectrum(gb, names, excitation="load", basis=BASIS, fmax_hz=2000.0)
    e = predict_spectrum(gb, names, model="exudyn-modal", excitation="load", basis=BASIS,
                         fmax_hz=2000.0)
    for nm in names:
        la = {ln.harmonic: ln.amplitude for ln in a.sensors[nm].lines}
        le = {ln.harmonic: ln.amplitude for ln in e.sensors[nm].lines}
        top = max(la.values())
        for j in (3, 5, 6, 10):
            assert abs(la[j] - le[j]) < 1e-4 * top, (nm, j, la[j], le[j])
