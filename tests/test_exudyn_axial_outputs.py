"""Exudyn simulate's axial outputs on a helical description (``<gear>.x``,
``<bearing>.force_x``): the modal model's time response against the AMM's, the limit from
Exudyn's step error (Richardson, h vs h/2); the beam model's thrust against the closed form
F_x = -sin(beta_b) F_normal; each with a negative control."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import gearbox_from_dict, load_gearbox
from models.core.helical import base_helix_angle
from models.description.schema import gearbox_to_dict
from models.exudyn.build import simulate_exudyn
from validation.amm.model import build_amm
from validation.amm.simulate import simulate
from validation.analyses import simulate_data
from validation.bench.helical import HELICAL_EXAMPLE
from validation.suite.cases.v9_helical_exudyn import exudyn_variant

STEP, DURATION = 12.5e-6, 0.005
CHANNELS = (("gear_axial", "gear1"), ("gear_axial", "gear4"),
            ("bearing_force_x", "input-motor-side"), ("bearing_force_x", "output-a"))


def _ratios(gb_exudyn):
    """Per channel: RMS(Exudyn(h) - AMM) / (2 * 4/3 RMS(Exudyn(h) - Exudyn(h/2))) over the
    second half of the record (the Richardson bound of Exudyn's step error)."""
    gb = load_gearbox(HELICAL_EXAMPLE)
    runs = [simulate_exudyn(gb_exudyn, model="modal", duration=DURATION, modes_per_plane=3,
                            basis="modes", step=hh, mesh_function="python")
            for hh in (STEP, STEP / 2)]
    amm = build_amm(gb, 3, "modes", fix_motor=True)
    sa = simulate(amm, DURATION, dt_out=float(runs[0]["t"][1] - runs[0]["t"][0]), rtol=1e-9)
    ref = {"gear_axial": {g: sa.x @ amm.gear_axial_row(g) for g in ("gear1", "gear4")},
           "bearing_force_x": {}}
    for i, b in enumerate(gb.bearings):
        if b.axial_stiffness:
            ka, ca = amm.bearing_axial_force_rows(i)
            ref["bearing_force_x"][b.name] = (sa.x @ ka.T + sa.v @ ca.T)[:, 0]
    n = min(len(runs[0]["t"]), len(runs[1]["t"]), len(sa.t))
    half = slice(n // 2, n)
    out = {}
    for key, name in CHANNELS:
        a, a2, b = (runs[0][key][name][half], runs[1][key][name][half],
                    ref[key][name][:n][half])
        e = math.sqrt(float(np.mean((a - b) ** 2)))
        est = 4.0 / 3.0 * math.sqrt(float(np.mean((a - a2) ** 2)))
        out[f"{name}.{key}"] = e / (2 * est)
    return out


@pytest.mark.slow
def test_modal_axial_outputs_equal_the_amm_to_the_step_error():
    d = gearbox_to_dict(load_gearbox(HELICAL_EXAMPLE))
    r = _ratios(gearbox_from_dict(d))
    assert max(r.values()) < 1.0, r
    # negative control: stage 1's hands flipped in the Exudyn model only reverses its thrust
    bad = _ratios(gearbox_from_dict(exudyn_variant(d, flip_stage1_hands=True)))
    assert bad["input-motor-side.bearing_force_x"] > 100.0, bad


def test_beam_thrust_is_sin_beta_b_times_the_normal_force():
    # the AMM's signal names on --model exudyn-beam; closed form (H15's AMM check): the
    # motor turns in the negative sense, gear1 right-handed: thrust -sin(beta_b) F_normal
    gb = load_gearbox(HELICAL_EXAMPLE)
    s = simulate_data(gb, model="exudyn-beam", duration=0.004, elements_per_shaft=4)["signals"]
    assert {"gear1.x", "gear4.x", "input-motor-side.force_x", "output-a.force_x"} <= set(s)
    fx, fn = s["input-motor-side.force_x"], s["stage1.force"]
    ratio = fx.mean() / (fn.mean() * math.sin(base_helix_angle(gb, 0)))
    ripple = fx.std() / abs(fx.mean())
    assert abs(ratio + 1.0) < max(3 * ripple, 1e-3), (ratio, ripple)
    # the gear moves with its thrust bearing: x = F_x / k_a to the shaft's axial
    # flexibility (beam, EA finite) and the ripple
    ka = next(b.axial_stiffness for b in gb.bearings if b.name == "input-motor-side")
    assert abs(s["gear1.x"].mean() / (fx.mean() / ka) - 1.0) < 0.5
    # negative control: the spur reading (thrust = 0) is refuted by the thrust itself
    assert abs(fx.mean()) > 0.1 * abs(fn.mean()) * math.sin(base_helix_angle(gb, 0))
