"""Identification: analytic eigenvalue sensitivities vs finite differences, exact recovery
from noise-free frequencies, the identifiability verdict, and the CLI's bad input."""

import json

import numpy as np
import pytest

from models import testbed
from validation.cli.main import main
from validation.measure.identify import (
    IdentifyError,
    Targets,
    apply,
    frequency_sensitivities,
    identify,
    make_parameters,
    model_frequencies,
)

SPECS = [("bearings.input-far.stiffness_y", 5e7, 2e8),
         ("bearings.intermediate-a.stiffness_z", 5e7, 2e8),
         ("bearings.output-a.stiffness_y", 5e7, 2e8),
         ("gears.gear2.mass", 2.0, 4.5)]


@pytest.fixture(scope="module")
def gb():
    return testbed()


def test_sensitivities_match_finite_differences(gb):
    # bearing stiffness (K linear in p), gear mass (M and K: -lambda dM term), diameter
    # (both, nonlinear): analytic eigen-derivative vs central differences of the frequencies
    specs = SPECS[:1] + SPECS[3:] + [("shafts.intermediate.diameter", 0.02, 0.04)]
    ps = make_parameters(gb, specs)
    f, S, _, _ = frequency_sensitivities(gb, ps)
    v0 = np.array([p.start for p in ps])
    gap = np.minimum(np.diff(f, prepend=0), np.diff(f, append=np.inf)) / f
    # distinct eigenvalues (a repeated one has no derivative of its own), above 100 Hz (the
    # finite-difference reference loses eps * (f_max / f)^2 / h to round-off below)
    ok = (gap > 0.01) & (f > 100.0)
    def central(j, h):
        vp, vm = v0.copy(), v0.copy()
        vp[j] *= np.exp(h)
        vm[j] *= np.exp(-h)
        return (model_frequencies(apply(gb, ps, vp))
                - model_frequencies(apply(gb, ps, vm))) / (2 * h)

    h = 2e-4
    for j in range(len(ps)):
        # Richardson-extrapolated central differences: O(h^4) (veering modes have a large
        # curvature: plain central differences at h = 1e-4 are off by 2e-6 at 1.7 kHz);
        # measured reference errors ~1e-8; the bound leaves a factor 10
        fd = (4 * central(j, h / 2) - central(j, h)) / 3
        err = np.abs(fd - S[:, j])[ok] / f[ok]
        assert err.max() < 2e-7, (ps[j].path, err.max(), f[ok][np.argmax(err)])
        assert np.abs(S[ok, j]).max() / f[ok].max() > 1e-4  # the check is not vacuous
    # negative control: the same derivative without the -lambda dM term is wrong by far
    # more than the tolerance for the gear mass (it moves M, not K)
    from validation.measure.identify import _build, _eig

    j, h = 1, 1e-4
    vp, vm = v0.copy(), v0.copy()
    vp[j] *= np.exp(h)
    vm[j] *= np.exp(-h)
    ap, am = _build(apply(gb, ps, vp)), _build(apply(gb, ps, vm))
    lam, phi, f0 = _eig(_build(apply(gb, ps, v0)))
    dK = np.einsum("ik,ij,jk->k", phi, (ap.K_mean - am.K_mean) / (2 * h), phi)
    wrong = dK / (8 * np.pi**2 * f0)
    assert np.max(np.abs(wrong - S[:, j])[ok] / f[ok]) > 1e-2


