"""Envelope peaks explained by the predicted bearing lines (validation.measure.bearing_compare)
on signals the tests make: impulse trains at the SKF 6205's characteristic frequencies
ringing a 3 kHz resonance in noise, each with a negative control; and the compare command on
a file of the Case Western Reserve layout."""

import json
import math

import numpy as np
import pytest
from scipy.io import savemat

from models.bearings.frequencies import bearing_frequencies
from models.testbed import testbed_toml
from validation.cli.main import main
from validation.measure.bearing_compare import (
    bearing_envelope_lines,
    compliance_lines,
    explain_envelope,
    mesh_modulation_lines,
    parse_bearing_fault,
)

FS = 12000.0
SHAFT_HZ = 1797.0 / 60  # the CWRU motor at 0 hp
SKF6205 = (9, 7.94, 39.04, 0.0)  # balls, ball and pitch diameters (mm), contact angle


def impulses(rate_hz, duration=2.0, noise=0.5, seed=0, am=0.0, mod_hz=SHAFT_HZ,
             resonance_hz=3000.0, zeta=0.05):
    """Impacts at ``rate_hz`` ringing ``exp(-zeta w t) sin(w_d t)``, amplitude
    ``1 + am cos(2 pi mod_hz t_k)``, in Gaussian noise of ``noise`` times their RMS; impact
    times exact (not rounded to samples)."""
    rng = np.random.default_rng(seed)
    n = int(duration * FS)
    x = np.zeros(n)
    wn = 2 * np.pi * resonance_hz
    wd = wn * math.sqrt(1 - zeta ** 2)
    length = int(8 / (zeta * wn) * FS)
    tk = rng.uniform(0, 1 / rate_hz)
    while tk < duration:
        i0 = int(math.ceil(tk * FS))
        tt = np.arange(i0, min(i0 + length, n)) / FS - tk
        x[i0:i0 + tt.size] += ((1 + am * math.cos(2 * np.pi * mod_hz * tk))
                               * np.exp(-zeta * wn * tt) * np.sin(wd * tt))
        tk += 1 / rate_hz
    return x + noise * np.std(x) * rng.standard_normal(n)


@pytest.fixture(scope="module")
def bf():
    return bearing_frequencies(*SKF6205, shaft_hz=SHAFT_HZ)


@pytest.fixture(scope="module")
def lines(bf):
    return bearing_envelope_lines(bf, "drive-end", 5, "input")


def test_outer_race_train_explained_and_off_frequency_control_fails(bf, lines):
    res = explain_envelope(impulses(bf.bpfo), FS, lines, declared=[("drive-end", "outer")])
    assert res.success, res.message
    bpfo = [p for p in res.peaks if p["family"] == "bpfo"]
    assert [p["harmonic"] for p in bpfo] == [1, 2, 3, 4, 5]
    # each harmonic within the estimator's resolution (0.5 Hz bins, a peak bin off by at
    # most half a bin) of k BPFO, the closed form
    for p in bpfo:
        assert abs(p["frequency_hz"] - p["harmonic"] * bf.bpfo) <= res.resolution_hz
    assert res.chance < 0.01 and not res.missing
    # negative control: the same train at 1.1 BPFO is not a BPFO defect: its peaks are
    # unexplained and the declared fault's line is missing
    bad = explain_envelope(impulses(1.1 * bf.bpfo), FS, lines,
                           declared=[("drive-end", "outer")])
    assert not bad.success
    assert not bad.checks["peaks_explained"][0] and not bad.checks["declared_faults_seen"][0]
    # (with the sidebands, a quarter of the range is within a line's tolerance: three of
    # the five harmonics fall on one by chance, 118.0 Hz on 2 BSF - 2 FTF = 117.3 Hz, and
    # the chance figure says so)
    assert sum(p["status"] == "unexplained" for p in bad.peaks) >= 2
    assert not bad.checks["better_than_chance"][0] and bad.chance > 0.05
    assert not any(p["family"] == "bpfo" for p in bad.peaks)
    assert bad.missing[0]["family"] == "bpfo"


