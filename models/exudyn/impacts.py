"""The running Exudyn gearbox under random hammer hits: a time record for synthetic
measurements from a model independent of the AMM one.

The gearbox is built by :func:`models.exudyn.build.build_exudyn_gearbox` (beam-element
shafts by default, the description's backlash and mesh damping kept), started from its static
deflection (:func:`models.exudyn.build.static_initial_state`) and integrated by Exudyn's
generalized-alpha solver (:func:`models.exudyn.build.default_simulation_settings`).  Hits
are half-sine force pulses of ``pulse_s`` seconds (flat spectrum to ~``0.6 / pulse_s``,
first zero at ``1.5 / pulse_s``) at jittered intervals, each with a Gaussian amplitude per
point: in Y and Z at every bearing's shaft node and in torsion at every gear (a moment of
the force times a 50 mm lever), through ``LoadCoordinate`` items with a load user function.
The hits must be small enough for the meshes to stay in contact (the smallest mesh
deflection beyond the backlash over the record, relative to its median, is returned).
"""

from __future__ import annotations

import bisect
import math
import time

import numpy as np

from models.description.gearbox import Gearbox
from models.exudyn.builder import build_exudyn_gearbox, new_system
from models.exudyn.simulate import AllocationCheck, default_simulation_settings
from models.exudyn.static import static_initial_state

__all__ = ["impact_simulation"]

LEVER_M = 0.05  #: lever of the torsional hits (m)


def _hits(duration: float, interval: float, rng) -> np.ndarray:
    times = []
    t = interval * rng.uniform(0.2, 0.5)
    while t < duration:
        times.append(t)
        t += interval * rng.uniform(0.7, 1.3)
    return np.array(times)


def impact_simulation(gearbox: Gearbox, duration: float, *, model: str = "beam",
                      sample_rate_hz: float = 20000.0, step: float | None = None,
                      impact_interval: float = 0.03, impulse: float = 0.002,
                      pulse_s: float = 2.5e-4, seed: int = 0, mesh_function: str = "symbolic",
                      **build_options) -> dict:
    """Simulate the running gearbox under random hits (see the module docstring).

    Parameters
    ----------
    gearbox : Gearbox
    duration : float
        Simulated time (s).
    model : {"beam", "modal", "ancf"}
        Shaft model of :func:`models.exudyn.build.build_exudyn_gearbox`.
    sample_rate_hz : float
        Output rate (Hz).
    step : float, optional
        Fixed time step (s); default a quarter of the output period.
    impact_interval : float
        Mean time between hits (s), jittered by +-30 %.
    impulse : float
        RMS impulse of a hit per point (N s; the torsional ones N m s / ``LEVER_M``).
    pulse_s : float
        Duration of the half-sine pulse (s).
    seed : int
    mesh_function : {"symbolic", "python"}
    **build_options
        Passed to ``build_exudyn_gearbox`` (``elements_per_shaft``...).

    Returns
    -------
    dict
        :meth:`models.exudyn.build.ExudynGearbox.outputs` (``t``, ``gear_angular_velocity``,
        ``gear_translation``, ``mesh_deflection``, ``mesh_force``, ``bearing_force``) plus
        ``impact_times`` (s), ``impulses`` (n_hits, n_points), ``min_contact_margin``
        (smallest ``(u - u_c) / (u_median - u_c)`` over meshes and samples, the
        median being the loaded running state; <= 0 means the meshes separated),
        ``wall_time_s``, ``n_ode2``, ``model``.
    """
    import exudyn as exu
    import exudyn.itemInterface as eii  # noqa: N813

    rng = np.random.default_rng(seed)
    SC, mbs = new_system()
    h = build_exudyn_gearbox(mbs, gearbox, shafts=model, mesh_function=mesh_function,
                             sensor_rate_hz=sample_rate_hz, quantity_sensors=False,
                             **build_options)
    points = _hit_points(h)
    times = _hits(duration, impact_interval, rng)
    amps = impulse * rng.standard_normal((times.size, len(points)))
    peak = amps * math.pi / (2 * pulse_s)  # half-sine of this area
    user = _add_hit_loads(mbs, eii, points, times, peak, pulse_s)
    h.info["system_container"] = SC
    mbs.Assemble()
    h.set_initial_state(static_initial_state(h))
    sim = default_simulation_settings(duration, step, sample_rate_hz)
    # the load and mesh user functions allocate per call by design (see AllocationCheck)
    with AllocationCheck():
        t0 = time.perf_counter()
        mbs.SolveDynamic(sim, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        wall = time.perf_counter() - t0
    del user  # the load user functions, kept alive for the solve
    out = h.outputs()
    for v in out["mesh_deflection"].values():
        if not np.all(np.isfinite(v)):
            raise FloatingPointError("Exudyn simulation diverged (non-finite output)")
    out.update(impact_times=times, impulses=amps, min_contact_margin=_contact_margin(h, out),
               wall_time_s=wall, n_ode2=int(mbs.systemData.ODE2Size()),
               model=f"exudyn-{model}")
    return out


def _hit_points(h) -> list:
    """(node, coordinate, weight) of the hit points: Y and Z at every bearing's node, then
    the torsion of every gear (weight: sense times the lever)."""
    points = []
    for ty, tz, _, _ in h.bearing_terms:
        points += [ty[0], tz[0]]
    for g in h.gearbox.gears:
        node, c, sense = h.dofs[f"theta.{g.name}"]
        points.append((node, c, sense * LEVER_M))
    return points


def _add_hit_loads(mbs, eii, points, times, peak, pulse_s) -> list:
    """One ``LoadCoordinate`` with a load user function per hit point; returns the user
    functions (kept alive by the caller for the solve)."""
    # called by every load at every step: plain floats, bisect on a list (= searchsorted
    # side="right"), the point's weight applied in the same function
    t_hits = times.tolist()

    def make_load(j, w):
        col = peak[:, j].tolist()

        def load(mbs_, t, value):
            k = bisect.bisect_right(t_hits, t) - 1
            if k < 0 or t - t_hits[k] >= pulse_s:
                return 0.0
            return w * (col[k] * math.sin(math.pi * (t - t_hits[k]) / pulse_s))
        return load

    user = []
    for j, (node, c, w) in enumerate(points):
        m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=c))
        fn = make_load(j, float(w))
        user.append(fn)
        mbs.AddLoad(eii.LoadCoordinate(markerNumber=m, load=0.0, loadUserFunction=fn))
    return user


def _contact_margin(h, out) -> float:
    """Smallest ``(u - u_c) / (u_median - u_c)`` over the meshes and samples."""
    margins = []
    for law, u in zip(h.mesh_laws, out["mesh_deflection"].values(), strict=True):
        uc = 0.0 if law.linear else law.uc
        u0 = float(np.median(u))
        margins.append(float(np.min((u - uc) / (u0 - uc))))
    return min(margins)
