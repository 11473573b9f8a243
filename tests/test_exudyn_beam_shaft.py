"""An Exudyn ``ObjectBeamGeometricallyExact`` shaft alone against beam closed forms.

References (independent of Exudyn): Euler-Bernoulli free-free roots of cos(bl) cosh(bl) = 1
(bl = 4.7300407, 7.8532046, ...) and simply supported (n pi); Timoshenko beam (shear with
Cowper's factor, rotary inertia) simply supported (2x2 determinant, closed-form quadratic in
omega^2) and free-free (4x4 determinant of the cosh/sinh/cos/sin solution, roots by bracketing).
Bending is kept in the x-y plane by removing the other coordinates (x, z, rot x, rot y) of every
node from the eigenproblem (``constrainedCoordinates``).
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

exu = pytest.importorskip("exudyn")

import exudyn.itemInterface as eii  # noqa: E402, N813

from models.description.gearbox import Shaft  # noqa: E402
from models.exudyn.shafts import (  # noqa: E402
    add_beam_shaft,
    beam_node_positions,
    cowper_shear_factor,
    euler_bernoulli_free_free_roots,
)

SHAFT = Shaft(name="s", length=1.0, diameter=0.04)
E, G, RHO = SHAFT.youngs_modulus, SHAFT.shear_modulus_value, SHAFT.density
A, I, L = SHAFT.area, SHAFT.second_moment, SHAFT.length
KS = cowper_shear_factor(SHAFT.poissons_ratio)
C_EB = math.sqrt(E * I / (RHO * A))


def timoshenko_ss(n, k=KS, length=L):
    a = n * math.pi / length
    kga, ei = k * G * A, E * I
    c2 = RHO * A * RHO * I
    c1 = -(RHO * A * (ei * a**2 + kga) + RHO * I * kga * a**2)
    c0 = kga * a**2 * (ei * a**2 + kga) - (kga * a) ** 2
    return math.sqrt(np.min(np.roots([c2, c1, c0]).real)) / (2 * math.pi)


def _timoshenko_ff_det(w, k=KS, length=L):
    kga, ei, ra, ri, w2 = k * G * A, E * I, RHO * A, RHO * I, w * w
    sig = np.roots([kga * ei, kga * (-kga + ri * w2) + ra * w2 * ei + kga**2,
                    ra * w2 * (-kga + ri * w2)]).real
    a, b = math.sqrt(max(sig)), math.sqrt(-min(sig))
    al = (kga * a * a + ra * w2) / (kga * a)
    be = (ra * w2 - kga * b * b) / (kga * b)
    rows = []
    for x in (0.0, length):
        ch, sh, c, s = math.cosh(a * x), math.sinh(a * x), math.cos(b * x), math.sin(b * x)
        wp = np.array([a * sh, a * ch, -b * s, b * c])
        ps = np.array([al * sh, al * ch, be * s, -be * c])
        pp = np.array([al * a * ch, al * a * sh, be * b * c, be * b * s])
        rows += [pp, wp - ps]  # bending moment and shear force vanish
    m = np.array(rows)
    m[:, :2] /= math.cosh(a * length)
    return np.linalg.det(m)


def timoshenko_free_free(n_modes, f_max):
    ws = np.linspace(1.0, 2 * math.pi * f_max, 3000)
    d = np.array([_timoshenko_ff_det(w) for w in ws])
    out = []
    for i in np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0][:n_modes]:
        out.append(brentq(_timoshenko_ff_det, ws[i], ws[i + 1], xtol=1e-10) / (2 * math.pi))
    return np.array(out)


def planar_beam(elements, shear_correction=None, shaft=SHAFT, bearings=None):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    b = add_beam_shaft(mbs, shaft, elements=elements, shear_correction=shear_correction)
    if bearings is not None:
        ground = mbs.AddObject(eii.ObjectGround())
        for x in (0.0, shaft.length):
            mg = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground,
                                                      localPosition=[x, 0, 0]))
            mn = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=b.node_at(x)))
            mbs.AddObject(eii.CartesianSpringDamper(markerNumbers=[mg, mn],
                                                    stiffness=[0, bearings, bearings]))
    mbs.Assemble()
    nn = len(b.nodes)
    cons = [6 * i + j for i in range(nn) for j in (0, 2, 3, 4)]
    return SC, mbs, b, cons


def bending_frequencies(elements, support="free", shear_correction=None, n=4):
    SC, mbs, b, cons = planar_beam(elements, shear_correction,
                                   bearings=1e13 if support == "bearings" else None)
    nn = len(b.nodes)
    if support == "pinned":
        cons = sorted(cons + [1, 6 * (nn - 1) + 1])
    f, _ = mbs.ComputeODE2Eigenvalues(constrainedCoordinates=cons, convert2Frequencies=True)
    f = np.sort(np.asarray(f))
    if support == "free":
        assert np.all(f[:2] < 0.1)  # rigid translation and tilt
        f = f[2:]
    return f[:n]


def test_euler_bernoulli_roots():
    np.testing.assert_allclose(euler_bernoulli_free_free_roots(4),
                               [4.7300407, 7.8532046, 10.9956078, 14.1371655], atol=2e-7)


def test_node_positions_hold_attachments():
    x = beam_node_positions(1.0, [0.3, 0.71], elements=10)
    assert x[0] == 0 and x[-1] == 1.0
    assert np.min(np.abs(x - 0.3)) < 1e-12 and np.min(np.abs(x - 0.71)) < 1e-12
    assert np.all(np.diff(x) > 0) and 9 <= len(x) - 1 <= 12


def test_free_free_vs_timoshenko_and_euler_bernoulli():
    f = bending_frequencies(64, "free")
    f_t = timoshenko_free_free(4, 2000.0)
    f_eb = euler_bernoulli_free_free_roots(4) ** 2 / (2 * math.pi * L**2) * C_EB
    np.testing.assert_allclose(f[:3], f_t[:3], rtol=3e-3)
    np.testing.assert_allclose(f[3], f_t[3], rtol=6e-3)
    # shear and rotary inertia lower the frequencies below Euler-Bernoulli
    assert np.all(f_t < f_eb) and abs(f[0] / f_eb[0] - 1) < 5e-3


def test_simply_supported_vs_timoshenko():
    f = bending_frequencies(64, "pinned")
    f_t = np.array([timoshenko_ss(n) for n in (1, 2, 3, 4)])
    np.testing.assert_allclose(f, f_t, rtol=5e-3)
    np.testing.assert_allclose(f[0], f_t[0], rtol=5e-4)


def test_very_stiff_bearings_equal_pinned_ends():
    f_b = bending_frequencies(32, "bearings")
    f_p = bending_frequencies(32, "pinned")
    np.testing.assert_allclose(f_b, f_p, rtol=1e-4)


def test_slender_shear_rigid_beam_vs_euler_bernoulli():
    slender = Shaft(name="s", length=2.0, diameter=0.02)
    SC, mbs, b, cons = planar_beam(64, shear_correction=1e3, shaft=slender)
    f, _ = mbs.ComputeODE2Eigenvalues(constrainedCoordinates=cons, convert2Frequencies=True)
    f = np.sort(np.asarray(f))[2:5]
    c = math.sqrt(E * slender.second_moment / (RHO * slender.area))
    f_eb = euler_bernoulli_free_free_roots(3) ** 2 / (2 * math.pi * slender.length**2) * c
    np.testing.assert_allclose(f, f_eb, rtol=3e-3)  # 64 elements: discretization 0.24 %


@pytest.mark.parametrize("support", ["pinned", "free"])
def test_element_convergence_rate(support):
    ns = np.array([4, 8, 16, 32])
    if support == "pinned":
        ref = np.array([timoshenko_ss(n) for n in (1, 2)])
    else:
        ref = timoshenko_free_free(2, 800.0)
    err = np.array([np.abs(bending_frequencies(n, support, n=2) / ref - 1) for n in ns])
    for j in range(2):
        rate = np.polyfit(np.log(1.0 / ns), np.log(err[:, j]), 1)[0]
        assert 1.8 < rate < 2.3, (support, j, rate, err[:, j])
