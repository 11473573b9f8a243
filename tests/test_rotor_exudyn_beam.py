"""Rotor excitations on the Exudyn beam and ANCF shafts against the AMM and closed forms.

The testbed with an unbalance on gear 1 (or a bow on the output shaft) on the discretized
shafts (:mod:`models.exudyn.rotor_loads`): the x1 line of gear 1's (y, z) translation
against the AMM's on Timoshenko shafts (the beams' theory), the bow's static shape against
the closed form, and a simulation's x1 line against the AMM's harmonic transfer.  Every
limit is the beam's discretization error measured by refinement (it converges like
``l_e^2``: the error at ``N`` elements is ``4/3 |u_N - u_2N|``), times 1.5, plus the AMM's
basis error (3 against 5 functions per plane) and, for a simulation, the integrator's.
"""

import numpy as np
import pytest

from models.description.loading import gearbox_from_dict
from models.description.schema import gearbox_to_dict
from models.testbed import testbed
from validation.amm.drive import motor_held
from validation.amm.model import build_amm
from validation.spectrum.rotor_lines import amm_rotor_forces

pytest.importorskip("exudyn")

UNBALANCE = {"gear": "gear1", "mass": 2e-3, "radius": 0.03, "phase_deg": 25.0}
BOW = {"shaft": "output", "amplitude": 1e-4, "phase_deg": 30.0}


def _with(**tables):
    d = gearbox_to_dict(testbed())
    d.update(tables)
    return gearbox_from_dict(d)


def _built(gb, model, elements, mesh_function="linear"):
    from models.exudyn import build_exudyn_gearbox, new_system

    _, mbs = new_system()
    h = build_exudyn_gearbox(mbs, gb, shafts=model, elements_per_shaft=elements,
                             sensors=False, graphics=False, mesh_function=mesh_function)
    mbs.Assemble()
    return h


def _matrices(h):
    """M, K, C (n, n) of the assembled model at rest and its free coordinates."""
    M, K, C = (np.asarray(a) for a in h.mbs.ComputeLinearizedSystem()[:3])
    keep = np.setdiff1d(np.arange(K.shape[0]), h.constrained_coordinates())
    return M, K, C, keep


def _gear1(h, X):
    ty, tz = h.gear_translation_terms["gear1"]
    return np.array([h.row(ty) @ X, h.row(tz) @ X])


def _beam_x1(gb, model, elements):
    """Gear 1's complex x1 amplitude (2,) on the beam / ANCF model at mean mesh stiffness,
    the x1 state (n,) and the handle: ``(K - w^2 M + i w C) X = F_hat``, ``F_hat`` from the
    rotor element's force at t = 0 and a quarter period."""
    from models.exudyn.rotor_loads import rotor_force_vector

    h = _built(gb, model, elements)
    M, K, C, keep = _matrices(h)
    nu = h.info["rotor_loads"][0]["frequency_hz"]
    w = 2 * np.pi * nu
    z = np.zeros(K.shape[0])
    F = rotor_force_vector(h, 0.0, z) - 1j * rotor_force_vector(h, 0.25 / nu, z)
    X = np.zeros(K.shape[0], complex)
    X[keep] = np.linalg.solve((K - w * w * M + 1j * w * C)[np.ix_(keep, keep)], F[keep])
    return _gear1(h, X), X, h


def _amm_x1(gb, modes=3, conjugate=False, sense=False):
    """Gear 1's complex x1 amplitude (2,) on the Timoshenko AMM at mean mesh stiffness (and
    the input shaft's spin sense); ``conjugate``: the force turning the other way
    (``conj(F_hat)``, the rows are real)."""
    amm = build_amm(gb, modes, fix_motor=motor_held(gb), gyroscopic=False,
                    shaft_theory="timoshenko")
    exc = amm_rotor_forces(amm)[0]
    F = np.conj(exc.force) if conjugate else exc.force
    w = 2 * np.pi * exc.frequency_hz
    X = np.linalg.solve(amm.K_mean - w * w * amm.M + 1j * w * amm.C, F)
    y = amm.gear_translation_rows("gear1") @ X
    return (y, exc.sense) if sense else y