def test_inner_race_train_with_shaft_sidebands(bf, lines):
    x = impulses(bf.bpfi, am=0.6)  # the load zone modulates the impacts at f_r
    res = explain_envelope(x, FS, lines, declared=[("drive-end", "inner")])
    assert res.success, res.message
    origins = {p["origin"] for p in res.peaks}
    assert "drive-end BPFI x1" in origins
    assert "drive-end BPFI x1 - f_r" in origins and "drive-end BPFI x1 + f_r" in origins
    # control: declared as an outer-race fault, the BPFO line is missing
    wrong = explain_envelope(x, FS, lines, declared=[("drive-end", "outer")])
    assert not wrong.success and wrong.missing[0]["family"] == "bpfo"


def test_noise_only_has_no_significant_peak_at_the_false_alarm_rate(lines):
    # 20 white-noise records at 1 % false alarm: a record with a peak has probability
    # <= 0.01, two of 20 about 0.016; a floor taken over the bins at 0 Hz too (the bug
    # this guards against) flagged half of such records
    flagged = 0
    for seed in range(20):
        res = explain_envelope(np.random.default_rng(100 + seed).standard_normal(int(2 * FS)),
                               FS, lines)
        flagged += bool(res.peaks)
        if not res.peaks:
            assert res.success  # nothing declared, nothing to explain
    assert flagged <= 1
    # control: a declared fault on a healthy record fails (its line is missing)
    res = explain_envelope(np.random.default_rng(7).standard_normal(int(2 * FS)), FS, lines,
                           declared=[("drive-end", "outer")])
    assert not res.success and res.missing


def test_bad_input_one_line(lines):
    for text in ("drive-end", "drive-end:race", ":outer"):
        with pytest.raises(ValueError, match="BEARING:LOCATION") as exc:
            parse_bearing_fault(text)
        assert "\n" not in str(exc.value)
    assert parse_bearing_fault("de:rolling_element") == ("de", "element")
    with pytest.raises(ValueError, match="rel_tol"):
        explain_envelope(np.zeros(4096), FS, lines, rel_tol=2.0)
    with pytest.raises(ValueError, match="lines = "):
        explain_envelope(np.zeros(4096), FS, [])


def _cwru_case(tmp_path, rate_hz, rpm=1797.0):
    toml = testbed_toml()
    j = toml.index("[[bearings]]", toml.index('name = "input-motor-side"'))
    rolling = ("[bearings.rolling]\ntype = \"ball\"\nelements = 9\nelement_diameter = 0.00794"
               "\npitch_diameter = 0.03904\n\n")
    (tmp_path / "rig.toml").write_text(toml[:j] + rolling + toml[j:])
    (tmp_path / "12k").mkdir()
    x = impulses(rate_hz)
    savemat(tmp_path / "12k" / "130.mat", {"X130_DE_time": x[:, None],
                                            "X130_FE_time": 0.3 * x[:, None],
                                            "X130RPM": np.array([[rpm]])})
    (tmp_path / "m.toml").write_text(
        "[measurement]\n[[channels]]\nfile = \"12k/130.mat\"\nformat = \"cwru\"\n"
        "column = \"DE\"\nsensor = \"input-motor-side.housing_acceleration_y\"\nunit = \"g\"\n")
    return [str(tmp_path / "m.toml"), "--config", str(tmp_path / "rig.toml")]


