"""The validation suite: end to end on the testbed, and every case's criterion shown failing
on a deliberately wrong input (so a pass means something)."""

from __future__ import annotations

import dataclasses
import json

import pytest
from gearbox_cases import without_damping

from models import testbed, with_value
from validation.suite.cases import get_case

pytestmark = pytest.mark.slow


def test_validate_quick_end_to_end(tmp_path, capsys):
    """``gearbox-floquet validate --quick`` through the command line's ``main`` in this
    process (the command itself, ``python -m validation.cli`` and the installed script, is
    run by tests/test_cli.py and .ci/run): the simulations the cases keep (V3's beam model,
    V4's ramp) then serve the good runs of the tests below instead of being run again."""
    from validation.cli.main import main

    out = tmp_path / "val"
    code = main(["validate", "--quick", "--out", str(out)])
    r = capsys.readouterr()
    assert code == 0, r.out + r.err
    assert "validation PASSED" in r.out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is True and summary["quick"] is True
    names = {c["name"] for c in summary["checks"]}
    for case in ("V1", "V2", "V3", "V4", "V5"):
        assert any(n.startswith(case + ".") for n in names), case
    for c in summary["checks"]:
        assert set(c) >= {"name", "passed", "criterion", "values", "figures"}
        for fig in c["figures"]:
            assert (out / fig).stat().st_size > 10_000
    report = (out / "report.md").read_text()
    assert "PASSED" in report and "![v3_spectra.png](v3_spectra.png)" in report
    assert not list(out.glob(".*.tmp"))  # nothing half-written


def _intermediate_bearings_stiffer(gb, factor):
    for i, b in enumerate(gb.bearings):
        if b.shaft == "intermediate":
            gb = with_value(gb, f"bearings[{i}].stiffness_y", b.stiffness_y * factor)
            gb = with_value(gb, f"bearings[{i}].stiffness_z", b.stiffness_z * factor)
    return gb


def test_v1_fails_against_a_reference_with_stiffer_intermediate_bearings():
    # structural negative control: the AMM reference's intermediate bearings 5 % stiffer
    wrong = _intermediate_bearings_stiffer(testbed(), 1.05)
    r = get_case("V1").run(testbed(), quick=True, reference_gearbox=wrong)
    failed = {c.name for c in r.checks if not c.passed}
    assert {"modal_vs_amm_frequencies", "linearized_mesh_coupling",
            "floquet_basis_frequencies", "time_response",
            "ancf_shear_rigid_vs_converged_amm"} <= failed


def test_v2_fails_against_a_different_reference():
    from models.gears.derived import mesh_stiffness_model

    gb = testbed()
    mean = mesh_stiffness_model(gb, 0).mean  # ISO 6336 method B, computed
    wrong = with_value(gb, "meshes[0].stiffness.mean", 1.01 * mean)
    r = get_case("V2").run(gb, quick=True, reference_gearbox=wrong)
    failed = {c.name for c in r.checks if not c.passed}
    # the running start's full signal is the rigid rotation to 1e-8: only its vibration
    # check can see a 1 % stiffness error there
    assert {"response_standstill", "vibration_2100_rpm"} <= failed


def test_v3_passes_and_fails_with_stiffer_intermediate_bearings():
    """Structural negative control: the prediction made with the intermediate bearings
    10 % stiffer misses the beam model's peaks (the simulation is cached between runs)."""
    gb = testbed()
    good = get_case("V3").run(gb, quick=True)
    assert good.passed, [(c.name, c.values) for c in good.checks if not c.passed]
    free = next(c for c in good.checks if c.name == "free_line_amplitudes")
    assert free.values["judged"] >= 3  # per-line derived bands, not a median
    wrong = _intermediate_bearings_stiffer(gb, 1.10)
    r = get_case("V3").run(gb, quick=True, prediction_gearbox=wrong)
    failed = {c.name for c in r.checks if not c.passed}
    assert any(n.startswith("peaks_explained") for n in failed), failed


