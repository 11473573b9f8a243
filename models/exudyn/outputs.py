"""Exudyn-native outputs of a gearbox model: quantity sensors and graphics data.

:func:`add_quantity_sensors` adds three ``SensorUserFunction`` sensors named by quantity,
stored internally, so ``mbs.PlotSensor`` and ``exudyn.plot`` show them directly:

``mesh_deflection``  one component per mesh, ``u = w . q`` along the line of action (m);
``mesh_force``       one component per mesh, F of Eq. 12 with backlash (N, compression
                     positive), from the handle's mesh laws at the stored time;
``bearing_force``    two components (Y, Z) per bearing, in description order, the force the
                     bearing transmits to the housing (N).

:func:`add_gear_centre_sensors` (called by :func:`add_quantity_sensors`) adds native
``SensorNode`` sensors for the gear-centre velocity and acceleration (the names
``<gear>.velocity_y`` / ``_z`` and ``<gear>.acceleration_y`` / ``_z`` of
:mod:`models.sensors`), read back by :func:`gear_centre_signals`:

* beam shafts: the gear's ``NodeRigidBodyRxyz`` with ``OutputVariableType.Velocity`` and
  ``Acceleration`` (global Y, Z components; Exudyn 1.13.6 provides both for this node);
* modal shafts: the gear centre is the mode-shape row of its shaft's ``NodeGenericODE2``
  (the same row as the displacement ``<gear>.y``), so that node's ``Coordinates_t`` and
  ``Coordinates_tt`` are stored and the row applied to them.

The accelerations are the solver's ODE2 accelerations, which satisfy the equations of
motion at each step (generalized-alpha in Exudyn's form), not a differentiation of stored
velocities.  Native sensors: no Python call per sample.

Their sensor numbers are in ``handle.sensors`` under those names and the component labels
(the names of :mod:`models.sensors`: ``<mesh>.deflection``, ``<mesh>.force``,
``<bearing>.force_y`` / ``_z``) in ``handle.info["sensor_labels"][name]``.  Each is one
Python call per stored sample (not per Newton iteration), at
``sim.solution.sensors.writePeriod``.

:func:`add_graphics` adds graphics data (nothing is rendered): gears as discs at their pitch
radius and face width, bearings as rings around the shaft at their position.  With beam shafts
a gear disc is attached to its rigid body and moves with it; with modal shafts (no node
positions) the discs and rings are drawn at the nominal positions on a ground object.
"""

from __future__ import annotations

import numpy as np

from models.gears.geometry import shaft_centres

__all__ = ["QUANTITY_SENSORS", "add_gear_centre_sensors", "add_quantity_sensors",
           "add_graphics", "axial_outputs", "gear_centre_signals", "plot_quantity"]

#: sensor name -> unit of its components
QUANTITY_SENSORS = {"mesh_deflection": "m", "mesh_force": "N", "bearing_force": "N"}


def _state(mbs, configuration):
    sd = mbs.systemData
    return (np.asarray(sd.GetODE2Coordinates(configuration=configuration)),
            np.asarray(sd.GetODE2Coordinates_t(configuration=configuration)))


def add_quantity_sensors(handle) -> dict:
    """Add the quantity sensors of the module docstring to the handle's system.

    Parameters
    ----------
    handle : ExudynGearbox
        Built, not necessarily assembled (the output rows are formed at the first call).

    Returns
    -------
    dict
        Sensor name -> sensor number (also stored in ``handle.sensors``).
    """
    import exudyn.itemInterface as eii  # noqa: N813

    mbs = handle.mbs
    gb = handle.gearbox
    cache = {}

    def rows():
        if not cache:
            cache["W"] = np.array([handle.row(t) for t in handle.mesh_terms])
            B = []
            for ty, tz, _, _ in handle.bearing_terms:
                B += [handle.row(ty), handle.row(tz)]
            cache["B"] = np.array(B).reshape(-1, cache["W"].shape[1])
            kc = [(k[j], c[j]) for _, _, k, c in handle.bearing_terms for j in (0, 1)]
            cache["k"] = np.array([a for a, _ in kc])
            cache["c"] = np.array([b for _, b in kc])
        return cache

    laws = handle.mesh_laws

    def mesh_deflection(mbs, t, sensorNumbers, factors, configuration):
        q, _ = _state(mbs, configuration)
        return list(rows()["W"] @ q)

    def mesh_force(mbs, t, sensorNumbers, factors, configuration):
        q, v = _state(mbs, configuration)
        W = rows()["W"]
        return [law.force(t, float(a), float(b))
                for law, a, b in zip(laws, W @ q, W @ v, strict=True)]

    def bearing_force(mbs, t, sensorNumbers, factors, configuration):
        q, v = _state(mbs, configuration)
        r = rows()
        return list(r["k"] * (r["B"] @ q) + r["c"] * (r["B"] @ v))

    # component labels: the project's sensor names (models.sensors)
    labels = {
        "mesh_deflection": [f"{m.name}.deflection" for m in gb.meshes],
        "mesh_force": [f"{m.name}.force" for m in gb.meshes],
        "bearing_force": [f"{b.name or f'bearing{i}'}.force_{ax}"
                          for i, b in enumerate(gb.bearings) for ax in ("y", "z")],
    }
    out = {}
    for name, fn in (("mesh_deflection", mesh_deflection), ("mesh_force", mesh_force),
                     ("bearing_force", bearing_force)):
        if not labels[name]:
            continue
        out[name] = mbs.AddSensor(eii.SensorUserFunction(
            name=name, sensorNumbers=[], factors=[], sensorUserFunction=fn,
            storeInternal=True, writeToFile=False))
    handle.sensors.update(out)
    handle.info["sensor_labels"] = labels
    add_gear_centre_sensors(handle)
    return out


