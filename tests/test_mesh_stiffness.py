"""Mesh stiffness models vs numerical quadrature and their defining properties.

Fourier convention (models.gears.mesh_stiffness): k(p) = sum_j c_j exp(2 pi i j p), p in mesh
cycles, so c_j = int_0^1 k(p) exp(-2 pi i j p) dp.  The reference coefficients here come
from scipy.integrate.quad with break points at every discontinuity / kink.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from models import gearbox_from_dict, gearbox_to_dict
from models.description.gearbox import MeshStiffness
from models.gears.derived import mesh_mean_stiffness, mesh_stiffness_model
from models.gears.mesh_stiffness import (
    ConstantStiffness,
    RectangularStiffness,
    SinusoidalStiffness,
    TabulatedStiffness,
    make_stiffness,
)
from models.testbed import testbed as tb


def _quad_coeff(fun, j, points, scale=4e8):
    """c_j = int_{-1/2}^{1/2} fun(p) e^{-2 pi i j p} dp by adaptive quadrature."""
    kw = dict(points=sorted(points), limit=400, epsabs=1e-13 * scale, epsrel=1e-12)
    re = quad(lambda p: float(fun(p)) * math.cos(2 * math.pi * j * p), -0.5, 0.5, **kw)[0]
    im = quad(lambda p: -float(fun(p)) * math.sin(2 * math.pi * j * p), -0.5, 0.5, **kw)[0]
    return re + 1j * im


@pytest.mark.parametrize("eps", [1.3, 1.6, 2.04, 2.5, 2.9])
def test_rectangular_levels_from_contact_ratio(eps):
    kp = 3.0e8  # per-pair stiffness
    model = RectangularStiffness.from_contact_ratio(kp * eps, eps)
    n = math.floor(eps)
    assert model.low == pytest.approx(n * kp, rel=1e-14)
    assert model.high == pytest.approx((n + 1) * kp, rel=1e-14)
    # fraction of the cycle with n + 1 pairs in contact: eps - n
    p = (np.arange(200000) + 0.5) / 200000
    frac_high = np.mean(model.value(p) == model.high)
    assert frac_high == pytest.approx(eps - n, abs=1e-5)
    # mean = per-pair stiffness * contact ratio
    assert model.mean == pytest.approx(kp * eps, rel=1e-14)
    assert float(np.mean(model.value(p))) == pytest.approx(kp * eps, rel=1e-5)


@pytest.mark.parametrize("eps", [1.3, 1.6, 2.04, 2.5])
def test_rectangular_fourier_vs_quadrature(eps):
    model = RectangularStiffness.from_contact_ratio(4.0e8, eps)
    d = eps - math.floor(eps)
    pts = [-d / 2, d / 2]
    c = model.coefficients(12)
    assert c.shape == (13,)
    scale = model.high - model.low
    for j in range(13):
        ref = _quad_coeff(model.value, j, pts)
        assert abs(c[j] - ref) < 1e-9 * max(scale, abs(ref)), (j, c[j], ref)
    # the closed form for 1 < eps < 2: (k_d - k_s) sin(j pi (eps - 1)) / (j pi)
    if eps < 2:
        j = np.arange(1, 13)
        assert np.allclose(c[1:].real, scale * np.sin(j * np.pi * (eps - 1)) / (j * np.pi),
                           rtol=1e-13, atol=0)


def test_rectangular_value_reconstructs_from_coefficients():
    # Fourier partial sum converges to the wave away from the jumps
    model = RectangularStiffness.from_contact_ratio(4.0e8, 1.6)
    c = model.coefficients(4000)
    p = np.array([0.0, 0.1, 0.45, 0.6, 0.9])
    j = np.arange(1, c.size)
    k = c[0].real + 2 * np.real(np.exp(2j * np.pi * np.outer(p, j)) @ c[1:])
    assert np.allclose(k, model.value(p), rtol=2e-3)


def test_rectangular_switch_phases_are_the_jumps():
    model = RectangularStiffness(low=2e8, high=3e8, duty=0.3)
    down, up = model.switch_phases()
    assert (down, up) == pytest.approx((0.15, 0.85))
    assert model.value(down - 1e-9) == 3e8 and model.value(down + 1e-9) == 2e8
    assert model.value(up - 1e-9) == 2e8 and model.value(up + 1e-9) == 3e8
    # periodic in the phase
    assert model.value(0.1 + 7) == model.value(0.1)


def test_sinusoidal():
    model = SinusoidalStiffness(mean=4e8, variation=0.15)
    assert model.value(0.0) == pytest.approx(4e8 * 1.15)
    assert model.value(0.5) == pytest.approx(4e8 * 0.85)
    assert model.value(0.25) == pytest.approx(4e8)
    c = model.coefficients(5)
    for j in range(6):
        assert c[j] == pytest.approx(_quad_coeff(model.value, j, []), abs=1e-6 * 4e8)
    assert c[1] == pytest.approx(0.5 * 0.15 * 4e8)


def test_constant():
    model = ConstantStiffness(3e8)
    assert np.all(model.value(np.linspace(0, 3, 7)) == 3e8)
    c = model.coefficients(3)
    assert c[0] == 3e8 and np.all(c[1:] == 0)


SAMPLES = (3.0e8, 3.4e8, 4.1e8, 4.4e8, 3.9e8, 3.2e8, 2.9e8)


def test_tabulated_interpolates_samples_exactly():
    model = TabulatedStiffness(SAMPLES)
    n = len(SAMPLES)
    p = np.arange(n) / n
    assert np.array_equal(model.value(p), np.array(SAMPLES))
    assert np.allclose(model.value(p + 3.0), SAMPLES, rtol=1e-12, atol=0)  # periodic
    # midway between samples: the average of the neighbours (linear), incl. wrap-around
    mid = (np.arange(n) + 0.5) / n
    expect = 0.5 * (np.array(SAMPLES) + np.roll(SAMPLES, -1))
    assert np.allclose(model.value(mid), expect, rtol=1e-14)
    assert model.mean == pytest.approx(np.mean(SAMPLES))


def test_tabulated_fourier_vs_quadrature_of_interpolant():
    model = TabulatedStiffness(SAMPLES)
    n = len(SAMPLES)
    c = model.coefficients(20)  # beyond the number of samples: the interpolant's, not aliased

    def fun(p):
        return model.value(p % 1.0)

    # kinks at the sample phases, expressed in [-1/2, 1/2)
    pts = [((i / n + 0.5) % 1.0) - 0.5 for i in range(n)]
    for j in range(21):
        ref = _quad_coeff(fun, j, pts)
        assert abs(c[j] - ref) < 1e-9 * 4e8, (j, c[j], ref)


def test_make_stiffness_from_description():
    eps = 2.04
    rect = make_stiffness(MeshStiffness(model="rectangular"), 4e8, eps)
    assert rect.mean == pytest.approx(4e8)
    assert rect.duty == pytest.approx(0.04)
    given = make_stiffness(MeshStiffness(model="rectangular", low=2e8, high=3e8), 0.0, 1.7)
    assert (given.low, given.high, given.duty) == (2e8, 3e8, pytest.approx(0.7))
    sin = make_stiffness(MeshStiffness(model="sinusoidal", variation=0.2), 4e8, eps)
    assert sin.value(0.0) == pytest.approx(4.8e8)
    with pytest.raises(ValueError, match="stiffness.model"):
        make_stiffness(MeshStiffness(model="parabolic"), 4e8, eps)


def test_testbed_stiffness_model_and_variants():
    gb = tb()
    m = mesh_stiffness_model(gb, 0)
    k = mesh_mean_stiffness(gb, 0)
    assert m.value(0.0) == pytest.approx(1.15 * k)
    d = gearbox_to_dict(gb)
    d["meshes"][0]["stiffness"] = {"model": "rectangular", "mean": 5e8}
    g2 = gearbox_from_dict(d)
    r = mesh_stiffness_model(g2, 0)
    # testbed stage 1 (32/80 teeth, m = 2 mm, 15.5 deg, standard addendum): the contact
    # ratio from the involute roll angles, eps = [z1 (tan a_a1 - tan a) + z2 (tan a_a2 -
    # tan a)] / (2 pi) with cos a_a = r_b / r_a, computed here by hand (~2.04): two or
    # three pairs in contact, per-pair stiffness mean / eps
    import math

    a = math.radians(15.5)
    z1, z2, mod = 32, 80, 0.002
    aa1 = math.acos((z1 * mod / 2 * math.cos(a)) / (z1 * mod / 2 + mod))
    aa2 = math.acos((z2 * mod / 2 * math.cos(a)) / (z2 * mod / 2 + mod))
    eps = (z1 * (math.tan(aa1) - math.tan(a)) + z2 * (math.tan(aa2) - math.tan(a))) / (2 * math.pi)
    assert 2.0 < eps < 2.1
    assert r.low == pytest.approx(2 * 5e8 / eps, rel=1e-12)
    assert r.high == pytest.approx(3 * 5e8 / eps, rel=1e-12)
    d["meshes"][0]["stiffness"] = {"model": "tabulated", "samples": list(SAMPLES)}
    g3 = gearbox_from_dict(d)
    assert mesh_mean_stiffness(g3, 0) == pytest.approx(np.mean(SAMPLES))


def test_scalar_function_equals_the_vector_value():
    from models.gears.mesh_stiffness import (
        ConstantStiffness,
        RectangularStiffness,
        SinusoidalStiffness,
        TabulatedStiffness,
        scalar_function,
    )

    p = np.linspace(-2.0, 3.0, 1001)
    for m in (ConstantStiffness(3e8), SinusoidalStiffness(3e8, 0.2),
              RectangularStiffness.from_contact_ratio(3e8, 1.6),
              TabulatedStiffness((1e8, 3e8, 2e8))):
        k = scalar_function(m)
        assert np.allclose([k(x) for x in p], m.value(p), rtol=1e-14, atol=0)
