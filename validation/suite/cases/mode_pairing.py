"""Pairing the natural modes of two models of one gearbox like with like.

Two models of the same drive train need not have the same modes: the Exudyn beam model's
shafts stretch axially (a shaft-extension mode, at 2854 Hz on the testbed), the AMM's do
not.  Pairing ascending frequency lists by index then shifts every pair above such a mode
by one and the "model difference" it reports is that shift, not physics.  Here the modes
one model cannot have are left out (by their kinetic energy in the axial coordinates) and
the others are paired one to one by shape (MAC over outputs both models have), within a
frequency window that only breaks the ambiguity of a low-dimensional signature.
"""

from __future__ import annotations

import numpy as np

#: Fraction of a mode's kinetic energy in the axial coordinates above which it is an axial
#: (shaft-extension) mode: a model without axial DOFs cannot have it.
AXIAL_ENERGY_MIN = 0.5
#: Largest relative frequency difference |f_b / f_a - 1| a shape pair may have.
FREQUENCY_WINDOW = 0.1


def axial_fractions(K: np.ndarray, M: np.ndarray, axial: np.ndarray,
                           fmax: float) -> np.ndarray:
    """Fraction of each undamped mode's kinetic energy in the axial coordinates.

    Parameters
    ----------
    K, M : ndarray (n, n)
        Stiffness (N/m, N m/rad) and mass (kg, kg m^2) matrices.
    axial : ndarray (n,) bool
        The axial (shaft-direction translation) coordinates.
    fmax : float
        Modes from 1 Hz to ``fmax`` (Hz) are kept, ascending, as in V3's mode lists.

    Returns
    -------
    ndarray (m,)
        ``phi_a^T M_aa phi_a / phi^T M phi`` per mode (0: no axial motion, 1: purely axial).
    """
    import scipy.linalg

    lam, phi = scipy.linalg.eigh(0.5 * (K + K.T), M)
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)
    phi = phi[:, (f > 1.0) & (f < fmax)]
    ax = np.where(np.asarray(axial, bool)[:, None], phi, 0.0)
    total = np.einsum("im,ij,jm->m", phi, M, phi)
    return np.einsum("im,ij,jm->m", ax, M, ax) / np.maximum(total, 1e-300)


def pair_modes(fa, fb, mac, axial=None, mac_min: float = 0.8,
               window: float = FREQUENCY_WINDOW):
    """Pair modes of model A with modes of model B one to one by shape.

    Modes of B whose ``axial`` kinetic-energy fraction exceeds :data:`AXIAL_ENERGY_MIN`
    (axial modes: A, without axial DOFs, cannot have them) are left out;
    among the rest the pairing maximises the summed MAC (``linear_sum_assignment``) over
    pairs within ``window`` in frequency; pairs below ``mac_min`` are dropped.

    Parameters
    ----------
    fa : ndarray (m_a,)
        Natural frequencies of A (Hz).
    fb : ndarray (m_b,)
        Natural frequencies of B (Hz).
    mac : ndarray (m_a, m_b)
        Modal assurance criterion of every pair, over outputs both models have.
    axial : ndarray (m_b,), optional
        Each B mode's kinetic-energy fraction in the axial coordinates
        (:func:`axial_fractions`); None: no mode left out.
    mac_min : float
        Smallest MAC of an accepted pair.
    window : float
        Largest ``|fb / fa - 1|`` of a pair.

    Returns
    -------
    partner : ndarray (m_a,) int
        Index into ``fb`` of each A mode's partner, -1 without one.
    fb_paired : ndarray (m_a,)
        The partner's frequency (Hz), NaN without one.
    """
    from scipy.optimize import linear_sum_assignment

    fa, fb = np.asarray(fa, float), np.asarray(fb, float)
    mac = np.asarray(mac, float).reshape(fa.size, fb.size)
    ok = np.abs(fb[None, :] / fa[:, None] - 1) <= window
    if axial is not None:
        ok &= ~(np.asarray(axial, float) > AXIAL_ENERGY_MIN)[None, :]
    score = np.where(ok, mac, 0.0)
    partner = np.full(fa.size, -1, int)
    if score.size:
        rows, cols = linear_sum_assignment(score, maximize=True)
        good = ok[rows, cols] & (mac[rows, cols] >= mac_min)
        partner[rows[good]] = cols[good]
    fb_paired = np.where(partner >= 0, fb[np.maximum(partner, 0)] if fb.size else np.nan,
                         np.nan)
    return partner, fb_paired


def pairing_summary(fb, axial, partner, mac, inband) -> dict:
    """What a pairing left out, for a check's values: the B modes excluded as axial (Hz,
    ``axial`` (m_b,) energy fractions above :data:`AXIAL_ENERGY_MIN`), the A modes in band
    (``inband`` (m_a,) bool) without a partner (1-based) and the smallest MAC of the
    in-band pairs (``mac`` (m_a,), the pairs' MAC)."""
    fb, partner, inband = np.asarray(fb, float), np.asarray(partner), np.asarray(inband, bool)
    return {"beam_axial_modes_left_out_hz": np.round(fb[np.asarray(axial) > AXIAL_ENERGY_MIN],
                                                     2).tolist(),
            "unpaired_amm_modes_in_band": (np.flatnonzero(inband & (partner < 0)) + 1).tolist(),
            "min_mac_in_band": float(np.min(np.asarray(mac)[inband & (partner >= 0)],
                                            initial=1.0))}
