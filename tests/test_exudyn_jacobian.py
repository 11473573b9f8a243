"""Analytic Jacobians of the Exudyn mesh elements (models.exudyn.mesh).

These are same-equation checks: the analytic derivative against finite differences of the
same force law.  The mesh force is piecewise linear in (u, u'), so a central difference inside
a branch is exact up to round-off, ``eps |F| / delta`` ~ 1e-13 of the mesh stiffness here;
the tolerance used, 1e-7 of the largest entry, is the error bound of Exudyn's own numerical
differentiation (forward differences with ``relativeEpsilon`` = 1e-7), which the second test
compares with.  A flipped sign (the structural negative control) is off by 2, not 1e-7.
"""

import numpy as np
import pytest

pytest.importorskip("exudyn")

from models.exudyn.build import build_exudyn_gearbox, simulate_exudyn, static_initial_state  # noqa: E402
from models.exudyn.mesh import deflection_jacobian, python_meshes_function, python_meshes_jacobian
from models.testbed import testbed  # noqa: E402

FD_BOUND = 1e-7  # relative error bound of Exudyn's forward differences (relativeEpsilon)


@pytest.fixture(scope="module")
def gb():
    return testbed()


@pytest.fixture(scope="module")
def modal(gb):
    import exudyn as exu

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    h = build_exudyn_gearbox(mbs, gb, shafts="modal", mesh_function="python", sensors=False,
                             graphics=False)
    mbs.Assemble()
    q0 = static_initial_state(h)
    return SC, mbs, h, q0


def _fd_jacobian(force, t, q, v, delta):
    """Central differences of the element's left-hand side -force over q and over q_t."""
    n = q.size
    Jq, Jv = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = delta
        Jq[:, j] = -(np.asarray(force(None, t, 0, q + e, v)) -
                     np.asarray(force(None, t, 0, q - e, v))) / (2 * delta)
        Jv[:, j] = -(np.asarray(force(None, t, 0, q, v + e)) -
                     np.asarray(force(None, t, 0, q, v - e))) / (2 * delta)
    return Jq, Jv


@pytest.mark.parametrize("scale", [1.0, 0.3, -1.0])  # in contact, dead zone, back flank
def test_python_mesh_jacobian_equals_finite_differences(modal, scale):
    _, _, h, q0 = modal
    W = h.mesh_deflection_rows()
    laws = h.mesh_laws
    force = python_meshes_function(W, laws)
    jac = python_meshes_jacobian(W, laws)
    rng = np.random.default_rng(1)
    q = scale * q0
    v = 1e-3 * rng.standard_normal(q.size)
    u = W @ q
    uc = np.array([law.uc for law in laws])
    branch = np.where(u > uc, 1, np.where(u < -uc, -1, 0))
    assert np.all(branch == {1.0: 1, 0.3: 0, -1.0: -1}[scale])
    for t in (0.0, 1.3e-4, 7.7e-4):  # mesh phases away from the stiffness extremes
        Jq_fd, Jv_fd = _fd_jacobian(force, t, q, v, delta=1e-10)
        fq, fv = 0.7, 3.0e4  # arbitrary factors, as Exudyn's integrator passes them
        J = jac(None, t, 0, q, v, fq, fv)
        ref = fq * Jq_fd + fv * Jv_fd
        scale_J = max(np.abs(fq * np.outer(W[0], W[0]) * laws[0].k(t)).max(), 1.0)
        assert np.abs(J - ref).max() <= FD_BOUND * scale_J
        if scale != 0.3:
            # negative control: the sign of the left-hand side flipped
            assert np.abs(-J - ref).max() > 1.0 * scale_J


