"""Mesh stiffness series of the AMM model: truncation error against closed forms, and the
exact piecewise route for rectangular stiffness against an independent matrix-exponential
product."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from floquet import monodromy
from models import testbed, with_value
from models.gears.mesh_stiffness import RectangularStiffness, TabulatedStiffness
from validation.amm.model import MAX_STIFFNESS_HARMONICS, StiffnessTruncationWarning, build_amm


def _rectangular_testbed(**kw):
    gb = testbed()
    for i in range(2):
        gb = with_value(gb, f"meshes[{i}].stiffness.model", "rectangular")
    return build_amm(gb, **kw)


def test_sinusoidal_series_is_exact_with_the_mesh_harmonics_only():
    amm = build_amm(testbed(), 3, "modes")
    assert amm.harmonics_for(1e-14) == int(amm.harmonics.max())  # 5: stage 1 is harmonic 5
    assert np.all(amm.stiffness_truncation(5) == 0.0)
    assert amm.stiffness_truncation(4)[0] > 0.0  # stage 1's cos term dropped
    # the series with the chosen count reproduces K(t) to round-off
    Kh = amm.K_harmonics()
    w = 2 * np.pi * amm.fundamental_hz
    for t in np.linspace(0.0, amm.period, 5):
        Kt = sum(Kj * np.exp(1j * j * w * t) for j, Kj in Kh.items()).real
        assert np.abs(Kt - amm.K(t)).max() < 1e-12 * np.abs(amm.K(t)).max()


def test_rectangular_truncation_error_matches_parseval_closed_form():
    amm = _rectangular_testbed(modes_per_plane=3, basis="modes")
    for i, (model, h) in enumerate(zip(amm.mesh_models, amm.harmonics, strict=True)):
        assert isinstance(model, RectangularStiffness)
        lo, hi, d = model.low, model.high, model.duty
        for m in (1, 4, 40):
            # variance of a two-level wave: (hi - lo)^2 d (1 - d) = 2 sum_{j>=1} |c_j|^2
            j = np.arange(1, m + 1)
            kept = 2 * np.sum(((hi - lo) * np.sin(j * np.pi * d) / (j * np.pi)) ** 2)
            exact = math.sqrt((hi - lo) ** 2 * d * (1 - d) - kept) / model.mean
            got = amm.stiffness_truncation(m * int(h))[i]
            # the code's value is an upper bound: explicit sum to 2^15 terms, then A / J
            assert exact <= got * (1 + 1e-9)
            assert got <= exact * (1 + 2e-3)


def test_tabulated_truncation_error_against_the_interpolant_sampled_densely():
    rng = np.random.default_rng(3)
    model = TabulatedStiffness(tuple(3e8 * (1 + 0.2 * rng.standard_normal(16))))
    from validation.amm.model import _series_tail

    p = (np.arange(1 << 16) + 0.5) / (1 << 16)
    for m in (3, 10, 30):
        c = model.coefficients(m)
        series = c[0].real + 2 * sum((c[j] * np.exp(2j * np.pi * j * p)).real
                                     for j in range(1, m + 1))
        rms = math.sqrt(np.mean((model.value(p) - series) ** 2)) / model.mean
        # midpoint rule on a piecewise-linear minus smooth function: ~1e-8 relative
        assert _series_tail(model, m) == pytest.approx(rms, rel=1e-4)


def test_requested_accuracy_sets_the_number_of_harmonics_and_warns_when_capped():
    amm = _rectangular_testbed(modes_per_plane=3, basis="modes")
    n = amm.harmonics_for(0.05)
    assert np.all(amm.stiffness_truncation(n) <= 0.05)
    assert np.any(amm.stiffness_truncation(n - 5) > 0.05)  # the fewest that do
    # a kinked (tabulated) stiffness cannot reach 1e-10 within the cap: said, not hidden
    gb = testbed()
    samples = [3e8 * (1 + 0.1 * math.cos(2 * math.pi * k / 8)) for k in range(8)]
    for i in range(2):
        gb = with_value(gb, f"meshes[{i}].stiffness", {"model": "tabulated",
                                                       "samples": samples})
    tab = build_amm(gb, 3, "modes")
    with pytest.warns(StiffnessTruncationWarning, match="truncation error"):
        system = tab.to_periodic_system(tol=1e-10)
    n = max(system.K_harmonics)
    assert n <= MAX_STIFFNESS_HARMONICS
    assert 1e-10 < tab.stiffness_truncation(n).max() < 1e-3
    with warnings.catch_warnings():
        warnings.simplefilter("error", StiffnessTruncationWarning)
        tab.to_periodic_system(tol=1e-3)  # reachable: no warning


def _expm_monodromy(M, C, K_of_t, cuts):
    """Product of exp(A_i d_i) over the pieces between ``cuts`` (K sampled at midpoints)."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    Phi = np.eye(2 * n)
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        K = K_of_t(0.5 * (a + b))
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
        Phi = scipy.linalg.expm(A * (b - a)) @ Phi
    return Phi