def axial_outputs(handle, Q, V) -> dict:
    """The axial time series of a model with thrust bearings (helical meshes), from the
    stored coordinates ``Q`` and velocities ``V`` (n_t, n) of ``handle.outputs``.

    Returns
    -------
    dict
        ``gear_axial`` {gear: (n_t,) m}, the axial displacement of every gear on a shaft with
        a thrust bearing (beam and ANCF shafts: the gear node's x; modal shafts: the shaft's
        rigid axial node, the AMM's ``<gear>.x``); ``bearing_force_x`` {bearing: (n_t,) N},
        the axial force ``k_a x + c_a x'`` each thrust bearing transmits to the housing
        (the AMM's ``<bearing>.force_x``).  ``{}`` without thrust bearings (the spur
        model's outputs unchanged).
    """
    gb = handle.gearbox
    thrust = handle.info.get("thrust_terms", [])
    if not thrust:
        return {}
    out = {"gear_axial": {}, "bearing_force_x": {}}
    el, pmap = handle.info["elements"], handle.info["point_map"]
    held = {gb.bearings[i].shaft for i, _, _, _ in thrust}
    for body in el.bodies:
        point = el.points[body.point]
        if body.name in handle.gear_translation_terms and point.shaft in held:
            out["gear_axial"][body.name] = Q @ handle.row(pmap.terms(point, "x"))
    for i, terms, k, c in thrust:
        r = handle.row(terms)
        out["bearing_force_x"][gb.bearings[i].name or f"bearing{i}"] = k * (Q @ r) + c * (V @ r)
    return out


def add_gear_centre_sensors(handle) -> dict:
    """Native sensors of the gear-centre velocity and acceleration (module docstring).

    Parameters
    ----------
    handle : ExudynGearbox
        Built, not yet solved.

    Returns
    -------
    dict
        ``{"gear_velocity.<node>": sensor, "gear_acceleration.<node>": sensor}`` (also in
        ``handle.sensors``); ``handle.info["gear_centre_sensors"]`` maps each gear to its
        (node, kind) for :func:`gear_centre_signals`.
    """
    import exudyn as exu
    import exudyn.itemInterface as eii  # noqa: N813

    mbs = handle.mbs
    out, where = {}, {}
    if handle.model in ("beam", "ancf"):  # the gear is a shaft node (3D position first)
        kinds = (("velocity", exu.OutputVariableType.Velocity),
                 ("acceleration", exu.OutputVariableType.Acceleration))
        for g in handle.gearbox.gears:
            node = int(handle.gear_nodes[g.name])
            where[g.name] = (node, "node")
    else:
        kinds = (("velocity", exu.OutputVariableType.Coordinates_t),
                 ("acceleration", exu.OutputVariableType.Coordinates_tt))
        for g in handle.gearbox.gears:
            node = int(handle.info["shaft_modal_nodes"][g.shaft])
            where[g.name] = (node, "modal")
    for node in sorted({n for n, _ in where.values()}):
        for kind, var in kinds:
            key = f"gear_{kind}.{node}"
            out[key] = mbs.AddSensor(eii.SensorNode(nodeNumber=node, outputVariableType=var,
                                                    storeInternal=True, writeToFile=False))
    handle.sensors.update(out)
    handle.info["gear_centre_sensors"] = where
    return out


def gear_centre_signals(handle) -> dict:
    """Gear-centre velocity and acceleration time series after ``SolveDynamic``.

    Returns
    -------
    dict
        ``t`` (n_t,) s and ``<gear>.velocity_y`` / ``_z`` (m/s), ``<gear>.acceleration_y`` /
        ``_z`` (m/s^2), each (n_t,).

    Raises
    ------
    KeyError
        The handle was built without these sensors (:func:`add_gear_centre_sensors`).
    """
    where = handle.info.get("gear_centre_sensors")
    if where is None:
        raise KeyError("gear-centre sensors: not added (build with quantity sensors, e.g. "
                       "simulate_exudyn(..., return_handle=True))")
    mbs = handle.mbs
    sig = {}
    for gear, (node, how) in where.items():
        for kind in ("velocity", "acceleration"):
            d = np.asarray(mbs.GetSensorStoredData(handle.sensors[f"gear_{kind}.{node}"]))
            sig.setdefault("t", d[:, 0])
            if how == "node":
                sig[f"{gear}.{kind}_y"], sig[f"{gear}.{kind}_z"] = d[:, 2], d[:, 3]
            else:
                i0 = handle.coordinate(node, 0)
                ty, tz = handle.gear_translation_terms[gear]
                for ax, terms in (("y", ty), ("z", tz)):
                    row = np.zeros(d.shape[1] - 1)
                    for nd, c, w in terms:
                        row[handle.coordinate(nd, c) - i0] += w
                    sig[f"{gear}.{kind}_{ax}"] = d[:, 1:] @ row
    return sig