def test_compare_command_on_a_cwru_file(tmp_path, bf, capsys):
    args = _cwru_case(tmp_path, bf.bpfo)
    out = tmp_path / "out"
    rc = main(["compare", *args, "--bearing-fault", "input-motor-side:outer", "--out",
               str(out), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0 and data["success"], data["message"]
    assert data["speed_rpm"] == 1797.0 and "RPM variables" in data["message"]
    env = data["details"]["envelope"]["DE"]
    assert [p["origin"] for p in env["peaks"]][:2] == ["input-motor-side BPFO x1",
                                                      "input-motor-side BPFO x2"]
    assert sorted(p.name for p in out.iterdir()) == ["DE.envelope.png", "compare.json",
                                                     "report.html", "report.md"]
    # control: the file declared with an inner-race fault fails (BPFI missing), exit 1
    rc = main(["compare", *args, "--bearing-fault", "input-motor-side:inner", "--out", ""])
    assert rc == 1 and "BPFI" in capsys.readouterr().out


def test_compare_command_bad_input(tmp_path, bf, capsys):
    args = _cwru_case(tmp_path, bf.bpfo)
    out = tmp_path / "out"
    for extra, word in ((["--bearing-fault", "input-far:outer"], "--bearing-fault"),
                        (["--bearing-fault", "input-motor-side"], "BEARING:LOCATION")):
        rc = main(["compare", *args, *extra, "--out", str(out)])
        err = capsys.readouterr().err.strip()
        assert rc == 2 and word in err and "\n" not in err and not out.exists(), err
    m = str(tmp_path / "m.toml")
    rc = main(["compare", m, "--analysis", "envelope", "--out", str(out)])  # the testbed
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "rolling-element bearing" in err and not out.exists()


def test_mesh_modulated_train_explained_by_its_folded_sidebands(bf, lines):
    """A BPFO train whose impacts are amplitude-modulated at a mesh frequency above the
    range searched (958.4 Hz, the testbed's stage 1 at 1797 rpm) shows the sidebands folded
    by the impact rate, |k BPFO +- f_m| (9 BPFO - f_m = 7.9 Hz, ...): the mesh-modulation
    lines explain them at the closed-form frequencies; controls: without them they are
    unexplained, and a modulation at 1.03 f_m (not the mesh) is not explained by them.
    (The squared envelope of ``1 + m cos`` has ``2 f_m`` too: the mesh's second harmonic.)"""
    f_m = 32 * SHAFT_HZ
    top = 5.5 * bf.bpfo
    mod = mesh_modulation_lines(lines, {"stage1": f_m}, top, mesh_harmonics=2)
    x = impulses(bf.bpfo, am=0.5, mod_hz=f_m)
    res = explain_envelope(x, FS, lines + mod, declared=[("drive-end", "outer")])
    assert res.success, res.message
    side = [p for p in res.peaks if "mesh stage1" in p["origin"]]
    assert sum("mesh stage1 x1" in p["origin"] for p in side) >= 6
    for p in side:  # within a bin of |k BPFO +- m f_m| (0.5 Hz bins)
        k, m = p["harmonic"], 1 if "mesh stage1 x1" in p["origin"] else 2
        assert min(abs(p["frequency_hz"] - abs(k * bf.bpfo + s * m * f_m))
                   for s in (-1, 1)) <= res.resolution_hz
    assert res.chance < 1e-3
    plain = explain_envelope(x, FS, lines, declared=[("drive-end", "outer")])
    assert not plain.checks["peaks_explained"][0]
    off = explain_envelope(impulses(bf.bpfo, am=0.5, mod_hz=1.03 * f_m), FS, lines + mod,
                           declared=[("drive-end", "outer")])
    assert not off.checks["peaks_explained"][0]
    # the sidebands join only when the carriers' lines leave a peak unexplained
    clean = explain_envelope(impulses(bf.bpfo), FS, lines + mod,
                             declared=[("drive-end", "outer")])
    assert clean.success and len(clean.lines) == len(lines)


def test_inner_race_train_modulated_by_the_varying_compliance(bf, lines):
    """A BPFI train whose impacts are modulated at BPFO (the element set's load sharing,
    at an inner-race impact Z times the spall's phase: BPFO = Z f_r - BPFI) shows
    |k BPFI +- BPFO|, which compliance_lines explains at the closed-form frequencies;
    control: without those lines the peaks are unexplained; the same lines do not explain
    a modulation at 1.05 BPFO."""
    top = 5.5 * bf.bpfo
    extra = compliance_lines(lines, {"drive-end": bf.bpfo}, {"drive-end": SHAFT_HZ}, top)
    x = impulses(bf.bpfi, am=0.3, mod_hz=bf.bpfo)
    res = explain_envelope(x, FS, lines + extra, declared=[("drive-end", "inner")])
    assert res.success, res.message
    side = [p for p in res.peaks if "(BPFO)" in p["origin"]]
    assert len(side) >= 4
    for p in side:
        assert min(abs(p["frequency_hz"] - abs(p["harmonic"] * bf.bpfi + s * bf.bpfo))
                   for s in (-1, 1)) <= res.resolution_hz
    assert res.chance <= 0.01  # measured 1.3e-3 (coverage with the BPFO sidebands)
    plain = explain_envelope(x, FS, lines, declared=[("drive-end", "inner")])
    assert not plain.checks["peaks_explained"][0]
    off = explain_envelope(impulses(bf.bpfi, am=0.3, mod_hz=1.05 * bf.bpfo), FS,
                           lines + extra, declared=[("drive-end", "inner")])
    assert not off.checks["peaks_explained"][0]