def test_deflection_jacobian_equals_finite_differences(modal):
    _, _, h, q0 = modal
    laws = h.mesh_laws
    jac = deflection_jacobian(laws)
    u = h.mesh_deflections(q0)
    for t in (0.0, 4.1e-4):
        for uu in (u, 0.2 * u):
            ud = np.array([1e-3, -2e-3])
            d = 1e-10
            Jq = np.zeros((2, 2))
            Jv = np.zeros((2, 2))
            for j in range(2):
                e = np.eye(2)[j] * d
                Jq[:, j] = [(law.force(t, *(a + b)) - law.force(t, *(a - b))) / (2 * d)
                            for law, a, b in zip(laws, np.c_[uu, ud], np.c_[e, 0 * e],
                                                 strict=True)]
                Jv[:, j] = [(law.force(t, *(a + b)) - law.force(t, *(a - b))) / (2 * d)
                            for law, a, b in zip(laws, np.c_[uu, ud], np.c_[0 * e, e],
                                                 strict=True)]
            J = jac(None, t, 0, uu, ud, 1.0, 2.0e4)
            assert np.abs(J - (Jq + 2.0e4 * Jv)).max() <= FD_BOUND * laws[0].k_mean


@pytest.mark.parametrize("mesh_function", ["python", "symbolic"])
def test_exudyn_linearization_with_analytic_jacobian_equals_numerical(gb, mesh_function):
    # Exudyn's ComputeLinearizedSystem with the analytic jacobianUserFunction against the
    # same system without it (Exudyn's forward differences, step relativeEpsilon *
    # minimumCoordinateSize = 1e-9 at these small coordinates).  Exudyn's difference has a
    # truncation error of 1e-7 (relative) and a round-off error of ~eps |F| |w| / 1e-9
    # (absolute; F the mesh force, ~1e-4 here), which matters for the small damping
    # entries; the bound is the sum of both.
    import exudyn as exu

    mats = {}
    for analytic in (True, False):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        h = build_exudyn_gearbox(mbs, gb, shafts="modal", mesh_function=mesh_function,
                                 sensors=False, graphics=False, analytic_jacobian=analytic)
        mbs.Assemble()
        q0 = static_initial_state(h)
        h.set_initial_state(q0)
        M, K, D = (np.asarray(a) for a in mbs.ComputeLinearizedSystem())
        mats[analytic] = (K, D)
    u = h.mesh_deflections(q0)
    f_max = max(abs(law.force(0.0, float(x), 0.0)) for law, x in zip(h.mesh_laws, u,
                                                                      strict=True))
    w_max = max(np.abs(h.mesh_deflection_rows()).max(), 1.0)
    roundoff = 8 * np.finfo(float).eps * f_max * w_max / 1e-9
    for a, b in zip(mats[True], mats[False], strict=True):
        assert np.abs(a).max() > 0
        assert np.abs(a - b).max() <= FD_BOUND * np.abs(a).max() + roundoff
    # negative control: without the mesh (linear copy at zero stiffness) K differs by far more
    K_no_mesh = mats[True][0] - sum(
        law.k(0.0) * np.outer(r, r) for law, r in zip(h.mesh_laws, h.mesh_deflection_rows(),
                                                       strict=True))
    if mesh_function == "python":
        assert np.abs(K_no_mesh - mats[False][0]).max() > 1e3 * FD_BOUND * np.abs(
            mats[True][0]).max()


def _rms_var(x):
    return np.sqrt(np.mean((x - x.mean()) ** 2))


@pytest.mark.parametrize("mesh_function", ["python", "symbolic"])
def test_time_response_with_and_without_analytic_jacobian_agree(gb, mesh_function):
    # the Jacobian only steers Newton: both runs converge each step to the Newton tolerance
    # (residual 1e-4 N, i.e. < 1e-12 m through a 4e8 N/m mesh against an RMS variation of
    # ~1e-8 m), so the responses agree to 1e-4 of the RMS variation; measured ~1e-10
    kw = dict(duration=0.004, mesh_function=mesh_function)
    ra = simulate_exudyn(gb, "modal", analytic_jacobian=True, **kw)
    rn = simulate_exudyn(gb, "modal", analytic_jacobian=False, **kw)
    for m in ra["mesh_deflection"]:
        a, b = ra["mesh_deflection"][m], rn["mesh_deflection"][m]
        assert np.max(np.abs(a - b)) <= 1e-4 * _rms_var(a), m
    for r in (ra, rn):
        st = r["newton"]
        assert st["steps"] == 320 and st["iterations_per_step"] >= 1.0
        assert st["jacobian_updates"] >= 1