def _rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_rotor_loads_listed_on_beam_and_ancf():
    gb = _with(unbalance=[UNBALANCE, {"shaft": "input", "position": 0.05, "mass": 1e-3,
                                      "radius": 0.02}],
               misalignment=[{"coupling": "motor", "parallel_offset": 1e-4,
                              "angular_offset": 1e-3}], bow=[BOW])
    for model in ("beam", "ancf"):
        h = _built(gb, model, 4 if model == "beam" else 8)
        loads = h.info["rotor_loads"]
        assert [(r["kind"], r["order"]) for r in loads] == [
            ("unbalance", 1), ("unbalance", 1), ("misalignment", 2), ("bow", 1)]
        f_in, f_out = loads[0]["frequency_hz"], loads[3]["frequency_hz"]
        assert loads[2]["frequency_hz"] == pytest.approx(2 * f_in, rel=1e-12)
        assert f_out == pytest.approx(8.55, rel=1e-12)


def test_moments_integrated_on_wound_up_beam_and_ancf():
    """A short Exudyn run of the misalignment (force and moment at the load coupling) and
    the bow on beam and ANCF shafts, from the static (wound-up) state: finite, and the
    moments' generalized forces at the run's state differ from the small-rotation ones by
    at most the nodes' wind-up angle (a rotation of the moment by it; 0.04 rad at the load;
    measured 0.3-0.4 % of the largest force).  A run of the user function in the solver;
    the transform itself is checked (with its control) by the virtual-work test below."""
    from models.exudyn import simulate_exudyn
    from models.exudyn.rotor_loads import rotor_force_vector

    gb = _with(misalignment=[{"coupling": "load", "parallel_offset": 1e-4,
                              "angular_offset": 1e-3}], bow=[BOW])
    for model, n, twist in (("beam", 4, 3), ("ancf", 8, 5)):
        r = simulate_exudyn(gb, model, duration=1e-3, sample_rate_hz=20000,
                            elements_per_shaft=n, return_handle=True)
        h = r.handle
        assert np.all(np.isfinite(r.gear_translation["gear4"]))
        q = np.asarray(h.mbs.systemData.GetODE2Coordinates())
        z = np.zeros_like(q)
        f1, f0 = rotor_force_vector(h, 5e-4, q), rotor_force_vector(h, 5e-4, z)
        wind = max(abs(q[h.coordinate(nd, twist)]) for nodes in h.shaft_nodes.values()
                   for nd in nodes)
        change = np.max(np.abs(f1 - f0)) / np.max(np.abs(f0))
        assert 0 < change <= 1.1 * wind


def test_unbalance_static_force_deflects_beam_as_amm():
    """A constant force of the unbalance's magnitude m r Omega^2 in its direction (the
    rotor force at t = 0) deflects gear 1 on the beam and ANCF models (16 elements) as on
    the AMM, within the beams' refinement error (measured 0.61 % for 1.5 x 0.61 %: the
    converged beam is the AMM's Timoshenko shaft to 1e-4).  Negative control: the mass
    doubled in the AMM only."""
    from models.exudyn.rotor_loads import rotor_force_vector

    gb = _with(unbalance=[UNBALANCE])
    amm = build_amm(gb, 3, fix_motor=motor_held(gb), gyroscopic=False,
                    shaft_theory="timoshenko")
    f_amm = amm_rotor_forces(amm)[0].force.real
    u_amm = amm.gear_translation_rows("gear1") @ np.linalg.solve(amm.K_mean, f_amm)
    f = 2e-3 * 0.03 * (2 * np.pi * 28.5) ** 2
    for model in ("beam", "ancf"):
        u = {}
        for n in (16, 32):
            h = _built(gb, model, n)
            _, K, _, keep = _matrices(h)
            fe = rotor_force_vector(h, 0.0, np.zeros(K.shape[0]))
            ty, tz = h.gear_translation_terms["gear1"]
            assert abs(np.hypot(fe @ h.row(ty), fe @ h.row(tz)) - f) < 1e-12 * f
            x = np.zeros(K.shape[0])
            x[keep] = np.linalg.solve(K[np.ix_(keep, keep)], fe[keep])
            u[n] = _gear1(h, x)
        tol = 1.5 * 4 / 3 * _rel(u[16], u[32])
        err = _rel(u[16], u_amm)
        print(f"{model}: static gear-1 deflection vs AMM {err:.2e} (limit {tol:.2e})")
        assert err < tol
        assert _rel(u[16], 2 * u_amm) > tol  # the AMM's mass doubled


