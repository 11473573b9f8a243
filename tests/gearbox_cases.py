"""Small gearbox descriptions for physics tests (plain dicts -> checked Gearbox)."""

from __future__ import annotations

import copy

from models import gearbox_from_dict

STEEL = {"density": 7850.0, "youngs_modulus": 2.1e11, "poissons_ratio": 0.3}


def single_pair_dict(
    *,
    length=0.2,
    diameter=0.03,
    bearing_k=1e8,
    bearings=(0.02, 0.18),
    gear_pos=0.1,
    teeth=(20, 40),
    module=0.003,
    mesh_k=2e8,
    coupling_k=1000.0,
    inertia=(0.01, 0.02),
    load_torque=0.0,
    gear_props=None,
) -> dict:
    """A single spur pair: motor -> shaft a (gear 'p') -> mesh -> shaft b (gear 'g') -> load."""
    d = {
        "name": "single pair",
        "operating": {"speed_rpm": 1200.0},
        "motor": {"inertia": inertia[0], "shaft": "a", "position": 0.0,
                  "coupling_stiffness": coupling_k},
        "load": {"inertia": inertia[1], "shaft": "b", "position": length,
                 "coupling_stiffness": coupling_k, "torque": load_torque},
        "shafts": [
            {"name": "a", "length": length, "diameter": diameter, **STEEL},
            {"name": "b", "length": length, "diameter": diameter, **STEEL},
        ],
        "bearings": [
            {"shaft": s, "position": x, "stiffness_y": bearing_k, "stiffness_z": bearing_k}
            for s in ("a", "b")
            for x in bearings
        ],
        "gears": [
            {"name": "p", "shaft": "a", "position": gear_pos, "teeth": teeth[0],
             "module": module, "face_width": 0.02, "pressure_angle_deg": 20.0},
            {"name": "g", "shaft": "b", "position": gear_pos, "teeth": teeth[1],
             "module": module, "face_width": 0.02, "pressure_angle_deg": 20.0},
        ],
        "meshes": [
            {"name": "m", "driver": "p", "driven": "g",
             "stiffness": {"model": "constant", "mean": mesh_k}},
        ],
    }
    if gear_props:
        for g, props in zip(d["gears"], gear_props, strict=True):
            g.update(props)
    return copy.deepcopy(d)


def single_pair(**kw):
    return gearbox_from_dict(single_pair_dict(**kw))


def rigid_translation(amm, shaft: str, plane: str):
    """AMM coordinates (n,) of a rigid unit translation of one shaft in one bending plane,
    built from its Ritz basis by least squares on a grid and checked to be rigid (1e-12)."""
    import numpy as np

    basis = amm.bases[shaft]
    xs = np.linspace(0.0, basis.length, 41)
    phi = basis.evaluate(xs, 0)
    a, *_ = np.linalg.lstsq(phi, np.ones_like(xs), rcond=None)
    assert np.max(np.abs(phi @ a - 1.0)) < 1e-12  # an exact rigid translation
    x = np.zeros(amm.n)
    x[[amm.index(f"{shaft}.{plane}.{k}") for k in range(basis.n_functions)]] = a
    return x


def two_dof_periodic_system(T=1 / 23.0, c_scale=1.0):
    """2-DOF system with a strong, phase-shifted stiffness variation (harmonics 1, 2): the
    small test case of the Floquet modal and forced-response tests."""
    import numpy as np

    from floquet import PeriodicSystem

    M = np.diag([1.0, 2.0])
    K0 = np.array([[3e4, -1e4], [-1e4, 2e4]])
    C = c_scale * np.array([[4.0, -1.0], [-1.0, 3.0]])
    K1 = np.array([[3e3, -1e3], [-1e3, 1e3]]) * (1 + 0.5j)
    K2 = np.array([[1e3, 0.0], [0.0, 5e2]])
    return PeriodicSystem.from_harmonics(M, C, {0: K0, 1: K1, 2: K2}, T)


def without_damping(gb, *, bearings=True, couplings=True, shafts=False, meshes=False):
    """``gb`` with the chosen damping sources set to zero (bearings: ``damping_y/z``;
    couplings: motor and load ``coupling_damping``; shafts: ``torsional_damping``; meshes:
    ``damping_ratio``).  Default: only the shafts' torsional and the mesh damping left."""
    from models import with_value

    if bearings:
        for i in range(len(gb.bearings)):
            gb = with_value(gb, f"bearings[{i}].damping_y", 0.0)
            gb = with_value(gb, f"bearings[{i}].damping_z", 0.0)
    if couplings:
        gb = with_value(gb, "motor.coupling_damping", 0.0)
        gb = with_value(gb, "load.coupling_damping", 0.0)
    if shafts:
        for i in range(len(gb.shafts)):
            gb = with_value(gb, f"shafts[{i}].torsional_damping", 0.0)
    if meshes:
        for i in range(len(gb.meshes)):
            gb = with_value(gb, f"meshes[{i}].damping_ratio", 0.0)
    return gb
