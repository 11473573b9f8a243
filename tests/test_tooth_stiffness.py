"""Potential-energy mesh stiffness (models.gears.tooth_stiffness) vs closed forms and identities.

References independent of the PEM assembly: the Timoshenko cantilever (bending + shear with
shear coefficient 5/6) and the polynomial integrals of a constant-section beam; the Hertz
line-contact compliance 4 (1 - nu^2) / (pi E L); the identity "mean mesh stiffness =
integral of one pair's stiffness over its engagement (cycles)" (each pair engages once per
cycle); the mirror symmetry of a pair of equal gears; the steps at the contact-ratio points.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from models.gears.derived import mesh_mean_stiffness
from models.gears.iso6336 import mesh_stiffness_iso
from models.gears.tooth_stiffness import (
    _gl,
    beam_compliances,
    hertz_compliance,
    mesh_pem,
    potential_energy_model,
    tooth_compliance,
)
from models.testbed import testbed

E, NU = 2.1e11, 0.3
G = E / (2 * (1 + NU))


@pytest.mark.parametrize("alpha_deg", [0.0, 12.0, 30.0])
def test_constant_section_beam_closed_form(alpha_deg):
    """Rectangular beam tooth of half thickness h, face width L, load at height d."""
    h, L, d = 1.6e-3, 0.02, 4.0e-3
    a = math.radians(alpha_deg)
    x, w = _gl(np.array([0.0]), np.array([d]))
    kb, ks, ka = beam_compliances(x, w, np.full_like(x, h), np.array([d]), np.array([h]),
                                  np.array([a]), E, G, L)
    A, inertia = 2 * h * L, (2 * h) ** 3 * L / 12
    c, s = math.cos(a), math.sin(a)
    bend = (c**2 * d**3 / 3 - c * s * h * d**2 + s**2 * h**2 * d) / (E * inertia)
    assert kb[0] == pytest.approx(bend, rel=1e-12)
    assert ks[0] == pytest.approx(1.2 * c**2 * d / (G * A), rel=1e-12)
    assert ka[0] == pytest.approx(s**2 * d / (E * A), abs=1e-12 * bend)
    if alpha_deg == 0.0:
        # Timoshenko cantilever tip deflection per unit load, shear coefficient 5/6
        timo = d**3 / (3 * E * inertia) + d / (5 / 6 * G * A)
        assert kb[0] + ks[0] == pytest.approx(timo, rel=1e-12)


def test_hertz_line_contact_and_width_scaling():
    pem = mesh_pem(testbed(), 0)
    L = pem.driver.face_width
    parts = pem.pair_stiffness(np.linspace(0, pem.contact_ratio, 5), parts=True)
    assert np.allclose(parts["hertz"], 4 * (1 - NU**2) / (math.pi * E * L), rtol=1e-14)
    assert hertz_compliance(E, NU, L / 2) == pytest.approx(2 * hertz_compliance(E, NU, L))
    # every term of the tooth compliance is inversely proportional to the face width
    r = np.array([0.5 * (pem.driver.base_radius + pem.driver.tip_radius)])
    c1, c2 = tooth_compliance(pem.driver, r, L), tooth_compliance(pem.driver, r, L / 2)
    assert c2[0] == pytest.approx(2 * c1[0], rel=1e-12)


def test_bending_grows_towards_the_tip():
    pem = mesh_pem(testbed(), 0)
    t = pem.driver
    r = np.linspace(max(t.base_radius, t.root_radius) * 1.001, t.tip_radius, 20)
    parts = tooth_compliance(t, r, parts=True)
    assert np.all(np.diff(parts["bending"]) > 0)
    assert np.all(parts["fillet"] > 0) and np.all(parts["shear"] > 0)


def _mean_from_pair(pem):
    """int_0^eps k_pair(q) dq by 64-point Gauss-Legendre (k_pair is smooth in q)."""
    x, w = np.polynomial.legendre.leggauss(64)
    eps = pem.contact_ratio
    return float(np.sum(w * pem.pair_stiffness(0.5 * eps * (x + 1))) * 0.5 * eps)


@pytest.mark.parametrize("mesh", [0, 1])
def test_mean_is_pair_stiffness_integrated_over_engagement(mesh):
    pem = mesh_pem(testbed(), mesh)
    # the mesh stiffness over one cycle, by Gauss-Legendre on its two smooth pieces
    # between the jumps at +-d/2 (d = eps - floor(eps))
    d = pem.contact_ratio - math.floor(pem.contact_ratio)
    x, w = np.polynomial.legendre.leggauss(64)
    mean = 0.0
    for a, b in ((-d / 2, d / 2), (d / 2, 1 - d / 2)):
        mean += 0.5 * (b - a) * np.sum(w * pem.mesh_stiffness(a + 0.5 * (b - a) * (x + 1)))
    assert mean == pytest.approx(_mean_from_pair(pem), rel=1e-11)


def test_steps_at_contact_ratio_points():
    pem = mesh_pem(testbed(), 0)
    eps = pem.contact_ratio
    n = math.floor(eps)
    d = eps - n
    dp = 1e-9
    k_enter = float(pem.pair_stiffness(np.array([0.0]))[0])
    k_leave = float(pem.pair_stiffness(np.array([eps]))[0])
    # the n + 1 pair interval is centred on p = 0: a pair leaves at d/2, one enters at 1 - d/2
    lo = pem.mesh_stiffness(np.array([d / 2 - dp, d / 2 + dp]))
    assert lo[0] - lo[1] == pytest.approx(k_leave, rel=1e-6)
    hi = pem.mesh_stiffness(np.array([1 - d / 2 - dp, 1 - d / 2 + dp]))
    assert hi[1] - hi[0] == pytest.approx(k_enter, rel=1e-6)
    # number of pairs in contact: n + 1 for a fraction d of the cycle, n otherwise
    _, Q = pem.pairs_at((np.arange(100000) + 0.5) / 100000)
    count = np.isfinite(Q).sum(axis=1)
    assert set(np.unique(count)) == {n, n + 1}
    assert np.mean(count == n + 1) == pytest.approx(d, abs=2e-5)
    # smooth inside each interval: no other jump bigger than the slope allows
    p = np.linspace(d / 2 + 1e-4, 1 - d / 2 - 1e-4, 2001)
    assert np.max(np.abs(np.diff(pem.mesh_stiffness(p)))) < 0.01 * k_enter


def test_equal_gears_pair_stiffness_is_mirror_symmetric():
    gb = testbed()
    g1 = gb.gear("gear1")
    gears = tuple(dataclasses.replace(g, teeth=40) if g.name in ("gear1", "gear2") else g
                  for g in gb.gears)
    gb = dataclasses.replace(gb, gears=gears)
    pem = mesh_pem(gb, 0)
    assert g1.face_width == pem.driven.face_width
    # same shaft material, different bores: make them equal for the symmetry
    pem = dataclasses.replace(pem, driven=dataclasses.replace(
        pem.driven, bore_radius=pem.driver.bore_radius))
    q = np.linspace(0, pem.contact_ratio, 11)
    k = pem.pair_stiffness(q)
    assert np.allclose(k, k[::-1], rtol=1e-11)


def test_crack_reduces_the_pair_stiffness_monotonically():
    pem = mesh_pem(testbed(), 0)
    t = pem.driver
    r = np.linspace(max(t.base_radius, t.root_radius) * 1.001, t.tip_radius, 9)
    healthy = tooth_compliance(t, r)
    assert np.allclose(tooth_compliance(t, r, crack_depth=0.0), healthy)
    prev = healthy
    for q in (0.2e-3, 0.5e-3, 1.0e-3, 1.5e-3):
        c = tooth_compliance(t, r, crack_depth=q)
        assert np.all(c > prev)
        prev = c
    h_root = float(t.centreline(t.root_radius)[1])
    with pytest.raises(ValueError, match="crack depth"):
        tooth_compliance(t, r, crack_depth=2.1 * h_root / math.sin(math.radians(45)))


def test_crack_compliance_is_continuous_and_linear_as_the_depth_goes_to_zero():
    """A crack of depth q removes a strip ~ q sin(nu) of the root sections: the compliance
    change is first order in q (slope finite as q -> 0).  Without the cap on the radial
    flank below the base circle (wider than at the root) a 1e-12 m crack raised the
    compliance by 0.36 % (slope 3.6e9 per m)."""
    pem = mesh_pem(testbed(), 0)
    t = pem.driver
    r = np.linspace(max(t.base_radius, t.root_radius) * 1.001, t.tip_radius, 5)
    c0 = tooth_compliance(t, r)
    slope = (tooth_compliance(t, r, crack_depth=1e-6) - c0) / c0 / 1e-6
    assert np.all(slope > 0)
    for q in (1e-9, 1e-7):
        rel = (tooth_compliance(t, r, crack_depth=q) - c0) / c0
        # second-order term: the slope changes by ~1e-2 relative per 1e-4 m of depth
        assert np.allclose(rel / q, slope, rtol=0.05), (q, rel / q, slope)
    # 1e-12 m: only the quadrature changes (the crack splits the segments: ~1e-8)
    assert np.all(np.abs(tooth_compliance(t, r, crack_depth=1e-12) - c0) < 1e-7 * c0)


def test_model_coefficients_and_comparison_with_iso6336():
    gb = testbed()
    for i in range(2):
        model = potential_energy_model(gb, i)
        N = len(model.samples)
        # exact Fourier coefficients of the interpolant vs fine composite Simpson
        p = np.linspace(0, 1, 64 * N + 1)
        k = model.value(p)
        for j in (1, 2, 5):
            ref = np.trapezoid(k * np.exp(-2j * np.pi * j * p), p)
            assert model.coefficients(j)[j] == pytest.approx(ref, rel=1e-6, abs=1e-6 * model.mean)
        m, a, b = gb.meshes[i], gb.gear(gb.meshes[i].driver), gb.gear(gb.meshes[i].driven)
        iso = mesh_stiffness_iso(a.teeth, b.teeth, min(a.face_width, b.face_width),
                                 model.contact_ratio, pressure_angle_deg=a.pressure_angle_deg)
        ratio = model.mean / iso
        print(f"mesh {m.name}: PEM mean {model.mean / 1e6:.1f} N/um, ISO 6336-1 method B "
              f"{iso / 1e6:.1f} N/um, ratio {ratio:.3f}; PEM peak-to-peak "
              f"{np.ptp(model.samples) / model.mean:.1%} of the mean")
        # both give a few 1e8 N/m for this 2 mm module, 20 mm face mesh; the PEM (no C_M
        # correction, compliant fillet foundation) is lower, as reported in the literature
        assert 0.5 < ratio < 1.1
        assert mesh_mean_stiffness(gb, i) == pytest.approx(iso)  # testbed keeps ISO


def test_selectable_in_the_description():
    from models import with_value
    from models.gears.derived import mesh_stiffness_model
    from models.gears.mesh_stiffness import PotentialEnergyStiffness

    gb = with_value(testbed(), "meshes[0].stiffness.model", "potential_energy")
    model = mesh_stiffness_model(gb, 0)
    assert isinstance(model, PotentialEnergyStiffness)
    assert mesh_mean_stiffness(gb, 0) == pytest.approx(potential_energy_model(gb, 0).mean)
    scaled = mesh_stiffness_model(with_value(gb, "meshes[0].stiffness.mean", 4.0e8), 0)
    assert scaled.mean == pytest.approx(4.0e8, rel=1e-12)
    assert np.allclose(np.array(scaled.samples) / np.array(model.samples),
                       4.0e8 / model.mean, rtol=1e-12)