def test_unbalance_x1_line_beam_against_amm_phase_and_sense():
    """Gear 1's complex x1 line (y and z: amplitude, phase, whirl sense) at mean mesh
    stiffness on the beam and ANCF models (32 elements) against the Timoshenko AMM: within
    1.5 x the refinement error at 32 elements, |u_16 - u_32| / 3 (0.15 %; measured 0.145 %),
    + the AMM's basis error.  At 28.5 Hz, far below the first mode, the line follows the
    force: y's phase at t = 0 is the unbalance's angle in the shaft's sense, s phi, and
    z / y = -i s (a whirl in the spin sense; measured within 0.2 deg).  Negative controls: the AMM's
    force turning the other way (its sense flipped); the mass doubled in the AMM only."""
    gb = _with(unbalance=[UNBALANCE])
    y_amm, s = _amm_x1(gb, sense=True)
    basis = _rel(_amm_x1(gb, 5), y_amm)
    assert basis < 1e-6
    for model in ("beam", "ancf"):
        y16 = _beam_x1(gb, model, 16)[0]
        y32 = _beam_x1(gb, model, 32)[0]
        tol = 1.5 * 4 / 3 * _rel(y16, y32) / 4 + basis
        err = _rel(y32, y_amm)
        print(f"{model}: x1 line vs AMM {err:.2e} (limit {tol:.2e})")
        assert err < tol
        phi = np.radians(UNBALANCE["phase_deg"])
        assert np.angle(y32[0]) == pytest.approx(s * phi, abs=0.02)
        assert np.angle(y32[1] / y32[0]) == pytest.approx(-s * np.pi / 2, abs=0.02)
        assert _rel(y32, _amm_x1(gb, conjugate=True)) > tol  # sense flipped
        assert _rel(y32, 2 * y_amm) > tol  # mass doubled


#: per excitation kind: its table and the gear that sees it
KINDS = {
    "station unbalance": ({"unbalance": [{"shaft": "input", "position": 0.05, "mass": 1e-3,
                                          "radius": 0.02, "phase_deg": 40.0}]}, "gear1"),
    "misalignment (2x force and moment)": ({"misalignment": [
        {"coupling": "motor", "parallel_offset": 1e-4, "angular_offset": 1e-3,
         "phase_deg": 10.0}]}, "gear1"),
    "misalignment (moment only)": ({"misalignment": [
        {"coupling": "load", "angular_offset": 1e-3, "phase_deg": 10.0}]}, "gear4"),
    "bow": ({"bow": [BOW]}, "gear4"),
}


def _timoshenko(**tables):
    """The testbed with ``tables``, every shaft Timoshenko (the beams' theory)."""
    d = gearbox_to_dict(testbed())
    d.update(tables)
    d["shafts"] = [{**s, "shaft_theory": "timoshenko"} for s in d["shafts"]]
    return gearbox_from_dict(d)


def _line(gb, model, elements, gear):
    """A gear's complex line (2,) of the first rotor excitation at mean mesh stiffness."""
    from models.exudyn.rotor_loads import rotor_force_vector

    h = _built(gb, model, elements)
    M, K, C, keep = _matrices(h)
    nu = h.info["rotor_loads"][0]["frequency_hz"]
    w = 2 * np.pi * nu
    z = np.zeros(K.shape[0])
    F = rotor_force_vector(h, 0.0, z) - 1j * rotor_force_vector(h, 0.25 / nu, z)
    X = np.zeros(K.shape[0], complex)
    X[keep] = np.linalg.solve((K - w * w * M + 1j * w * C)[np.ix_(keep, keep)], F[keep])
    ty, tz = h.gear_translation_terms[gear]
    return np.array([h.row(ty) @ X, h.row(tz) @ X])


