"""One Exudyn ``ObjectANCFBeam`` shaft (:mod:`models.exudyn.ancf`) against beam closed forms.

References (independent of Exudyn): Timoshenko (shear with Cowper's factor, rotary inertia)
free-free and simply supported bending frequencies and the Euler-Bernoulli roots, from
``tests/test_exudyn_beam_shaft.py``; torsion and axial waves of a uniform bar,
f_n = n c / 2L (free-free) and (2n - 1) c / 4L (fixed-free), c = sqrt(G / rho) or
sqrt(E / rho).  The kinetic energy of a rigid rotation of one element is checked against
the section's inertia (rho J L about the axis, rho A L^3 / 12 + rho I L about a diameter).

Bending is checked on the full 3D shaft (both planes free): Exudyn's own rotary inertia
couples the two planes, so reducing the model to one plane would hide it.
"""

import math

import numpy as np
import pytest
import scipy.linalg as sla

exu = pytest.importorskip("exudyn")

from test_exudyn_beam_shaft import (  # noqa: E402
    timoshenko_free_free,
    timoshenko_ss,
)

from models.description.gearbox import Shaft  # noqa: E402
from models.exudyn.ancf import (  # noqa: E402
    NODE_SIZE,
    THETA_X,
    add_ancf_shaft,
    ancf_mass_correction,
    ancf_options,
)
from models.exudyn.shafts import euler_bernoulli_free_free_roots  # noqa: E402

SHAFT = Shaft(name="s", length=1.0, diameter=0.04)
E, G, RHO = SHAFT.youngs_modulus, SHAFT.shear_modulus_value, SHAFT.density
A, I, J, L = SHAFT.area, SHAFT.second_moment, SHAFT.polar_moment, SHAFT.length
C_T, C_A = math.sqrt(G / RHO), math.sqrt(E / RHO)


def shaft_system(elements, options=None, shear_correction=None, shaft=SHAFT):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    b = add_ancf_shaft(mbs, shaft, elements=elements, options=options,
                       shear_correction=shear_correction)
    mbs.Assemble()
    return SC, mbs, b


def modes(mbs, constrained=()):
    """Frequencies (Hz, ascending) and full-length mode shapes of the linearized system
    (dense generalized eigenproblem; needs a regular mass matrix)."""
    M, K, _ = (np.asarray(a) for a in mbs.ComputeLinearizedSystem())
    keep = np.setdiff1d(np.arange(M.shape[0]), constrained)
    w, V = sla.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)])
    full = np.zeros((M.shape[0], len(w)))
    full[keep] = V
    return np.sqrt(np.abs(w)) / (2 * math.pi), full


def kind(v):
    """'bend' (lateral), 'torsion' (theta_x) or 'axial' by the largest share of motion."""
    q = v.reshape(-1, NODE_SIZE)
    lateral = np.sum(q[:, 1] ** 2 + q[:, 2] ** 2)
    axial = np.sum(q[:, 0] ** 2)
    twist = np.sum(q[:, THETA_X] ** 2) * J / A  # angle times the radius of gyration
    return ("bend", "axial", "torsion")[int(np.argmax([lateral, axial, twist]))]


def free_free(elements, options=None):
    SC, mbs, b = shaft_system(elements, options)
    f, V = modes(mbs)
    # six rigid-body modes (a few Hz at most: the numerical Jacobian of the stiff penalty),
    # no spurious ones
    assert np.all(f[:6] < 5.0) and f[6] > 100.0
    out = {"bend": [], "axial": [], "torsion": []}
    for fi, v in zip(f[6:], V.T[6:], strict=True):
        out[kind(v)].append(fi)
    return {k: np.asarray(v) for k, v in out.items()}


def pinned_frequencies(elements, n=4):
    """Simply supported ends (y, z held at both), axial and torsion held at x = 0."""
    SC, mbs, b = shaft_system(elements)
    last = NODE_SIZE * (len(b.nodes) - 1)
    cons = [0, 1, 2, THETA_X, last + 1, last + 2]
    f, V = modes(mbs, cons)
    return np.array([fi for fi, v in zip(f, V.T, strict=True) if kind(v) == "bend"][:2 * n])