def test_exact_recovery_from_noise_free_frequencies(gb):
    ps = make_parameters(gb, SPECS)
    fac = np.array([0.8, 1.25, 1.3, 1.15])
    truth = apply(gb, ps, [p.start * f for p, f in zip(ps, fac, strict=True)])
    f_true = model_frequencies(truth)
    fm = f_true[2:14]  # 12 modes above the two lowest torsional ones
    res = identify(gb, ps, Targets(fm, tuple(f"m{k}" for k in range(fm.size))))
    assert res.success, res.message
    np.testing.assert_allclose(res.identified, [p.start * f for p, f in zip(ps, fac, strict=True)],
                               rtol=1e-6)
    assert res.residual_rms_rel < 1e-8
    assert all(res.identifiable)
    # negative control: the start model misses the targets by percent
    assert np.nanmax(np.abs(res.model_before_hz / fm - 1)) > 0.02
    # a model-form uncertainty adds in quadrature to the residual's (same fit)
    me = 5e-3
    res2 = identify(gb, ps, Targets(fm, tuple(f"m{k}" for k in range(fm.size))),
                    model_error=me)
    np.testing.assert_allclose(res2.identified, res.identified, rtol=1e-12)
    m, n = fm.size, len(ps)
    s_res = res2.residual_rms_rel * np.sqrt(m / (m - n))
    np.testing.assert_allclose(res2.uncertainty / res2.extra["uncertainty_statistical"],
                               np.hypot(s_res, me) / s_res, rtol=1e-9)


def test_identifiability_names_undetermined_parameter(gb):
    # the stage-1 mesh stiffness barely moves modes 3-6 (< 0.1 % per log unit): with 0.1 %
    # frequency scatter its uncertainty is > 100 %, the bearing's ~1 %
    ps = make_parameters(gb, SPECS[1:2] + [("meshes.stage1.stiffness.mean", 1e8, 2e9)])
    f = model_frequencies(gb)[2:6]
    f = f * (1 + 1e-3 * np.random.default_rng(0).standard_normal(f.size))
    res = identify(gb, ps, Targets(f, tuple("abcd")))
    assert res.undetermined == ("meshes.stage1.stiffness.mean",)
    assert res.extra["relative_uncertainty"][1] > 1.0 > 0.05 > res.extra["relative_uncertainty"][0]
    assert res.singular_values[-1] < 1e-3 * res.singular_values[0]
    assert not res.success
    assert res.identifiable.tolist() == [True, False]
    # as many targets as parameters: no residual, no uncertainty
    res2 = identify(gb, make_parameters(gb, SPECS[:2]),
                    Targets(model_frequencies(gb)[[8, 9]], ("a", "b")))
    assert np.all(np.isnan(res2.uncertainty))


def _csv(path, freqs):
    rows = "".join(f"m{i},{float(f)!r}\n" for i, f in enumerate(freqs))
    path.write_text("mode,frequency_hz\n" + rows)


