"""A single spur gear pair on two flexible beam shafts, described in this script.

The gearbox (motor -> shaft "a" with a 24-tooth pinion -> mesh -> shaft "b" with a 60-tooth
gear -> load) is written as a plain dict and checked by ``gearbox_from_dict``.  It is built
into an Exudyn system with ``ObjectBeamGeometricallyExact`` shafts; the script then adds its
own items: a flywheel (a rigid body) at the free end of the output shaft and a sensor of the
mesh element's generalized force.  It prints the lowest natural frequencies, then simulates
20 ms at 1500 rpm (Python mesh function with backlash, static start) and prints the mean
mesh force against the one the load torque implies.
"""

import exudyn as exu
import exudyn.itemInterface as eii  # noqa: N813
import numpy as np

from models import gearbox_from_dict
from models.exudyn.build import build_exudyn_gearbox, static_initial_state

STEEL = {"density": 7850.0, "youngs_modulus": 2.1e11, "poissons_ratio": 0.3}
DESCRIPTION = {
    "name": "single pair on beam shafts",
    "operating": {"speed_rpm": 1500.0},
    "motor": {"inertia": 0.005, "shaft": "a", "position": 0.0, "coupling_stiffness": 2000.0,
              "coupling_damping": 0.5},
    "load": {"inertia": 0.01, "shaft": "b", "position": 0.2, "coupling_stiffness": 2000.0,
             "coupling_damping": 0.5, "torque": 30.0},
    "shafts": [{"name": "a", "length": 0.2, "diameter": 0.025, **STEEL},
               {"name": "b", "length": 0.24, "diameter": 0.03, **STEEL}],
    "bearings": [{"shaft": s, "position": x, "stiffness_y": 2e8, "stiffness_z": 2e8,
                  "damping_y": 300.0, "damping_z": 300.0}
                 for s, xs in (("a", (0.02, 0.18)), ("b", (0.02, 0.18))) for x in xs],
    "gears": [{"name": "pinion", "shaft": "a", "position": 0.1, "teeth": 24, "module": 0.0025,
               "face_width": 0.02, "pressure_angle_deg": 20.0},
              {"name": "wheel", "shaft": "b", "position": 0.1, "teeth": 60, "module": 0.0025,
               "face_width": 0.02, "pressure_angle_deg": 20.0}],
    "meshes": [{"name": "m", "driver": "pinion", "driven": "wheel", "damping_ratio": 0.03,
                "backlash": 5e-5, "stiffness": {"model": "sinusoidal", "variation": 0.1}}],
}


def main():
    gb = gearbox_from_dict(DESCRIPTION)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    h = build_exudyn_gearbox(mbs, gb, shafts="beam", elements_per_shaft=6,
                             mesh_function="python")
    # the user's own items: a flywheel on the output shaft's end node, a sensor on the mesh
    end_node = h.shaft_nodes["b"][-1]
    mbs.AddObject(eii.ObjectRigidBody(nodeNumber=end_node, mass=1.5,
                                      inertia=[2e-3, 1e-3, 1e-3, 0.0, 0.0, 0.0]))
    mesh_sensor = mbs.AddSensor(eii.SensorBody(
        bodyNumber=h.mesh_objects[0], storeInternal=True, writeToFile=False,
        outputVariableType=exu.OutputVariableType.Force))
    mbs.Assemble()

    f, _ = mbs.ComputeODE2Eigenvalues(constrainedCoordinates=h.constrained_coordinates(),
                                      convert2Frequencies=True, ignoreAlgebraicEquations=True)
    f = np.sort(np.asarray(f))
    print("mesh frequency (Hz):", round(h.mesh_frequencies_hz["m"], 1))
    print("lowest frequencies (Hz):", [round(float(x), 1) for x in f[f > 0.5][:6]])

    # static start (with backlash) of the gearbox including the flywheel
    h.set_initial_state(static_initial_state(h))
    sim = exu.SimulationSettings()
    sim.timeIntegration.endTime = 0.02
    sim.timeIntegration.numberOfSteps = 1000
    sim.timeIntegration.verboseMode = 0
    # the default absolute Newton tolerance (1e-10) is below the round-off of the beam
    # residuals near equilibrium: Newton would fail and the step be cut again and again
    sim.timeIntegration.newton.absoluteTolerance = 1e-4
    sim.solution.file.write = False
    sim.solution.sensors.writePeriod = 1e-4
    mbs.SolveDynamic(sim, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    out = h.outputs()
    u = out["mesh_deflection"]["m"]
    force = out["mesh_force"]["m"]
    rb = gb.gear("wheel").base_radius_value
    print(f"mesh deflection: mean {1e6 * u.mean():.2f} um, p-p {1e6 * np.ptp(u[50:]):.3f} um")
    print(f"mean mesh force {force.mean():.1f} N; load torque / base radius "
          f"{gb.load.torque / rb:.1f} N")
    gen_force = mbs.GetSensorStoredData(mesh_sensor)
    print("mesh element force sensor samples:", gen_force.shape[0])
    return {"frequencies_hz": f, "mesh_force": force, "expected_force": gb.load.torque / rb}


if __name__ == "__main__":
    main()
