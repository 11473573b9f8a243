"""The ``info`` figures of a description with planetary stages (exact kinematics).

Same keys as :func:`validation.cli.info.info_data` for the shafts and the parallel meshes,
plus ``planetary``: per stage every member speed, the planet spin (absolute and relative to
the carrier), the mesh frequency, the planet-pass frequency, the characteristic tooth-fault
frequencies (:mod:`models.gears.planetary_kinematics`), the contact ratios and the mesh phases
(:mod:`models.gears.planetary_phasing`).  ``fundamental_hz`` is the exact common fundamental of
every mesh frequency and every carrier frequency (the rotating carrier modulates what a fixed
transducer sees), ``fundamental_of_motor`` the same as an exact fraction of the motor speed.
"""

from __future__ import annotations

import math
from fractions import Fraction

from models.gears.derived import mesh_mean_stiffness
from models.gears.geometry import contact_ratio, motor_hz
from models.gears.planetary_faults import fault_period_cycles, stage_fault_targets
from models.gears.planetary_kinematics import frequency_gcd, train_speed_ratios
from models.gears.planetary_phasing import (
    planetary_mesh_geometry,
    ring_planet_phases,
    sun_planet_phases,
    sun_ring_phase,
)
from models.gears.transmission_error import describe_faults

__all__ = ["planetary_info_data", "planetary_info_lines"]


def _stage_data(st, kin, f_motor: float) -> dict:
    sun_drives = kin.input_member == "sun"
    geo = planetary_mesh_geometry(st, sun_drives)
    psi = st.positions_rad()
    psi = psi - psi[0]
    hz = {key: float(getattr(kin, key)) * f_motor for key in (
        "sun", "ring", "carrier", "planet", "planet_relative", "mesh", "planet_pass",
        "sun_fault", "planet_fault", "planet_fault_both", "ring_fault")}
    return {
        "name": st.name,
        "held": st.held,
        "input_member": kin.input_member,
        "planets": st.planet_count,
        "planet_positions_deg": list(st.positions_deg()),
        "speeds_hz": {"sun": hz["sun"], "ring": hz["ring"], "carrier": hz["carrier"],
                      "planet": hz["planet"], "planet_relative_to_carrier":
                      hz["planet_relative"]},
        "speed_orders": {k: str(getattr(kin, k)) for k in (
            "sun", "ring", "carrier", "planet", "planet_relative", "mesh", "planet_pass")},
        "mesh_frequency_hz": hz["mesh"],
        "planet_pass_hz": hz["planet_pass"],
        "fault_frequencies_hz": {"sun": hz["sun_fault"], "planet": hz["planet_fault"],
                                 "planet_both_meshes": hz["planet_fault_both"],
                                 "ring": hz["ring_fault"]},
        "contact_ratios": {"sun": st.sun_mesh.contact_ratio or geo.contact_ratio_sun,
                           "ring": st.ring_mesh.contact_ratio or geo.contact_ratio_ring},
        "centre_distance_m": geo.centre_distance,
        "sun_planet_phases": [float(v) for v in sun_planet_phases(st.sun.teeth, psi)],
        "ring_planet_phases": [float(v) for v in ring_planet_phases(st.ring.teeth, psi)],
        "sun_ring_phase": sun_ring_phase(st, sun_drives),
    }


def planetary_info_data(gb) -> dict:
    """The ``info`` figures of ``gb`` (with ``planetary`` stages) as a JSON-ready dict.

    Returns
    -------
    dict
        ``name``, ``speed_rpm``; ``shafts``, ``shaft_speeds_hz`` (Hz, magnitudes);
        ``meshes`` (parallel ones), ``mesh_frequencies_hz``, ``mesh_harmonics``,
        ``contact_ratios``, ``mean_mesh_stiffness_n_per_m``; ``fundamental_hz`` (Hz),
        ``fundamental_of_motor`` (exact fraction, text), ``period_s``; ``overall_ratio`` and
        ``overall_ratio_exact`` (load shaft speed / motor speed); ``planetary`` (one dict
        per stage, Hz and cycles); ``faults``; ``fault_fundamental_hz`` (Hz, the faulted
        gearbox's exact common fundamental) and ``mesh_period_cycles`` (parallel mesh cycles
        per that period; each stage's ``fault_period_mesh_cycles``).
    """
    ratio, stages = train_speed_ratios(gb)
    f = motor_hz(gb, None)
    gear = {g.name: g for g in gb.gears}
    orders = {m.name: abs(ratio[gear[m.driver].shaft]) * gear[m.driver].teeth
              for m in gb.meshes}
    all_orders = list(orders.values())
    for kin in stages:
        all_orders += [kin.mesh, kin.carrier - kin.ring]
    f0 = frequency_gcd(all_orders)
    d = {
        "name": gb.name,
        "speed_rpm": gb.operating.speed_rpm,
        "shafts": [s.name for s in gb.shafts],
        "shaft_speeds_hz": [abs(float(ratio[s.name])) * f for s in gb.shafts],
        "meshes": [m.name for m in gb.meshes],
        "mesh_frequencies_hz": [float(orders[m.name]) * f for m in gb.meshes],
        "mesh_harmonics": [int(orders[m.name] / f0) for m in gb.meshes],
        "fundamental_hz": float(f0) * f,
        "fundamental_of_motor": str(f0),
        "period_s": 1.0 / (float(f0) * f) if f > 0 else math.inf,
        "contact_ratios": [contact_ratio(gb, i) for i in range(len(gb.meshes))],
        "mean_mesh_stiffness_n_per_m": [mesh_mean_stiffness(gb, i)
                                        for i in range(len(gb.meshes))],
        "planetary": [_stage_data(st, kin, f) for st, kin in zip(gb.planetary, stages,
                                                                  strict=True)],
        "faults": describe_faults(gb),
        "fault_fundamental_hz": float(f0) * f,
        "mesh_period_cycles": [1] * len(gb.meshes),
    }
    for item, kin in zip(d["planetary"], stages, strict=True):
        item["mesh_harmonic"] = int(kin.mesh / f0)
    d["overall_ratio"] = float(abs(ratio[gb.load.shaft]))
    d["overall_ratio_exact"] = str(abs(Fraction(ratio[gb.load.shaft])))
    if gb.faults:
        _fault_period(gb, d, orders, ratio, stages, f)
    return d