def test_cli_identify_modes_csv(gb, tmp_path, capsys):
    ps = make_parameters(gb, SPECS[:2])
    truth = apply(gb, ps, [0.8e8, 1.25e8])
    _csv(tmp_path / "modes.csv", model_frequencies(truth)[2:12])
    out = tmp_path / "out"
    rc = main(["identify", "--param", "bearings.input-far.stiffness_y=5e7:2e8",
               "--param", "bearings.intermediate-a.stiffness_z=5e7:2e8",
               "--targets", str(tmp_path / "modes.csv"), "--out", str(out), "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert {"parameters", "targets", "residual_rms_hz", "singular_values", "success",
            "message"} <= set(d)
    assert set(d["parameters"][0]) >= {"path", "start", "identified", "uncertainty",
                                       "identifiable"}
    assert set(d["targets"][0]) >= {"measured_hz", "model_hz", "mode"}
    assert d["parameters"][0]["identified"] == pytest.approx(0.8e8, rel=1e-6)
    for name in ("report.md", "report.html", "identify.json", "updated.toml", "identify.png"):
        assert (out / name).is_file()
    from models import load_gearbox

    upd = load_gearbox(out / "updated.toml")
    assert upd.bearings[1].stiffness_y == pytest.approx(0.8e8, rel=1e-6)


@pytest.mark.parametrize("args, text", [
    (["--param", "bearings.nonesuch.stiffness_y=5e7:2e8"], "bearings.nonesuch"),
    (["--param", "bearings.input-far.stiffness_y=2e8:5e7"], "LOWER < UPPER"),
    (["--param", "bearings.input-far.stiffness_y=2e8:5e8"], "contain the current value"),
    (["--param", "bearings.input-far.stiffness_y=2e8"], "PATH=LOWER:UPPER"),
    (["--param", "bearings.input-far.stiffness_y=5e7:2e8", "--param",
      "bearings.input-far.stiffness_z=5e7:2e8", "--param", "gears.gear2.mass=1:5",
      "--param", "gears.gear1.mass=0.1:5"], "3 target frequencies for 4 parameters"),
    (["--param", "gears.gear2.mass=1:5", "--model-error", "-0.01"], "--model-error"),
])
def test_cli_identify_bad_input(tmp_path, capsys, args, text):
    _csv(tmp_path / "modes.csv", [400.0, 600.0, 900.0])
    out = tmp_path / "out"
    rc = main(["identify", *args, "--targets", str(tmp_path / "modes.csv"), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert text in err and err.count("\n") == 1, err
    assert not out.exists()


def test_cli_identify_bad_targets(tmp_path, capsys):
    (tmp_path / "modes.csv").write_text("frequency_hz,gear9.y\n400,1\n")
    rc = main(["identify", "--param", "gears.gear2.mass=1:5", "--targets",
               str(tmp_path / "modes.csv"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and "gear9.y" in err and not (tmp_path / "out").exists()
    with pytest.raises(IdentifyError, match="expected at least as many targets"):
        identify(testbed(), make_parameters(testbed(), SPECS), Targets(np.array([500.0]),
                                                                         ("a",)))


def test_paper_testbed_matches_the_paper_within_one_percent():
    from models.testbed import paper_testbed
    from validation.measure.identify import frequency_shift

    g = paper_testbed()
    f = model_frequencies(g)
    d, _ = frequency_shift(g, f, "damped")
    fd = f + d
    paper = np.array([464.6, 937.2, 2401.6, 2939.7])
    near = np.array([fd[np.argmin(np.abs(fd - p))] for p in paper])
    assert np.all(np.abs(near / paper - 1) < 0.01), near
    # negative control: the default testbed does not (its nearest modes are 2-12 % off)
    f0 = model_frequencies(testbed())
    d0, _ = frequency_shift(testbed(), f0, "damped")
    near0 = np.array([(f0 + d0)[np.argmin(np.abs(f0 + d0 - p))] for p in paper])
    assert np.max(np.abs(near0 / paper - 1)) > 0.02


def test_mode_shapes_pair_by_mac(gb, tmp_path):
    from validation.measure.identify import _build, _eig, model_shapes
    from validation.measure.targets import read_targets_csv

    ps = make_parameters(gb, SPECS)
    fac = [0.8, 1.25, 1.3, 1.15]
    truth = apply(gb, ps, [p.start * f for p, f in zip(ps, fac, strict=True)])
    amm = _build(truth)
    _, phi, f = _eig(amm)
    sensors = ["input-far.force_y", "intermediate-a.force_z", "output-a.force_y",
               "gear2.angular_velocity", "gear1.y", "gear1.z"]
    sh = model_shapes(amm, phi, f, sensors)
    rows = ["frequency_hz,mode," + ",".join(sensors)]
    for k in range(2, 12):
        rows.append(f"{float(f[k])!r},m{k + 1}," + ",".join(f"{float(v)!r}" for v in sh[k]))
    (tmp_path / "modes.csv").write_text("\n".join(rows) + "\n")
    tg = read_targets_csv(tmp_path / "modes.csv", gb)
    assert tg.shapes.shape == (10, 6) and not tg.magnitude
    res = identify(gb, ps, tg)
    np.testing.assert_allclose(res.identified, [p.start * f for p, f in zip(ps, fac,
                                                                            strict=True)],
                               rtol=1e-6)
    assert np.all(res.mac > 0.99)
