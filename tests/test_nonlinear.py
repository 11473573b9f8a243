"""floquet.nonlinear: harmonic balance, shooting, stability, continuation.

References: the Duffing amplitude equation (closed form of the one-harmonic balance), finite
differences of the residual, shooting by event-located time integration (independent of the
AFT), brute-force sweeps of V7 (scipy odeint on a separately written right-hand side).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from floquet.nonlinear import (
    BacklashLaw,
    HarmonicBalance,
    NonlinearSystem,
    continuation,
    cubic_law,
    harmonic_balance,
    hill_multipliers,
    orbit_multipliers,
    shooting,
)

ZETA, GAMMA, FORCE = 0.01, 0.5, 0.01


def duffing(gamma=GAMMA):
    return NonlinearSystem([[1.0]], [[2 * ZETA]], [[1.0]], [[1.0]], [cubic_law(gamma)],
                           forcing=lambda tau: FORCE * np.cos(tau)[:, None])


def amplitude_equation_omegas(a, gamma=GAMMA):
    """Both frequencies of the one-harmonic Duffing amplitude equation
    ((w^2 - 1 - 3/4 g a^2)^2 + (2 z w)^2) a^2 = F^2 at amplitude a (nan where none)."""
    b = 1 + 0.75 * gamma * a**2
    disc = (b - 2 * ZETA**2) ** 2 - b**2 + FORCE**2 / a**2
    with np.errstate(invalid="ignore"):
        r = np.sqrt(np.where(disc >= 0, disc, np.nan))
        return np.sqrt(b - 2 * ZETA**2 - r), np.sqrt(b - 2 * ZETA**2 + r)


def analytic_folds(gamma=GAMMA):
    """Folds of the amplitude equation: local extrema of w(a) on either root (the roots'
    meeting point, the peak, is not a fold)."""
    from scipy.optimize import minimize_scalar

    a = np.linspace(1e-3, 2.0, 20001)
    folds = []
    for root in (0, 1):
        w = amplitude_equation_omegas(a, gamma)[root]
        d = np.diff(w)
        for j in np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:])):
            if not np.all(np.isfinite(w[j:j + 3])):
                continue
            sgn = 1 if d[j] < 0 else -1
            r = minimize_scalar(lambda x, s=sgn, k=root: s * amplitude_equation_omegas(x, gamma)[k],
                                bounds=(a[j], a[j + 2]), method="bounded",
                                options={"xatol": 1e-13})
            folds.append(float(amplitude_equation_omegas(r.x, gamma)[root]))
    return sorted(folds)


def test_duffing_one_harmonic_is_the_amplitude_equation():
    br = continuation(duffing(), 0.7, 1.4, harmonics=1, harmonic_tol=np.inf, max_step=0.3,
                      stability=False)
    assert br.success, br.message
    a = np.array([s.first_harmonic_amplitude[0] for s in br.solutions])
    w = br.parameter
    res = ((w**2 - 1 - 0.75 * GAMMA * a**2) ** 2 + (2 * ZETA * w) ** 2) * a**2 / FORCE**2 - 1
    assert np.max(np.abs(res)) < 1e-8  # the same equation: round-off and Newton tolerance
    folds = sorted(b.parameter for b in br.folds)
    ref = analytic_folds()
    assert len(folds) == 2 and len(ref) == 2
    # fold location: cubic Hermite interpolation between continuation points
    assert np.max(np.abs(np.array(folds) - ref) / np.array(ref)) < 1e-5
    # negative control: the softening amplitude equation does not fit
    res_neg = ((w**2 - 1 + 0.75 * GAMMA * a**2) ** 2 + (2 * ZETA * w) ** 2) * a**2 / FORCE**2 - 1
    assert np.max(np.abs(res_neg)) > 0.1


def test_duffing_converged_frc_near_amplitude_equation_and_stability():
    br = continuation(duffing(), 0.7, 1.4, harmonics=7, harmonic_tol=1e-6, max_step=0.3)
    assert br.success, br.message
    a = np.array([s.first_harmonic_amplitude[0] for s in br.solutions])
    w = br.parameter
    lo, hi = amplitude_equation_omegas(a)
    err = np.minimum(np.abs(lo - w), np.abs(hi - w)) / w
    # small forcing (3/4 g a^2 <= 0.1 here): the third harmonic shifts the curve by
    # O((g a^2)^2 / 32) ~ 1e-4 of the frequency
    assert np.nanmax(err) < 5e-4
    # stability from the multipliers: unstable exactly on the middle branch between the folds
    f1, f2 = sorted(b.parameter for b in br.folds)
    i1, i2 = sorted(b.index for b in br.folds)
    middle = np.zeros(len(w), bool)
    middle[i1 + 1:i2 + 1] = True
    near = (np.abs(w - f1) < 2e-3) | (np.abs(w - f2) < 2e-3)
    assert np.all(br.stable[~middle & ~near])
    assert not np.any(br.stable[middle & ~near])


def gear_pair(c=0.1, eps=0.2, load=0.1, smoothing=0.0):
    law = BacklashLaw(lambda tau: 1 + eps * np.cos(tau), damping=c, half_backlash=1.0,
                      stiffness_ratio=0.0, smoothing=smoothing, mean=1.0)
    return NonlinearSystem([[1.0]], [[0.0]], [[0.0]], [[1.0]], [law], forcing=np.array([load]))


@pytest.mark.parametrize("system", ["smoothed_backlash", "duffing"])
def test_hbm_jacobian_against_finite_differences(system):
    sysm = gear_pair(smoothing=0.05) if system == "smoothed_backlash" else duffing()
    hb = HarmonicBalance(sysm, 6)
    rng = np.random.default_rng(1)
    U = hb.initial_guess(0.95) + 0.2 * rng.standard_normal(13)
    J = hb.jacobian(U, 0.95)
    h = 1e-6
    Jf = np.array([(hb.residual(U + h * e, 0.95) - hb.residual(U - h * e, 0.95)) / (2 * h)
                   for e in np.eye(13)]).T
    assert np.max(np.abs(J - Jf)) < 1e-7 * max(1.0, np.abs(J).max())


def test_orbit_with_contact_loss_hbm_shooting_monodromy_hill():
    sysm = gear_pair()
    sol = harmonic_balance(sysm, 1.0, "auto", harmonic_tol=1e-5)
    assert sol.success and sol.contact_loss_fraction()[0] > 0.1
    sh = shooting(sysm, 1.0, sol)
    assert sh.success and sh.n_switches == 2
    y_hbm = np.array([sol.x([0.0])[0][0], sol.v([0.0])[0][0]])
    # HBM truncation (indicator 1e-5) against the exact orbit of the event-located shooting
    assert np.max(np.abs(y_hbm - sh.y0)) < 2e-5 * np.abs(sh.y0).max() + 1e-6
    mu_sh = np.sort_complex(sh.multipliers)
    mu_m = np.sort_complex(orbit_multipliers(sysm, sol))
    assert np.max(np.abs(mu_m - mu_sh)) < 2e-4
    mu_h, res = hill_multipliers(sysm, sol)
    assert np.max(np.abs(np.sort_complex(mu_h) - mu_sh)) < 5e-3
    # the damping jump at the contact switches matters at this level: without its saltation
    # (a law with the same force but no velocity jump declared) the shooting multipliers move
    law0 = sysm.laws[0]

    class NoJump(BacklashLaw):
        def velocity_jump(self, p):
            return 0.0

    nj = NoJump(law0.stiffness, law0.damping, law0.half_backlash, law0.stiffness_ratio,
                mean=1.0)
    sh0 = shooting(sysm.with_laws([nj]), 1.0, sol)
    assert np.max(np.abs(np.sort_complex(sh0.multipliers) - mu_sh)) > 10 * 2e-4


def test_harmonic_count_too_small_is_flagged():
    sol = harmonic_balance(gear_pair(), 1.0, 2, harmonic_tol=1e-4)
    assert not sol.success and "too small" in sol.message
    br = continuation(gear_pair(), 0.7, 1.0, harmonics=2, harmonic_tol=1e-4, stability=False)
    assert not br.success and "too small" in br.message
    assert not np.all(br.truncation_ok)


def test_continuation_failure_reported_not_a_gap():
    br = continuation(gear_pair(), 0.6, 1.4, harmonics=8, max_iter=1, min_step=0.005,
                      step=0.05, stability=False)
    assert not br.success
    assert "stopped at omega" in br.message
    assert br.parameter.max() < 1.4


def test_bad_ranges():
    with pytest.raises(ValueError, match="through zero"):
        continuation(gear_pair(), -0.5, 1.0)
    with pytest.raises(ValueError, match="harmonics"):
        HarmonicBalance(gear_pair(), 0)
    with pytest.raises(ValueError, match="stiffness_ratio"):
        BacklashLaw(1.0, stiffness_ratio=1.5)


def test_cli_bad_speeds(capsys):
    from validation.cli.main import main

    assert main(["nonlinear", "--speeds=-300:3000:10"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--speeds" in err[0] and "zero" in err[0]
    assert main(["nonlinear", "--speeds", "300:3000:10", "--harmonics", "4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--harmonics = 4" in err[0]


@pytest.mark.slow
def test_cli_nonlinear_json_and_figure(tmp_path, capsys):
    from validation.cli.main import main

    out = tmp_path / "nl"
    code = main(["nonlinear", "--speeds", "1760:1840:6", "--harmonics", "20", "--json",
                 "--out", str(out)])
    d = json.loads(capsys.readouterr().out)
    assert code == 0, d["message"]
    assert d["success"] and d["branches"][0]["period_multiple"] == 1
    b = d["branches"][0]
    for key in ("speed_rpm", "dte_rms", "contact_loss_fraction", "stable"):
        assert key in b
    assert set(b["dte_rms"]) == {"stage1", "stage2"}
    assert min(b["speed_rpm"]) <= 1760 and max(b["speed_rpm"]) >= 1840
    assert all(x < 1e-3 for x in d["reduction_check"][0:1][0].values() if isinstance(x, float)
               and x < 1)
    assert (out / "nonlinear.png").stat().st_size > 10000
    assert json.loads((out / "nonlinear.json").read_text())["success"]


def test_load_continuation_scale_invariance_of_the_dead_zone():
    # with lambda = 0 the in-contact deflection u - u_c is homogeneous in the load: orbits
    # with contact loss scale with it (contact-loss fraction constant) until the back flank
    # is reached at u = -u_c; the continuation over the force scale must show exactly that
    br = continuation(gear_pair(), 1.0, 3.0, parameter="force_scale", omega=1.0, harmonics=12,
                      harmonic_tol=1e-3, stability=False)
    assert br.success, br.message
    ratio = br.rms[:, 0] / br.parameter
    assert np.ptp(ratio) / ratio.mean() < 1e-6
    clf = np.array([s.contact_loss_fraction()[0] for s in br.solutions])
    assert clf.min() > 0.1 and np.ptp(clf) < 2e-3
    # negative control: a dead zone that does not start at the contact point (lambda > 0)
    # breaks the homogeneity
    law = BacklashLaw(lambda tau: 1 + 0.2 * np.cos(tau), damping=0.1, half_backlash=1.0,
                      stiffness_ratio=0.3, mean=1.0)
    sysl = gear_pair().with_laws([law])
    br2 = continuation(sysl, 1.0, 3.0, parameter="force_scale", omega=1.0, harmonics=12,
                       harmonic_tol=1e-3, stability=False)
    ratio2 = br2.rms[:, 0] / br2.parameter
    assert np.ptp(ratio2) / ratio2.mean() > 1e-3


def two_dof_mesh(load=0.05):
    """Two inertias on a backlash mesh with time-varying stiffness, one grounded by a
    spring, proportional structural damping: contact loss near the mesh resonance."""
    law = BacklashLaw(lambda tau: 1 + 0.3 * np.cos(tau), damping=0.05, half_backlash=1.0,
                      stiffness_ratio=0.1, mean=1.0)
    M = np.diag([1.0, 2.0])
    K = np.array([[0.5, 0.0], [0.0, 0.0]])
    return NonlinearSystem(M, 0.01 * M + 0.02 * K, K, [[1.0, -1.0]], [law],
                           forcing=np.array([0.0, -load]))


def test_modal_receptances_and_analytic_omega_derivative():
    # the receptances from the first-order modal form against direct solves of D_k (the
    # same equations assembled two ways: round-off), and the analytic dR/domega against
    # central differences of the residual (truncation error of the difference ~1e-8)
    sysm = two_dof_mesh()
    sol = harmonic_balance(sysm, 0.8, 16, harmonic_tol=np.inf)
    assert sol.success and sol.contact_loss_fraction()[0] > 0.05
    hb = HarmonicBalance(sysm, 16)
    hd = HarmonicBalance(sysm, 16)
    assert hb._modal is not None
    hd._modal = None
    U = sol.coefficients.reshape(-1) * 1.01  # off the orbit: R != 0
    for w in (0.5, 0.8, 1.3):
        (R1, J1, W1), (R2, J2, W2) = hb.evaluate(U, w), hd.evaluate(U, w)
        assert np.max(np.abs(R1 - R2)) < 1e-11 * np.abs(U).max()
        assert np.max(np.abs(J1 - J2)) < 1e-11 * np.abs(J2).max()
        assert np.max(np.abs(W1 - W2)) < 1e-10 * np.abs(W2).max()
        Wfd = hb.d_omega(U, w)
        assert np.max(np.abs(W1 - Wfd)) < 1e-6 * np.abs(W1).max()
        assert abs(hb.truncation_error(U, w) / hd.truncation_error(U, w) - 1) < 1e-9
    # the check can fail: the term of the nonlinear force's rate dependence (the mesh
    # damping through u' = nu dU/dtheta), omitted, would miss the differences by far more
    g, a, b, beff, du = hb._force_terms(U, 0.8)
    term = hb._apply_H(hb.receptance(0.8)[0], hb.F @ (beff * du) / 0.8).reshape(-1)
    assert np.max(np.abs(term)) > 1e3 * 1e-6 * np.abs(hb.evaluate(U, 0.8)[2]).max()


def test_period_doubling_switch_reports_failure_where_there_is_none():
    # a "period doubling" claimed on the Duffing curve far below resonance (all multipliers
    # well inside the unit circle): no 2T orbit branches off there, the switch says so
    from floquet.nonlinear import Bifurcation, subharmonic_fraction, switch_period_doubling

    br = continuation(duffing(), 0.5, 0.6, harmonics=5, max_step=0.3)
    assert br.success and np.all(br.stable)
    fake = Bifurcation("period_doubling", float(br.parameter[1]), 1, complex(-1.0), "test")
    b2 = switch_period_doubling(duffing(), br, fake, 0.6, stability=False)
    assert not b2.success and len(b2) == 0 and "failed" in b2.message
    assert subharmonic_fraction(br.solutions[0]) == 0.0


def test_crossing_multiplier_is_the_one_that_crossed():
    # multipliers of two neighbouring orbits of the gearbox at 10 N m near 14000 rpm: a
    # complex pair returns inside the unit circle while a real multiplier < -1 stays
    # outside; the bifurcation between them is a Neimark-Sacker one, not a period doubling
    from floquet.nonlinear import classify
    from floquet.nonlinear.continuation import _crossing_multiplier

    m0 = np.array([-1.6382, 0.0586 + 1.0275j, 0.0586 - 1.0275j, 0.2037 + 0.9762j,
                   0.2037 - 0.9762j])
    m1 = np.array([-1.255, 0.1987 + 0.9773j, 0.1987 - 0.9773j, 0.9859 - 0.147j])
    assert classify(_crossing_multiplier(m0, m1)) == "neimark_sacker"
    assert classify(m0[0]) == "period_doubling"  # what the largest modulus would have said
    assert _crossing_multiplier(np.array([-0.99, 0.5]), np.array([-1.01, 0.5])) == -1.01
    assert _crossing_multiplier(np.array([0.9, 0.5]), np.array([0.95, 0.5])) is None
