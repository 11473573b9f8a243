"""Modal reduction of periodic systems (floquet.reduction) against the unreduced solve."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from floquet import PeriodicSystem, monodromy
from floquet.errors import ShapeError
from floquet.reduction import reduce_modal
from models import testbed
from validation.amm.model import build_amm


@pytest.fixture(scope="module")
def paper_size():
    """The 24-DOF testbed (motor speed prescribed) and its unreduced multipliers."""
    amm = build_amm(testbed(), 3, "modes", fix_motor=True)
    system = amm.to_periodic_system()
    return system, monodromy(system, rtol=1e-12)


def _multiplier_error(reduced, ref, fmax_hz):
    """Largest |mu_reduced - mu_full| over the reduced exponents below fmax (matched)."""
    res = monodromy(reduced, rtol=1e-12)
    mu, ex = np.asarray(res.multipliers), np.asarray(res.exponents)
    sel = np.abs(ex.imag) < 2 * np.pi * fmax_hz
    cost = np.abs(mu[sel][:, None] - np.asarray(ref.multipliers)[None, :])
    r, c = linear_sum_assignment(cost)
    return float(np.abs(mu[sel][r] - np.asarray(ref.multipliers)[c]).max())


def test_static_correction_completes_the_basis_exactly(paper_size):
    """The two dropped modes above 4 kHz (the mesh modes) are spanned by the two static
    correction vectors of the two mesh vectors: the reduction is then exact."""
    system, ref = paper_size
    red = reduce_modal(system, 4000.0)
    assert red.n_static == 2 and red.basis.shape[1] == system.n  # 21 modes + 2 vectors
    assert _multiplier_error(red.system, ref, 1000.0) < 1e-10


def test_static_correction_reduces_the_truncation_error(paper_size):
    system, ref = paper_size
    for fc in (2000.0, 3000.0):
        plain = _multiplier_error(reduce_modal(system, fc, static_correction=False).system,
                                  ref, 1000.0)
        corrected = _multiplier_error(reduce_modal(system, fc).system, ref, 1000.0)
        # without the correction the mesh stiffness acts on the wrong static shape:
        # a first-order error (1e-3 in the multipliers of the modes below 1 kHz)
        assert plain > 5e-4
        assert corrected < plain / 2


def test_kept_modes_are_the_mean_system_modes(paper_size):
    system, _ = paper_size
    red = reduce_modal(system, 2000.0)
    K0 = np.real(system.K_harmonics[0])
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(system.M, K0)).real)
    f = np.sqrt(lam) / (2 * np.pi)
    np.testing.assert_allclose(red.frequencies_hz, f[f < 2000.0], rtol=1e-10)
    # x = T q: the reduced mass is the identity on the modes (mass-normalised)
    Mr = red.basis.T @ system.M @ red.basis
    np.testing.assert_allclose(Mr, np.eye(Mr.shape[0]), atol=1e-10)


def test_free_drive_train_stays_exactly_free():
    amm = build_amm(testbed(), 3, "modes")  # free motor: one rigid rotation
    system = amm.to_periodic_system()
    red = reduce_modal(system, 3000.0)
    assert red.frequencies_hz[0] == 0.0
    res = monodromy(red.system, rtol=1e-11)
    assert res.rigid_body == 1 and res.success, res.message
    full = monodromy(system, rtol=1e-11)
    assert full.rigid_body == 1
    assert res.stable and full.stable


def test_piecewise_system_is_reduced_piece_by_piece():
    rng = np.random.default_rng(0)
    n = 6
    A = rng.standard_normal((n, n))
    K = A @ A.T + n * np.eye(n)
    w = rng.standard_normal(n)
    pieces = [K + 0.3 * np.outer(w, w), K - 0.3 * np.outer(w, w)]
    system = PeriodicSystem.piecewise(np.eye(n), 0.01 * np.eye(n), pieces, [0.4, 0.6])
    red = reduce_modal(system, 1e6)  # everything kept: identical multipliers
    a = np.sort_complex(monodromy(system).multipliers)
    b = np.sort_complex(monodromy(red.system).multipliers)
    np.testing.assert_allclose(a, b, atol=1e-11)


def test_bad_cutoff_is_refused():
    system = PeriodicSystem.from_harmonics(np.eye(1), np.zeros((1, 1)),
                                           {0: np.array([[4.0]])}, 1.0)
    with pytest.raises(ShapeError, match="cutoff_hz"):
        reduce_modal(system, -1.0)
    with pytest.raises(ShapeError, match="below the lowest"):
        reduce_modal(system, 0.01)