def _amm_line(gb, gear, modes=3, conjugate=False):
    amm = build_amm(gb, modes, fix_motor=motor_held(gb), gyroscopic=False)
    exc = amm_rotor_forces(amm)[0]
    F = np.conj(exc.force) if conjugate else exc.force
    w = 2 * np.pi * exc.frequency_hz
    return amm.gear_translation_rows(gear) @ np.linalg.solve(
        amm.K_mean - w * w * amm.M + 1j * w * amm.C, F)


@pytest.mark.parametrize("kind,model", [(k, "beam") for k in KINDS]
                         + [("misalignment (moment only)", "ancf")])
def test_each_rotor_excitation_line_on_beams_against_amm(kind, model):
    """The complex line (x1; x2 for misalignment) of a station unbalance between nodes
    (shared linearly), a misalignment's 2x force and moment, a moment alone, and a bow, at
    mean mesh stiffness, 32 elements, against the Timoshenko AMM: within 1.5 x the
    refinement error |u_16 - u_32| / 3 + the AMM's basis error (3 against 5 functions;
    1.6e-3 for the bow's least-squares fit).  Measured: 1.5e-3 (limit 2.3e-3), 1.5e-5
    (2.2e-4), 2.0e-5 (1.8e-4), 8.5e-4 (2.8e-3).  Negative control: the AMM's force turning
    the other way."""
    tables, gear = KINDS[kind]
    gb = _timoshenko(**tables)
    y_amm = _amm_line(gb, gear)
    basis = _rel(_amm_line(gb, gear, 5), y_amm)
    y16, y32 = (_line(gb, model, n, gear) for n in (16, 32))
    tol = 1.5 * _rel(y16, y32) / 3 + basis
    err = _rel(y32, y_amm)
    print(f"{kind} on {model}: line vs AMM {err:.2e} (limit {tol:.2e})")
    assert err < tol
    assert _rel(y32, _amm_line(gb, gear, conjugate=True)) > tol


def _bow_static(gb, model, elements, flip_z=False):
    """The output shaft's nodal (y, z) deflection (2, n_nodes) under the bow's force at
    t = 0 on the model without meshes (each shaft on its bearings alone), and x (n_nodes,)."""
    from models.exudyn.rotor_loads import rotor_force_vector

    h = _built(gb, model, elements)
    _, K, _, keep = _matrices(h)
    W = h.mesh_deflection_rows()
    K0 = K - W.T @ (np.array([law.k_mean for law in h.mesh_laws])[:, None] * W)
    f = rotor_force_vector(h, 0.0, np.zeros(K.shape[0]))
    beam = h.info["beams"]["output"]
    pm = h.info["point_map"].coordinates
    if flip_z:  # the z plane's moments with the wrong sign (ry read as +psi_z)
        for node in beam.nodes:
            f[h.coordinate(node, pm["ry"][0])] *= -1
    u = np.zeros(K.shape[0])
    # the intermediate shaft turns freely without its meshes: least squares
    u[keep] = np.linalg.lstsq(K0[np.ix_(keep, keep)], f[keep], rcond=None)[0]
    uy = [u[h.coordinate(node, pm["y"][0])] for node in beam.nodes]
    uz = [u[h.coordinate(node, pm["z"][0])] for node in beam.nodes]
    return np.array([uy, uz]), np.asarray(beam.x)


