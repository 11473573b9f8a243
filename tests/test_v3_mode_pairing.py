"""V3 pairs the AMM's modes with the beam model's like with like.

The beam model's shafts stretch axially; the AMM's do not, so the beam has modes (a shaft
extension at 2853.8 Hz on the testbed) the AMM cannot have.  Pairing ascending lists by
index shifts every pair above such a mode by one.  V3 leaves out modes whose kinetic
energy is mostly axial and pairs the rest one to one by shape
(:func:`validation.suite.cases.mode_pairing.pair_modes`).  Negative control of each check:
index pairing.
"""

import numpy as np
import pytest

from validation.suite.cases.mode_pairing import axial_fractions, pair_modes


def _constructed(rng, n=12, insert=7):
    """AMM-like frequencies, a beam list with each 0.1 % higher and an axial mode inserted
    between modes ``insert - 1`` and ``insert``, orthonormal signatures (the axial mode's
    close to the shape of AMM mode ``n - 1``, as the testbed's 2854 Hz mode is to 4772 Hz
    over the common outputs: MAC 0.977)."""
    fa = np.cumsum(rng.uniform(80.0, 300.0, n))
    fb_true = fa * 1.001
    f_axial = 0.5 * (fa[insert - 1] + fa[insert]) * 1.001
    fb = np.insert(fb_true, insert, f_axial)
    q = np.linalg.qr(rng.standard_normal((40, n + 1)))[0]
    sa = q[:, :n]
    sb = np.insert(sa, insert, 0.99 * q[:, n - 1] + 0.14 * q[:, n], axis=1)
    sb /= np.linalg.norm(sb, axis=0)
    mac = np.abs(sa.T @ sb) ** 2
    axial = np.zeros(n + 1)
    axial[insert] = 1.0
    return fa, fb, fb_true, mac, axial


def test_an_inserted_axial_mode_is_left_out_and_the_rest_paired_by_shape():
    """Every AMM mode gets its own beam mode (the true difference 0.1 %, to round-off) and
    the axial mode none; control: index pairing puts the axial mode against the AMM mode
    above it and every later pair one mode off (differences > 1 %, ten times the true)."""
    rng = np.random.default_rng(3)
    fa, fb, fb_true, mac, axial = _constructed(rng)
    partner, fb_paired = pair_modes(fa, fb, mac, axial)
    assert 7 not in partner
    assert np.all(partner >= 0)
    np.testing.assert_allclose(fb_paired, fb_true, rtol=1e-14)
    assert np.max(np.abs(fb_paired / fa - 1)) == pytest.approx(1e-3, rel=1e-9)
    # control: by index
    m = min(fa.size, fb.size)
    by_index = np.abs(fb[:m] / fa[:m] - 1)
    assert by_index[:7].max() == pytest.approx(1e-3, rel=1e-9)
    assert by_index[7:].min() > 0.01


def test_without_the_axial_fractions_the_shape_alone_keeps_the_true_partner():
    """The axial mode resembles AMM mode 12 (MAC 0.98) but is 37 % from it in frequency
    (window 10 %) and less alike than its true partner (MAC 1): shapes alone keep every
    true pair; a pair below the MAC limit is refused (NaN, not a wrong partner)."""
    rng = np.random.default_rng(5)
    fa, fb, fb_true, mac, _ = _constructed(rng)
    np.testing.assert_allclose(pair_modes(fa, fb, mac)[1], fb_true, rtol=1e-14)
    weak = mac.copy()
    weak[2, 2] = 0.5  # mode 3's shape no longer matches its partner
    partner, fbp = pair_modes(fa, fb, weak, mac_min=0.8)
    assert partner[2] == -1 and np.isnan(fbp[2])


def test_axial_fractions_closed_form():
    """Two-mass bending chain plus an uncoupled axial mass on its spring: the axial mode's
    kinetic energy is all axial (fraction 1), the bending modes' none (0), exactly.
    Control: the mask on a bending coordinate gives the axial mode 0."""
    M = np.diag([2.0, 1.0, 3.0])
    K = np.array([[3e6, -1e6, 0.0], [-1e6, 1e6, 0.0], [0.0, 0.0, 5e6]])
    f_axial = np.sqrt(5e6 / 3.0) / (2 * np.pi)
    lam = np.linalg.eigvals(np.linalg.solve(M[:2, :2], K[:2, :2]))
    f = np.sort(np.concatenate([np.sqrt(lam.real), [np.sqrt(5e6 / 3.0)]])) / (2 * np.pi)
    k_ax = int(np.argmin(np.abs(f - f_axial)))
    e = axial_fractions(K, M, np.array([False, False, True]), 1e4)
    assert e[k_ax] == pytest.approx(1.0, abs=1e-12)
    assert np.delete(e, k_ax) == pytest.approx(0.0, abs=1e-12)
    wrong = axial_fractions(K, M, np.array([True, False, False]), 1e4)
    assert wrong[k_ax] == pytest.approx(0.0, abs=1e-12)


def test_v3_testbed_pairing_and_model_difference():
    """On the testbed (Timoshenko pinned, 32-element beam, V3 quick band 3 kHz): the beam's
    axial mode at 2853.8 Hz is left out, every AMM mode up to 6 kHz gets a partner of MAC
    >= 0.96, and the in-band model difference is within the two models' own errors (beam
    at 32 elements <= 0.19 % off its converged value, AMM within 0.13 % of it, module doc):
    0.32 %.  Controls: index pairing of the same lists exceeds it (0.55 %); the former
    argmax pairing gave AMM modes 32/33 (5175/5226 Hz) the beam's 2698/2700 Hz modes
    (not one to one)."""
    pytest.importorskip("exudyn")
    from models.testbed import testbed
    from validation.suite.cases import v3_spectra as v3

    lin = v3.linear_variant(v3.pinned_theory(testbed(), "timoshenko"))
    A, B, partner, mac, _ = v3.model_modes(lin, v3.v3_sensors(lin), 32, 6000.0)
    assert np.any(np.abs(B[0][B[4] > 0.5] - 2853.8) < 1.0), B[0][B[4] > 0.5]
    assert np.all(partner >= 0) and np.unique(partner).size == partner.size
    assert mac.min() >= 0.96
    inband = A[0] < 3000.0
    paired = np.abs(B[0][partner[inband]] / A[0][inband] - 1)
    assert paired.max() <= 0.0032, paired.max()
    m = min(A[0].size, B[0].size)
    by_index = np.abs(B[0][:m] / A[0][:m] - 1)[inband[:m]]
    assert by_index.max() > 0.0032, by_index.max()