def test_v4_passes_and_fails_with_a_wrong_speed_profile():
    """Default model: the sideband tracks (mode 1 +- mesh harmonics, each in the signal
    demodulated by its order) are checked frame by frame and pass; a prediction for a
    ramp starting at 50 % instead of 60 % misses the mesh and the Floquet tracks."""
    from validation.suite.cases.v4_speed_profile import ramp_profile

    gb = testbed()
    good = get_case("V4").run(gb, quick=True, sweeps=False)
    assert good.passed, [(c.name, c.values) for c in good.checks if not c.passed]
    c = next(c for c in good.checks if c.name == "floquet_tracks[stage1.deflection]")
    assert c.values["sidebands_checked"] >= 5
    assert any(" -5 f0" in x or " +5 f0" in x for x in c.values["lines"])
    wrong = ramp_profile(gb.operating.speed_rpm, quick=True, start_fraction=0.5)
    r = get_case("V4").run(gb, quick=True, prediction_profile=wrong, sweeps=False)
    failed = {c.name for c in r.checks if not c.passed}
    assert {"mesh_track[stage1]", "mesh_track[stage2]",
            "floquet_tracks[stage1.deflection]"} <= failed, failed
    sb = next(c for c in r.checks if c.name == "floquet_tracks[stage1.deflection]")
    assert sb.values["sidebands_checked"] >= 5  # the sideband tracks themselves miss


def test_v5_fails_with_too_few_harmonics():
    r = get_case("V5").run(quick=True, harmonics=1)
    assert not r.passed


def test_suite_records_a_failing_case_and_goes_on(tmp_path, monkeypatch):
    from validation.suite import run as suite

    def boom(case_id, gb, quick, out, say):
        if case_id == "V2":
            raise RuntimeError("deliberate failure")
        return get_case("V5").run(quick=True)

    monkeypatch.setattr(suite, "_runner", boom)
    res = suite.run_suite(testbed(), quick=True, out=tmp_path, cases=["V2", "V5"],
                          progress=False)
    assert not res.passed
    assert [c.case for c in res.cases] == ["V2", "V5"]
    assert res.cases[1].passed
    s = json.loads((tmp_path / "summary.json").read_text())
    bad = [c for c in s["checks"] if not c["passed"]]
    assert bad and "deliberate failure" in bad[0]["values"]["error"]


def test_suite_validates_the_healthy_model_of_a_faulted_description(tmp_path, monkeypatch):
    """[[faults]] are removed with a warning (V1-V4 raised on them: the symbolic Exudyn
    route and the mesh-period Floquet system refuse faults)."""
    from models.gears.faults import parse_faults
    from validation.suite import run as suite

    seen = []

    def record(case_id, gb, quick, out, say):
        seen.append(gb)
        return get_case("V5").run(quick=True)

    monkeypatch.setattr(suite, "_runner", record)
    gb = testbed()
    faulted = dataclasses.replace(gb, faults=parse_faults(
        [dict(gear="gear1", type="crack", tooth=0, depth=1e-3)], gb))
    assert faulted.faults
    with pytest.warns(UserWarning, match="crack on gear1.*not used"):
        suite.run_suite(faulted, quick=True, out=tmp_path, cases=["V1"], progress=False)
    assert seen and seen[0].faults == () and seen[0] == gb


def test_unknown_case_is_refused():
    with pytest.raises(ValueError, match="V99"):  # V1-V10 exist (V8 in three parts)
        get_case("V99")


def test_linear_variant_removes_backlash_and_mesh_damping_given_either_way():
    from models import gearbox_from_dict, gearbox_to_dict
    from models.gears.derived import mesh_damping
    from validation.suite.cases.v3_spectra import linear_variant

    d = gearbox_to_dict(testbed())
    del d["meshes"][0]["damping_ratio"]
    d["meshes"][0]["damping"] = 500.0  # absolute damping instead of a ratio
    for gb in (testbed(), gearbox_from_dict(d)):
        lin = linear_variant(gb)
        assert [mesh_damping(lin, i) for i in range(2)] == [0.0, 0.0]
        assert all(m.backlash == 0.0 for m in lin.meshes)