def test_bow_static_shape_is_the_bow_less_its_line_through_the_bearings():
    """A shaft bent ``delta sin(pi x / L)`` on its two bearings alone (meshes removed)
    rests in its bow shape less the bow's straight line through the bearings (its bearing
    forces vanish: the bow's force is self-equilibrated), in the bow's plane at phase_deg
    from +Y.  Beam and ANCF at 8 and 16 elements: measured 1.3 % and 0.33 % of the bow
    (l_e^2); at 16 elements within 1.5 x 1/3 of the 8-16 difference.  Negative control:
    the z plane's moments with the sign of the wrong section rotation."""
    gb = _with(bow=[BOW])
    sh = gb.shaft("output")
    a1, a2 = (b.position for b in gb.bearings if b.shaft == "output")

    def closed_form(x):
        wb = lambda s: BOW["amplitude"] * np.sin(np.pi * s / sh.length)  # noqa: E731
        shape = wb(x) - (wb(a1) + (wb(a2) - wb(a1)) * (x - a1) / (a2 - a1))
        phi = np.radians(BOW["phase_deg"])
        return np.array([np.cos(phi) * shape, np.sin(phi) * shape])

    for model in ("beam", "ancf"):
        (u8, x8), (u16, x16) = (_bow_static(gb, model, n) for n in (8, 16))
        err8 = _rel(u8, closed_form(x8))
        err16 = _rel(u16, closed_form(x16))
        # the 8-element nodes are 16-element nodes: the difference there
        common = np.searchsorted(x16, x8)
        tol = 1.5 * _rel(u8, u16[:, common]) / 3
        print(f"{model}: bow static shape vs closed form {err8:.2e} (8), {err16:.2e} (16); "
              f"limit {tol:.2e}")
        assert err16 < tol
        u_bad, _ = _bow_static(gb, model, 16, flip_z=True)
        assert _rel(u_bad, closed_form(x16)) > tol


@pytest.mark.slow
def test_beam_unbalance_simulated_x1_line_against_amm_harmonic_transfer():
    """The beam model (8 elements per shaft, the Python mesh law with its stiffness
    variation) integrated by Exudyn: the unbalance's x1 line of gear 1 (complex y, z)
    against the AMM's harmonic transfer (Timoshenko shafts, the variation included).  Two
    runs from the static deflection, one with the unbalance and started on the beam's
    x1 state at mean stiffness: their difference is the x1 response (linear in contact),
    over 1 / 5.7 s (whole periods of 28.5 Hz and of every sideband nu + n f0, as in
    tests/test_rotor_exudyn.py).  Limit: 1.5 x the beam's refinement error at 8 elements
    (4/3 |u_8 - u_16|, 2.5 %; measured 2.4 %) + 1e-5 (twice the generalized-alpha period
    error at 28.5 Hz) + the AMM's basis error.  About 15 s.  Negative controls: the mass
    doubled in the AMM only; the AMM's force turning the other way."""
    from floquet.forced import harmonic_transfer
    from floquet.modal import Outputs
    from models.exudyn import simulate_exudyn, static_initial_state

    gb = _with(unbalance=[UNBALANCE])

    def predicted(g, conjugate=False):
        amm = build_amm(g, 3, fix_motor=motor_held(g), gyroscopic=False,
                        shaft_theory="timoshenko")
        exc = amm_rotor_forces(amm)[0]
        F = np.conj(exc.force) if conjugate else exc.force
        n = amm.n
        state = Outputs.from_rows(tuple(f"s{i}" for i in range(2 * n)), {0: np.eye(2 * n)},
                                  np.zeros(2 * n, int), ("",) * (2 * n))
        G = harmonic_transfer(amm.to_periodic_system(n_harmonics=40),
                              np.stack([F.real, F.imag], 1), state, [exc.frequency_hz], [0])
        return amm.gear_translation_rows("gear1") @ (G[0, 0][:n, 0] + 1j * G[0, 0][:n, 1])

    y8, X, h = _beam_x1(gb, "beam", 8)
    y16 = _beam_x1(gb, "beam", 16)[0]
    nu = h.info["rotor_loads"][0]["frequency_hz"]
    hs = _built(gb, "beam", 8, mesh_function="python")
    qs = np.asarray(static_initial_state(hs), float)
    start = (qs + X.real, (2j * np.pi * nu * X).real)
    fs, T = 5700.0, 1 / 5.7
    runs = [simulate_exudyn(g, "beam", duration=T + 3 / fs, sample_rate_hz=fs,
                            elements_per_shaft=8, initial_state=s)
            for g, s in ((gb, start), (testbed(), (qs, np.zeros_like(qs))))]
    t = runs[0].t
    k0, m = 1, int(round(T * fs))
    assert np.allclose(np.diff(t[k0:k0 + m + 1]), 1 / fs, rtol=1e-6)
    dx = (runs[0].gear_translation["gear1"] - runs[1].gear_translation["gear1"])[k0:k0 + m]
    amp = 2 * (np.exp(-2j * np.pi * nu * t[k0:k0 + m]) @ dx) / m
    pred = predicted(gb)
    tol = 1.5 * 4 / 3 * _rel(y8, y16) + 1e-5 + _rel(_amm_x1(gb, 5), _amm_x1(gb))
    err = _rel(amp, pred)
    print(f"simulated beam x1 line vs AMM harmonic transfer {err:.2e} (limit {tol:.2e}); "
          f"vs the beam's own x1 at mean stiffness {_rel(amp, y8):.2e}")
    assert err < tol, (amp, pred)
    assert _rel(amp, predicted(_with(unbalance=[{**UNBALANCE, "mass": 4e-3}]))) > tol
    assert _rel(amp, predicted(gb, conjugate=True)) > tol