def test_options_checked():
    assert ancf_options()["shear_penalty"] == 1e4
    with pytest.raises(ValueError, match="ancf.mas = "):
        ancf_options({"mas": "corrected"})
    with pytest.raises(ValueError, match="ancf.mass = 'lumped'"):
        ancf_options({"mass": "lumped"})
    with pytest.raises(ValueError, match="ancf.shear_penalty = -1"):
        ancf_options({"shear_penalty": -1})


def test_rigid_rotation_kinetic_energy_and_mass_correction():
    """Exudyn's element: torsion right, tilts half of rho I and coupled; corrected: exact."""
    SC, mbs, b = shaft_system(1, {"mass": "exudyn"})
    M_exudyn = np.asarray(mbs.ComputeLinearizedSystem()[0])
    SC2, mbs2, b2 = shaft_system(1)
    M_corr = np.asarray(mbs2.ComputeLinearizedSystem()[0])
    # the correction is exactly the difference of the two assembled matrices
    np.testing.assert_allclose(M_corr - M_exudyn, ancf_mass_correction(b.info["section"], L),
                               atol=1e-14 * np.abs(M_corr).max())

    def rotation(axis):
        v = []
        for x in (-0.5 * L, 0.5 * L):
            v += [*np.cross(axis, [x, 0, 0]), *np.cross(axis, [0, 1, 0]),
                  *np.cross(axis, [0, 0, 1])]
        return np.array(v)

    ex, ey, ez = rotation([1, 0, 0]), rotation([0, 1, 0]), rotation([0, 0, 1])
    tilt = RHO * A * L**3 / 12 + RHO * I * L
    # Exudyn's own matrix: torsion exact (I_yy + I_zz = J), tilt half of rho I, coupled
    assert ex @ M_exudyn @ ex == pytest.approx(RHO * J * L, rel=1e-12)
    assert ey @ M_exudyn @ ey == pytest.approx(tilt - 0.5 * RHO * I * L, rel=1e-12)
    assert ey @ M_exudyn @ ez == pytest.approx(-0.5 * RHO * I * L, rel=1e-12)
    assert np.linalg.matrix_rank(M_exudyn) == 2 * NODE_SIZE - 6  # 3 massless per node
    # corrected: the section's inertia, planes uncoupled, regular
    assert ex @ M_corr @ ex == pytest.approx(RHO * J * L, rel=1e-12)
    assert ey @ M_corr @ ey == pytest.approx(tilt, rel=1e-12)
    assert ez @ M_corr @ ez == pytest.approx(tilt, rel=1e-12)
    assert abs(ey @ M_corr @ ez) < 1e-12 * tilt
    assert np.all(np.linalg.eigvalsh(M_corr) > 0)


def test_exudyn_mass_needs_sparse_solver_and_splits_the_bending_pair():
    """Evidence for the correction: the element's own singular mass matrix defeats the
    dense eigensolver; the sparse one works, and each bending pair splits (one plane
    combination has no rotary inertia, so it sits above Timoshenko)."""
    SC, mbs, b = shaft_system(16, {"mass": "exudyn"})
    last = NODE_SIZE * (len(b.nodes) - 1)
    cons = [0, 1, 2, THETA_X, last + 1, last + 2]
    with pytest.raises(Exception, match="positive definite"):
        mbs.ComputeODE2Eigenvalues(constrainedCoordinates=cons, convert2Frequencies=True)
    f, _ = mbs.ComputeODE2Eigenvalues(constrainedCoordinates=cons, convert2Frequencies=True,
                                      useSparseSolver=True, numberOfEigenvalues=12)
    f = np.sort(np.asarray(f))
    pair = f[2:4]  # second simply supported bending mode, both planes
    assert pair[1] / pair[0] - 1 > 1e-3
    f_c = pinned_frequencies(16)
    assert abs(f_c[3] / f_c[2] - 1) < 1e-7  # corrected: degenerate (numerical Jacobian)
    np.testing.assert_allclose(f_c[2], pair[0], rtol=1e-6)  # the plane that keeps inertia