def plot_quantity(handle, name: str, file_name: str = "", **kwargs):
    """``mbs.PlotSensor`` of one quantity sensor, every component, labelled, with its unit.

    Parameters
    ----------
    handle : ExudynGearbox
        After ``SolveDynamic`` (e.g. ``simulate_exudyn(..., return_handle=True)["handle"]``).
    name : {"mesh_deflection", "mesh_force", "bearing_force"}
    file_name : str
        Write the figure to this file (PNG, PDF...); matplotlib's backend is the caller's
        (``Agg`` without a screen).
    **kwargs
        Passed to ``mbs.PlotSensor`` (``closeAll``, ``sizeInches``, ``title``...).

    Returns
    -------
    list
        What ``PlotSensor`` returns (matplotlib objects).
    """
    if name not in handle.sensors:
        raise KeyError(f"sensor {name!r}: expected one of "
                       f"{', '.join(k for k in QUANTITY_SENSORS if k in handle.sensors)}")
    labels = handle.info["sensor_labels"][name]
    kwargs.setdefault("yLabel", f"{name.replace('_', ' ')} ({QUANTITY_SENSORS[name]})")
    kwargs.setdefault("xLabel", "time (s)")
    kwargs.setdefault("sizeInches", [10, 4.5])
    kwargs.setdefault("fontSize", 10)
    kwargs.setdefault("legendArgs", {"loc": "center left", "bbox_to_anchor": (1.01, 0.5),
                                     "fontsize": 8})
    res = handle.mbs.PlotSensor(sensorNumbers=[handle.sensors[name]] * len(labels),
                                components=list(range(len(labels))), labels=labels, **kwargs)
    if file_name:
        import matplotlib.pyplot as plt

        # the legend sits right of the axes: keep it inside the written figure
        plt.gcf().savefig(file_name, bbox_inches="tight")
    return res


def add_graphics(handle) -> None:
    """Graphics data for gears (discs at the pitch radius) and bearings (rings).

    Parameters
    ----------
    handle : ExudynGearbox
        Built (before ``mbs.Assemble()``).
    """
    import exudyn.graphics as graphics
    import exudyn.itemInterface as eii  # noqa: N813

    mbs = handle.mbs
    gb = handle.gearbox
    centres = shaft_centres(gb)
    shafts = {s.name: s for s in gb.shafts}
    static = []
    colours = [graphics.color.steelblue, graphics.color.orange, graphics.color.green,
               graphics.color.red, graphics.color.lightgrey]
    bodies = {}
    if handle.model == "beam":
        for i in range(mbs.systemData.NumberOfObjects()):
            o = mbs.GetObject(i)
            if o["objectType"] == "RigidBody":
                bodies[int(o["nodeNumber"])] = i
    for i, g in enumerate(gb.gears):
        col = colours[i % len(colours)]
        b = g.face_width
        rp = g.pitch_radius
        ri = 0.5 * shafts[g.shaft].diameter
        node = handle.gear_nodes.get(g.name)
        if handle.model == "beam" and node is not None and int(node) in bodies:
            disc = graphics.Cylinder(pAxis=[-0.5 * b, 0, 0], vAxis=[b, 0, 0], radius=rp,
                                     radiusInner=ri, color=col, nTiles=48)
            mbs.SetObjectParameter(bodies[int(node)], "VgraphicsData", [disc])
        else:
            y, z = centres[g.shaft]
            static.append(graphics.Cylinder(pAxis=[g.position - 0.5 * b, y, z],
                                            vAxis=[b, 0, 0], radius=rp, radiusInner=ri,
                                            color=col, nTiles=48))
    for bearing in gb.bearings:
        s = shafts[bearing.shaft]
        y, z = centres[bearing.shaft]
        w = 0.5 * s.diameter
        x0 = bearing.position
        static.append(graphics.Cylinder(pAxis=[x0 - 0.5 * w, y, z], vAxis=[w, 0, 0],
                                        radius=1.8 * w, radiusInner=1.05 * w,
                                        color=graphics.color.darkgrey, nTiles=32))
    if static:
        ground = mbs.AddObject(eii.ObjectGround(
            visualization=eii.VObjectGround(graphicsData=static)))
        handle.info["graphics_ground"] = ground