def test_moments_keep_their_housing_direction_on_wound_up_nodes():
    """A global moment M on a node turned by the static wind-up (0.04 rad) and small
    tilts does the virtual work ``M . dtheta`` on each rigid rotation ``dtheta``: the beam
    node's Tait-Bryan angles (dtheta of each angle from Exudyn's own rotation matrix, by
    central differences, error ~1e-9) and the ANCF node's slopes (``Q . dq = M . dtheta +
    (dtheta . r_x)(r_x . M)``, the second-order term of tilted sections).  Negative
    control: the small-rotation rows (the moment turned with the wind-up) miss by ~0.04
    |M|."""
    from exudyn.rigidBodyUtilities import RotXYZ2RotationMatrix

    from models.exudyn.rotor_loads import moment_generalized_forces

    psi = np.array([0.04, 2e-3, -1.5e-3])
    M = np.array([0.0, 3.0, -2.0])
    # beam: NodeRigidBodyRxyz, coordinates 3..5 the angles, 4, 5 hold (M_y, M_z)
    f = np.zeros(6)
    f[4:6] = M[1:]
    q = np.concatenate([np.zeros(3), psi])
    Q = moment_generalized_forces("beam", f, q, np.array([0]))
    R = np.asarray(RotXYZ2RotationMatrix(psi))
    h = 1e-5
    for k in (1, 2):
        e = np.zeros(3)
        e[k] = h
        dR = (np.asarray(RotXYZ2RotationMatrix(psi + e))
              - np.asarray(RotXYZ2RotationMatrix(psi - e))) / (2 * h)
        W = dR @ R.T  # skew: the angular velocity per unit angle rate
        dtheta = np.array([W[2, 1], W[0, 2], W[1, 0]])
        assert abs(Q[3 + k] - M @ dtheta) < 1e-8 * np.linalg.norm(M)
        assert abs(f[3 + k] - M @ dtheta) > 1e-2 * np.linalg.norm(M)  # small rotations
    # ANCF: NodePointSlope23, slopes r_y (3..5) and r_z (6..8); 6 and 3 hold M_y, -M_z
    theta = np.array([0.04, 2e-3, -1.5e-3])
    a = np.linalg.norm(theta)
    kx = np.array([[0, -theta[2], theta[1]], [theta[2], 0, -theta[0]],
                   [-theta[1], theta[0], 0]]) / a
    R = np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx
    ref = np.array([[0.0, 0, 0, 0, 1, 0, 0, 0, 1]])
    q = np.zeros(9)
    q[3:6], q[6:9] = R[:, 1] - ref[0, 3:6], R[:, 2] - ref[0, 6:9]
    f = np.zeros(9)
    f[6], f[3] = M[1], -M[2]
    Q = moment_generalized_forces("ancf", f, q, np.array([0]), ref)
    rx = R[:, 0]
    for dtheta in np.eye(3)[1:]:
        dq = np.zeros(9)
        dq[3:6], dq[6:9] = np.cross(dtheta, R[:, 1]), np.cross(dtheta, R[:, 2])
        second = (dtheta @ rx) * (rx @ M)
        assert abs(Q @ dq - (M @ dtheta + second)) < 1e-12
        assert abs(second) < 1e-2 * np.linalg.norm(M)
        assert abs(f @ dq - M @ dtheta) > 1e-2 * np.linalg.norm(M)  # small rotations
