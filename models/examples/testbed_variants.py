"""Testbed variants: other teeth counts and another bearing layout, modal shafts.

Variant A changes the teeth counts of stage 2 (48/64 -> 40/72, a lower mesh frequency and a
different common fundamental) with ``models.with_value``; variant B keeps the teeth but moves
the intermediate shaft's bearings inwards and makes them softer with
``dataclasses.replace``.  Each variant is built into its own Exudyn system next to the
user's own item (a torsional absorber: a small inertia on a spring-damper tied to the
motor-side gear), then the script prints mesh frequencies, the lowest natural frequencies
(of the gearbox alone, mean mesh stiffness) and a short 1710 rpm run with the symbolic (C++)
mesh function from the static state.
"""

import dataclasses

import exudyn as exu
import exudyn.itemInterface as eii  # noqa: N813
import numpy as np

from models import testbed, with_value
from models.exudyn.build import (
    build_exudyn_gearbox,
    exudyn_natural_frequencies,
    static_initial_state,
)


def variants():
    """The two variant descriptions (checked ``Gearbox`` objects)."""
    base = testbed()
    a = with_value(with_value(base, "gears.gear3.teeth", 40), "gears.gear4.teeth", 72)
    bearings = []
    for b in base.bearings:
        if b.shaft == "intermediate":
            x = 0.06 if b.position < 0.15 else 0.24
            b = dataclasses.replace(b, position=x, stiffness_y=5e7, stiffness_z=5e7)
        bearings.append(b)
    bb = dataclasses.replace(base, name="testbed, inner bearings", bearings=tuple(bearings))
    return {"teeth 40/72": a, "inner soft bearings": bb}


def run(gb, duration=0.01):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    h = build_exudyn_gearbox(mbs, gb, shafts="modal", mesh_function="symbolic")
    # the user's own item: a torsional absorber (1e-4 kg m^2, tuned near 900 Hz) on gear1
    gear1 = h.gear_nodes["gear1"]
    absorber = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0],
                                               initialCoordinates=[0.0],
                                               initialCoordinates_t=[0.0],
                                               numberOfODE2Coordinates=1))
    mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[absorber], massMatrix=np.array([[1e-4]])))
    ma = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=absorber, coordinate=0))
    mg = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gear1, coordinate=0))
    k_abs = 1e-4 * (2 * np.pi * 900.0) ** 2
    mbs.AddObject(eii.CoordinateSpringDamper(markerNumbers=[mg, ma], stiffness=k_abs,
                                             damping=0.02))
    mbs.Assemble()

    h.set_initial_state(static_initial_state(h))
    sim = exu.SimulationSettings()
    sim.timeIntegration.endTime = duration
    sim.timeIntegration.numberOfSteps = int(round(duration / 1e-5))
    sim.timeIntegration.verboseMode = 0
    sim.timeIntegration.newton.absoluteTolerance = 1e-4
    sim.solution.file.write = False
    sim.solution.sensors.writePeriod = 5e-5
    mbs.SolveDynamic(sim, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    return h, h.outputs()


def main():
    results = {}
    for name, gb in variants().items():
        h, out = run(gb)
        w = out["gear_angular_velocity"]["gear2"]
        u = out["mesh_deflection"]
        print(f"{name}: mesh frequencies (Hz)",
              {k: round(v, 1) for k, v in h.mesh_frequencies_hz.items()},
              f"fundamental {h.fundamental_hz:.1f} Hz")
        f = exudyn_natural_frequencies(gb, "modal", fix_motor=True)["frequencies_hz"]
        print("  lowest natural frequencies without the absorber (Hz):",
              [round(float(x), 1) for x in f[:6]])
        print(f"  gear2 vibration velocity RMS (rad/s): {np.sqrt(np.mean(w ** 2)):.3e}")
        print("  mean mesh deflection (um):",
              {k: round(float(1e6 * v.mean()), 3) for k, v in u.items()})
        results[name] = {"handle": h, "outputs": out}
    return results


if __name__ == "__main__":
    main()