def test_free_free_vs_timoshenko_and_bars():
    r = free_free(64)
    f_t = timoshenko_free_free(3, 1500.0)
    bend = r["bend"][:6]
    # 64 elements: h^2 discretization error 0.04-0.3 %; the h^2 extrapolation from 32 and
    # 64 elements is the Timoshenko value to the next order (h^4)
    np.testing.assert_allclose(bend[0::2], f_t, rtol=3.5e-3)
    bend32 = free_free(32)["bend"][:6]
    np.testing.assert_allclose((4 * bend[0::2] - bend32[0::2]) / 3, f_t, rtol=1e-4)
    np.testing.assert_allclose(bend[1::2], bend[0::2], rtol=1e-7)  # planes degenerate
    np.testing.assert_allclose(r["torsion"][:2], C_T * np.arange(1, 3) / (2 * L), rtol=5e-4)
    np.testing.assert_allclose(r["axial"][:1], [C_A / (2 * L)], rtol=2e-4)
    # shear and rotary inertia: below Euler-Bernoulli
    f_eb = euler_bernoulli_free_free_roots(3) ** 2 / (2 * math.pi * L**2) * math.sqrt(
        E * I / (RHO * A))
    assert np.all(bend[0::2] < f_eb)


def test_exudyn_default_penalty_softens_torsion():
    """With Exudyn's cross-section shear penalty f_yz = 1 the torsion frequencies converge
    to values below c n / 2L (~0.056 % n^2 here); the default f_yz = 1e4 converges to it."""
    exact = C_T * np.arange(1, 3) / (2 * L)
    e1 = [free_free(n, {"shear_penalty": 1.0})["torsion"][:2] / exact - 1 for n in (32, 64)]
    e4 = [free_free(n)["torsion"][:2] / exact - 1 for n in (32, 64)]
    limit1 = (4 * e1[1] - e1[0]) / 3  # Richardson, h^2
    limit4 = (4 * e4[1] - e4[0]) / 3
    assert np.all(limit1 < -4e-4) and limit1[1] < 3 * limit1[0]  # grows with n^2
    np.testing.assert_allclose(limit4, 0.0, atol=2e-5)


def test_simply_supported_vs_timoshenko():
    f = pinned_frequencies(64)
    f_t = np.array([timoshenko_ss(n) for n in (1, 2, 3, 4)])
    np.testing.assert_allclose(f[0::2], f_t, rtol=5e-3)
    np.testing.assert_allclose(f[0], f_t[0], rtol=5e-4)


def test_slender_shear_rigid_vs_euler_bernoulli():
    slender = Shaft(name="s", length=2.0, diameter=0.02)
    SC, mbs, b = shaft_system(64, {"shear_penalty": 10.0}, shear_correction=1e3,
                              shaft=slender)
    f, V = modes(mbs)
    bend = np.array([fi for fi, v in zip(f[6:], V.T[6:], strict=True) if kind(v) == "bend"])
    c = math.sqrt(E * slender.second_moment / (RHO * slender.area))
    f_eb = euler_bernoulli_free_free_roots(3) ** 2 / (2 * math.pi * slender.length**2) * c
    np.testing.assert_allclose(bend[0:6:2], f_eb, rtol=3e-3)  # 64 elements: h^2 error


@pytest.mark.parametrize("case", ["pinned", "free", "torsion"])
def test_element_convergence_rate(case):
    ns = np.array([4, 8, 16, 32])
    if case == "pinned":
        ref = np.array([timoshenko_ss(n) for n in (1, 2)])
        err = np.array([np.abs(pinned_frequencies(n, 2)[0::2] / ref - 1) for n in ns])
    elif case == "free":
        ref = timoshenko_free_free(2, 800.0)
        err = np.array([np.abs(free_free(n)["bend"][0:4:2] / ref - 1) for n in ns])
    else:
        ref = C_T * np.arange(1, 3) / (2 * L)
        err = np.array([np.abs(free_free(n)["torsion"][:2] / ref - 1) for n in ns])
    for j in range(2):
        rate = np.polyfit(np.log(1.0 / ns), np.log(err[:, j]), 1)[0]
        assert 1.8 < rate < 2.3, (case, j, rate, err[:, j])


def test_too_few_elements_and_stiff_penalty_refused():
    from models.exudyn.ancf import check_elements

    with pytest.raises(ValueError, match="elements_per_shaft = 1: expected an integer >= 2"):
        check_elements(1)
    with pytest.warns(UserWarning, match="elements_per_shaft = 4"):
        check_elements(4)
    with pytest.raises(ValueError, match="shear_correction = 300"):
        shaft_system(4, shear_correction=300.0)