def _fault_period(gb, d: dict, orders: dict, ratio: dict, stages, f_motor: float) -> None:
    """The faulted gearbox's exact period into ``d``: the common fundamental of the parallel
    mesh frequencies, every stage's mesh frequency over its fault period ``L`` (the lcm of
    the faulted members' teeth, :func:`models.gears.planetary_faults.fault_period_cycles`),
    the carrier frequencies and the faulty parallel gears' revolutions."""
    targets = stage_fault_targets(gb)
    gear = {g.name: g for g in gb.gears}
    fault_orders = list(orders.values())
    for f in gb.faults:
        if f.gear not in targets:
            fault_orders.append(abs(ratio[gear[f.gear].shaft]))
    for i, kin in enumerate(stages):
        fault_orders += [kin.mesh / fault_period_cycles(gb, i), kin.carrier - kin.ring]
    f0 = frequency_gcd(fault_orders)
    d["fault_fundamental_hz"] = float(f0) * f_motor
    d["mesh_period_cycles"] = [int(orders[m.name] / f0) for m in gb.meshes]
    for item, kin in zip(d["planetary"], stages, strict=True):
        item["fault_period_mesh_cycles"] = int(kin.mesh / f0)


def planetary_info_lines(d: dict) -> list[str]:
    """Text lines of the ``planetary`` part of :func:`planetary_info_data`."""
    lines = []
    for s in d.get("planetary", []):
        v = s["speeds_hz"]
        lines.append(f"  planetary {s['name']} ({s['planets']} planets at "
                     f"{', '.join(f'{a:g}' for a in s['planet_positions_deg'])} deg, "
                     f"{s['held']} held, input {s['input_member']})")
        lines.append(f"    speeds: sun {v['sun']:.4f} Hz, ring {v['ring']:.4f} Hz, carrier "
                     f"{v['carrier']:.4f} Hz, planet {v['planet']:.4f} Hz "
                     f"({v['planet_relative_to_carrier']:.4f} Hz relative to the carrier)")
        lines.append(f"    mesh {s['mesh_frequency_hz']:.4f} Hz (harmonic "
                     f"{s['mesh_harmonic']}), planet-pass {s['planet_pass_hz']:.4f} Hz, "
                     f"contact ratios sun {s['contact_ratios']['sun']:.4f} ring "
                     f"{s['contact_ratios']['ring']:.4f}")
        ff = s["fault_frequencies_hz"]
        lines.append(f"    tooth-fault frequencies: sun {ff['sun']:.4f} Hz, planet "
                     f"{ff['planet']:.4f} Hz ({ff['planet_both_meshes']:.4f} Hz on both "
                     f"meshes), ring {ff['ring']:.4f} Hz")
        lines.append("    mesh phases (cycles): sun-planet " + ", ".join(
            f"{p:.4f}" for p in s["sun_planet_phases"]) + "; ring-planet " + ", ".join(
            f"{p:.4f}" for p in s["ring_planet_phases"])
            + f"; sun-ring {s['sun_ring_phase']:.4f}")
    if "overall_ratio" in d:
        lines.append(f"  load / motor speed {d['overall_ratio']:.5g} ({d['overall_ratio_exact']}), "
                     f"common fundamental = motor x {d['fundamental_of_motor']}, period "
                     f"{d['period_s']:.6g} s")
    return lines