def test_rectangular_testbed_multipliers_equal_an_exact_expm_product():
    """Default system of a rectangular-stiffness testbed: exact pieces (no truncation);
    its multipliers against a product of matrix exponentials whose switch times are
    worked out here from the contact ratios (level high for |frac(f_m t)| < (eps - n)/2)."""
    amm = _rectangular_testbed(fix_motor=True)
    system = amm.to_periodic_system()
    assert system.is_piecewise
    T = amm.period
    cuts = {0.0, T}
    for model, fm in zip(amm.mesh_models, amm.mesh_frequencies_hz, strict=True):
        d = model.duty
        for k in range(int(round(fm * T))):
            cuts.update({(k + d / 2) / fm, (k + 1 - d / 2) / fm})
    cuts = np.array(sorted(c for c in cuts if 0.0 <= c <= T))
    ref = np.linalg.eigvals(_expm_monodromy(amm.M, amm.C, amm.K, cuts))
    res = monodromy(system, rigid_body="keep")
    assert res.success, res.message
    mu = np.asarray(res.multipliers)
    assert mu.shape == ref.shape
    cost = np.abs(mu[:, None] - ref[None, :])
    r, c = linear_sum_assignment(cost)
    assert np.abs(mu[r] - ref[c]).max() < 1e-10
    # negative control: the same product with the switches of a wrong contact ratio
    # (duty + 0.02) differs far beyond that
    wrong = set()
    for model, fm in zip(amm.mesh_models, amm.mesh_frequencies_hz, strict=True):
        d = model.duty + 0.02
        for k in range(int(round(fm * T))):
            wrong.update({(k + d / 2) / fm, (k + 1 - d / 2) / fm})
    wrong = np.array(sorted({0.0, T} | {c for c in wrong if 0.0 <= c <= T}))

    def K_wrong(t):
        ph = amm.phases(t)
        k = [np.where(np.abs(np.mod(p + 0.5, 1.0) - 0.5) < (m.duty + 0.02) / 2, m.high, m.low)
             for p, m in zip(ph, amm.mesh_models, strict=True)]
        return amm.K_from_mesh(k)

    bad = np.linalg.eigvals(_expm_monodromy(amm.M, amm.C, K_wrong, wrong))
    cost = np.abs(mu[:, None] - bad[None, :])
    r, c = linear_sum_assignment(cost)
    assert np.abs(mu[r] - bad[c]).max() > 1e-6


def test_singular_statics_are_reported_not_solved_silently():
    """Without load both meshes (lambda = 0) sit inside their dead zone: the stiffness is
    singular (the gear train turns freely within the backlash), the static state is not
    unique, and static_state says so instead of returning a least-squares answer quietly.
    With a load the active-set iteration closes the gaps (u = u_c + F / k): no warning."""
    import warnings as _w

    from validation.amm.simulate import static_state

    amm = build_amm(testbed(), 3, "modes")
    with pytest.warns(RuntimeWarning, match="not unique"):
        x = static_state(amm, [0.0, 0.0], load=np.zeros(amm.n))
    assert np.allclose(x, 0.0)
    with _w.catch_warnings():
        _w.simplefilter("error", RuntimeWarning)
        u = amm.W @ static_state(amm, [0.0, 0.0])
    assert np.all(u > amm.backlash_half)