def test_v3_estimator_kernel_closed_forms():
    """The estimator band's kernel: a steady line half a bin off shows the Hann scalloping
    |sinc(1/2) / (1 - 1/4)| = 0.8488 (-1.42 dB), on its bin 1; a neighbour 3 bins away
    leaks the Hann sidelobe 0 (exactly on the grid) and 1/(pi d (d^2 - 1)) 3.5 bins away
    within 5 %; decay e^{-s t} over the record weights by sum w e^{-s t} / sum w."""
    import numpy as np

    from validation.suite.cases.v3_spectra import hann_bin_gain

    T = 0.4
    t = np.arange(8000) / 20000.0
    df = 1 / (t[-1] - t[0] + t[1])
    g = hann_bin_gain(t, [0.0, 0.0, 0.0], [0.0, 0.5 * df, 3.0 * df])
    assert g[0] == pytest.approx(1.0, abs=1e-3)
    assert g[1] == pytest.approx(np.sinc(0.5) / 0.75, rel=2e-3)
    assert g[2] < 1e-3
    d = 3.5
    assert hann_bin_gain(t, 0.0, d * df)[0] == pytest.approx(
        1 / (np.pi * d * (d ** 2 - 1)) * np.abs(np.sin(np.pi * d)), rel=0.05)
    w = np.hanning(t.size)
    assert hann_bin_gain(t, 5.0, 0.0)[0] == pytest.approx(
        np.sum(w * np.exp(-5.0 * t)) / w.sum(), rel=1e-12)
    assert T == pytest.approx(t[-1] + t[1])


def test_v3_decaying_line_kernel_and_modal_decay_closed_forms():
    """The free-line damping term: (1) the Hann bin gain of a line decaying over the record
    (e^{-sigma T} negligible) against the continuous closed form (1/T) (2 pi/T)^2 /
    (sigma (sigma^2 + (2 pi/T)^2)) -> (sigma T)^-3: a factor 2 in damping is ~18 dB;
    (2) modal decay rates of proportional damping C = a M + b K: (a + b omega_r^2) / 2."""
    import numpy as np

    from validation.suite.cases.v3_spectra import damping_db, hann_bin_gain, modal_decay_rates

    fs, T = 20000.0, 0.4
    t = np.arange(int(T * fs)) / fs
    Om = 2 * np.pi / T
    for s in (100.0, 200.0):
        closed = Om ** 2 / (T * s * (s ** 2 + Om ** 2))
        assert hann_bin_gain(t, s, 0.0)[0] == pytest.approx(closed, rel=2e-3)
    ratio = (100.0 * (100.0 ** 2 + Om ** 2)) / (200.0 * (200.0 ** 2 + Om ** 2))
    assert damping_db(t, 100.0, 30.0, 130.0, 0.0) == pytest.approx(
        20 * np.log10(ratio), abs=0.02)
    assert damping_db(t, 50.0, 7.0, 7.0, 0.3) == pytest.approx(0.0, abs=1e-12)
    M = np.diag([2.0, 1.0])
    K = np.array([[3e6, -1e6], [-1e6, 1e6]])
    a, b = 4.0, 2e-5
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    got = modal_decay_rates(M, a * M + b * K, K, 1e4)
    assert got == pytest.approx((a + b * w2) / 2, rel=1e-10)


def test_beam_model_keeps_shaft_torsional_damping():
    """V3's free-line cause, measured: with bearing and coupling damping removed, the AMM's
    most torsion-damped mode decays at sigma_A > 0 from the shafts' torsional damping; the
    beam model's MAC-paired mode must decay at the same rate: both put one dashpot per
    segment between the stations, so the rates differ by the mode shapes only (MAC 0.999:
    shape differences ~ sqrt(1 - MAC) = 3 %, first order in the rate; limit 10 %; measured
    12.33 vs 12.05 /s).  Exudyn's beam drops its section dampingMatrix, which lost this
    damping before (beam 0.0 /s)."""
    import numpy as np

    from validation.suite.cases.v3_spectra import linear_variant, model_modes, v3_sensors

    gb = linear_variant(testbed())
    gb = without_damping(gb)  # bearings and couplings: shaft torsion damps
    _a, _b, partner, _mac, (sA, sB) = model_modes(gb, v3_sensors(gb), 8, 3000.0)
    k = int(np.argmax(np.where(partner >= 0, sA, -np.inf)))
    assert sA[k] > 1.0  # the AMM's torsional damping acts
    assert sB[partner[k]] == pytest.approx(sA[k], rel=0.1), (k + 1, sA[k], sB[partner[k]])
