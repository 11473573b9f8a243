"""The beam model's static start is its own equilibrium (V3's free-line cause).

The linear static solution gives beam nodes small rotation vectors; Exudyn's
``NodeRigidBodyRxyz`` parameters are Tait-Bryan angles, so with the shafts' static wind-up
(0.01-0.04 rad on the testbed) the tilts taken as parameters are turned by the wind-up
angle: the start is off the equilibrium and a simulation starts with a free vibration that
moved V3's weak free lines by -3 to +28 dB.
"""

import numpy as np
import pytest

pytest.importorskip("exudyn")

from models.exudyn.build import (
    build_exudyn_gearbox,
    new_system,
    solve_static_state,
    static_initial_state,
)
from models.exudyn.shafts import finite_rotation_parameters  # noqa: E402
from models.testbed import testbed  # noqa: E402


def test_finite_rotation_parameters_closed_form():
    """Tait-Bryan angles of R = exp([0, ty, tz]^) Rx(tx), against scipy's rotations (an
    independent implementation of the same kinematics): Exudyn's convention is
    R = Rx(psi0) Ry(psi1) Rz(psi2) (intrinsic 'XYZ')."""
    from scipy.spatial.transform import Rotation

    class _Handle:  # one beam node at coordinates 0..5
        shaft_nodes = {"s": [0]}

        @staticmethod
        def coordinate(node, c=0):
            return 6 * node + c

    tx, ty, tz = 0.04, 2e-4, -6e-5
    q = np.array([1e-6, 2e-6, 3e-6, tx, ty, tz])
    got = finite_rotation_parameters(_Handle, q)
    assert np.array_equal(got[:4], q[:4])  # translations and the torsion angle kept
    want = Rotation.from_rotvec([0.0, ty, tz]) * Rotation.from_rotvec([tx, 0.0, 0.0])
    err = (Rotation.from_euler("XYZ", got[3:]).inv() * want).magnitude()
    assert err <= (ty ** 2 + tz ** 2), err  # second order in the tilts
    # negative control: the linear state taken as angles is off by ~ wind-up x tilt
    bad = (Rotation.from_euler("XYZ", q[3:]).inv() * want).magnitude()
    assert bad > 0.5 * tx * np.hypot(ty, tz) > 100 * err


def test_beam_static_start_is_the_equilibrium():
    """Exudyn's nonlinear static solver, started from :func:`static_initial_state`, moves
    the beam coordinates by less than 2 % of what it moves them from the linear state taken
    as Tait-Bryan angles (measured 0.9 %: the rest is second order, e.g. the torque's
    coupling of the bending planes); the mesh deflections are unchanged (the linear start's
    values, checked against the AMM elsewhere) and the wind-up rotation was what mattered
    (negative control: without the mapping the tilts are off by ~ wind-up x tilt)."""
    import models.exudyn.static as eb

    gb = testbed()
    SC, mbs = new_system()
    h = build_exudyn_gearbox(mbs, gb, shafts="beam", mesh_function="symbolic",
                             elements_per_shaft=4, sensors=False)
    mbs.Assemble()
    q_map = static_initial_state(h)
    keep = eb.finite_rotation_parameters
    try:
        eb.finite_rotation_parameters = lambda handle, q: np.array(q, float)
        q_lin = static_initial_state(h)
    finally:
        eb.finite_rotation_parameters = keep
    h.set_initial_state(q_map)
    q_eq = solve_static_state(h)
    tilt = [h.coordinate(n, c) for ns in h.shaft_nodes.values() for n in ns for c in (4, 5)]
    off_lin = np.abs(q_eq - q_lin)[tilt].max()
    off_map = np.abs(q_eq - q_map)[tilt].max()
    wind = max(abs(q_lin[h.coordinate(n, 3)]) for ns in h.shaft_nodes.values() for n in ns)
    tilts = np.abs(q_lin[tilt]).max()
    assert off_lin > 0.3 * wind * tilts  # the old start's offset: wind-up x tilt
    assert off_map < 0.02 * off_lin, (off_map, off_lin)
    np.testing.assert_allclose(h.mesh_deflections(q_map), h.mesh_deflections(q_lin),
                               rtol=1e-12)
