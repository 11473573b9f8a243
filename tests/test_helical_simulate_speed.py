"""The reduced sliced mesh laws of the AMM time integration (validation.amm.mesh_laws): the
values of the generic sliced law, and the same records as with the generic evaluation."""

from __future__ import annotations

import numpy as np

from models import load_gearbox
from models.gears.helical import SlicedStiffness, slice_factor
from models.gears.mesh_stiffness import (
    RectangularStiffness,
    SinusoidalStiffness,
    TabulatedStiffness,
)
from validation.amm.drive import described_amm
from validation.amm.mesh_laws import law_function, reference_evaluation
from validation.amm.simulate import simulate
from validation.bench.helical import HELICAL_EXAMPLE, spur_twin

P = np.random.default_rng(1).uniform(-3.0, 5.0, 2000)  # mesh phases, cycles


def _law(model):
    f = law_function(model)
    return np.array([f(float(p)) for p in P])


def test_sliced_sinusoid_is_the_dirichlet_factor_times_the_spur_ripple():
    # closed form: (1/n) sum_k cos(2 pi (p - s_k)) = D_n cos(2 pi p), D_n the Dirichlet
    # kernel of the equally spaced offsets (models.gears.helical.slice_factor)
    mean, var, eps = 4.0e8, 0.15, 1.0887
    k = _law(SlicedStiffness(SinusoidalStiffness(mean, var), eps, 32))
    d = float(slice_factor(np.array([1.0]), eps, 32)[0])
    exact = mean * (1 + var * d * np.cos(2 * np.pi * P))
    assert np.max(np.abs(k - exact)) / mean < 1e-14
    # negative control: the unsliced ripple (factor 1) is off by (1 - D) var
    spur = mean * (1 + var * np.cos(2 * np.pi * P))
    assert np.max(np.abs(k - spur)) / mean > 0.1


def test_staircase_and_piecewise_linear_equal_the_generic_sliced_law():
    rect = RectangularStiffness.from_contact_ratio(4.0e8, 1.6)
    tab = TabulatedStiffness(tuple(4.0e8 * (1 + 0.1 * np.random.default_rng(2).random(64))))
    for base, limit in ((rect, 0.0), (tab, 1e-14)):  # a lookup: exact; interpolation: round-off
        for eps in (0.5, 1.0887, 2.0):
            m = SlicedStiffness(base, eps, 32)
            assert np.max(np.abs(_law(m) - m.value(P))) <= limit * 4.0e8
            # negative control: the base law alone is another function
            assert np.max(np.abs(np.asarray(base.value(P)) - m.value(P))) > 1e-3 * 4.0e8


def test_simulate_records_equal_the_generic_evaluation():
    amm = described_amm(load_gearbox(HELICAL_EXAMPLE))
    r_new = simulate(amm, 0.004, dt_out=5e-5)
    with reference_evaluation():
        r_old = simulate(amm, 0.004, dt_out=5e-5)
    scale = np.max(np.abs(r_old.x - r_old.x[0]))
    # the laws agree to round-off; the records to the integrator's tolerance (rtol 1e-7 of
    # the state, here measured from the moving part x - x(0), 1e3 times the round-off)
    diff = np.max(np.abs(r_new.x - r_old.x)) / scale
    assert diff < 1e-6, diff
    # negative control: the spur twin's record (same DOFs) differs by O(1)
    r_spur = simulate(described_amm(spur_twin(load_gearbox(HELICAL_EXAMPLE))), 0.004,
                      dt_out=5e-5)
    assert np.max(np.abs(r_spur.x - r_old.x)) / scale > 1e-2
