"""Side-by-side timings of the Exudyn gearbox simulation routes (one process, one after another).

:func:`exudyn_timings` runs the same fixed-step simulation of a gearbox (default the testbed
at its operating speed, 1710 rpm) with

* ``modal_python``   modal shafts, Python mesh user function (backlash, periodic stiffness)
  with its analytic Jacobian;
* ``modal_symbolic`` modal shafts, C++ (``exudyn.symbolic``) mesh function;
* ``modal_linear``   modal shafts, constant linear mesh springs (no user function: the
  engine's own floor for this model);
* ``beam_python``, ``beam_symbolic``  beam shafts, Python / C++ mesh function;
* ``ancf_python``    ANCF shafts (:mod:`models.exudyn.ancf`), Python mesh function
  (``ancf_over_modal``: over ``modal_python``);

and returns wall times, simulated seconds per wall second, Newton iterations per step and
the ratios ``python_over_floor``, ``symbolic_over_floor`` (modal wall time over
``modal_linear``), ``beam_over_modal`` (``beam_python`` over ``modal_python``) and
``beam_symbolic_over_modal`` (``beam_symbolic`` over ``modal_symbolic``).

With ``profile=True`` it also runs the routes of :data:`PROFILE_ROUTES`, which show where the
time goes: the mesh routes with Exudyn's numerical Jacobian instead of the analytic one
(``*_fd_jacobian``), and with a Jacobian update in every step
(``modified Newton, modifiedNewtonJacUpdatePerStep``, ``*_jac_per_step``).  Each route
reports ``iterations_per_step``, ``jacobian_updates`` and ``us_per_iteration`` (wall time per
Newton iteration); ``callback_us`` is the cost of one call of the Python mesh force body
alone (no Exudyn overhead).  The ``*_newton_*`` profile routes loosen the absolute Newton
tolerance; ``deviation_from_default_tolerance`` gives their mesh-deflection difference from
the default-tolerance run (relative to the RMS variation) next to ``step_error``, the
difference of the default run from one at half the step.  ``cpu_over_floor`` are the
ratios of process CPU times (less sensitive to other load than the wall-time ratios).
``symbolic_over_floor`` factors into (iterations per step) x (cost per iteration) relative
to the floor, both reported.

Run ``python -m validation.bench.exudyn [duration] [step] [--profile]`` to print them.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from models.exudyn.build import build_exudyn_gearbox, default_simulation_settings, simulate_exudyn
from models.exudyn.mesh import python_meshes_function
from models.testbed import testbed

__all__ = ["exudyn_timings", "ROUTES", "PROFILE_ROUTES"]

#: route name -> (shaft model, mesh function, options)
ROUTES = {
    "modal_python": ("modal", "python", {}),
    "modal_symbolic": ("modal", "symbolic", {}),
    "modal_linear": ("modal", "linear", {}),
    "beam_python": ("beam", "python", {}),
    "beam_symbolic": ("beam", "symbolic", {}),
    "ancf_python": ("ancf", "python", {}),
}

#: profile routes: numerical Jacobians, and a Jacobian update in every step
PROFILE_ROUTES = {
    "modal_python_fd_jacobian": ("modal", "python", {"analytic_jacobian": False}),
    "modal_symbolic_fd_jacobian": ("modal", "symbolic", {"analytic_jacobian": False}),
    "modal_linear_jac_per_step": ("modal", "linear", {"jac_per_step": True}),
    "modal_python_jac_per_step": ("modal", "python", {"jac_per_step": True}),
    "modal_symbolic_jac_per_step": ("modal", "symbolic", {"jac_per_step": True}),
    # looser Newton tolerances (absolute residual 1e-3 / 1e-2 N instead of 1e-4): fewer
    # iterations, at an error reported against the default-tolerance run and the step error
    "modal_python_newton_1e-2": ("modal", "python", {"newton_absolute_tolerance": 1e-2}),
    "modal_symbolic_newton_1e-3": ("modal", "symbolic", {"newton_absolute_tolerance": 1e-3}),
    "modal_symbolic_newton_1e-2": ("modal", "symbolic", {"newton_absolute_tolerance": 1e-2}),
}


def _deviation(a: dict, b: dict) -> float:
    """max |u_a - u_b| over the mesh deflections, relative to each one's RMS variation."""
    out = 0.0
    for m, ua in a["mesh_deflection"].items():
        ub = np.asarray(b["mesh_deflection"][m])
        n = min(len(ua), len(ub))
        ua = np.asarray(ua)[:n]
        var = np.sqrt(np.mean((ua - ua.mean()) ** 2))
        out = max(out, float(np.max(np.abs(ua - ub[:n])) / var))
    return out


def _run(gearbox, model, mesh, opts, duration, step, elements_per_shaft, modes_per_plane):
    opts = dict(opts)
    sim = None
    if opts.pop("jac_per_step", False):
        sim = default_simulation_settings(duration, step)
        sim.timeIntegration.newton.modifiedNewtonJacUpdatePerStep = True
    shaft = ({"elements_per_shaft": elements_per_shaft} if model in ("beam", "ancf")
             else {} if modes_per_plane is None else {"modes_per_plane": modes_per_plane})
    return simulate_exudyn(gearbox, model, duration=duration, step=step, mesh_function=mesh,
                           simulation_settings=sim, **shaft, **opts)


def _callback_us(gearbox, modes_per_plane, n_calls: int = 2000) -> float:
    """Microseconds per call of the Python mesh force body (testbed element, no Exudyn)."""
    import exudyn as exu

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    opts = {} if modes_per_plane is None else {"modes_per_plane": modes_per_plane}
    h = build_exudyn_gearbox(mbs, gearbox, shafts="modal", sensors=False, graphics=False,
                             **opts)
    mbs.Assemble()
    nodes = sorted({n for terms in h.mesh_terms for n, _, _ in terms}, key=int)
    idx = np.concatenate([np.arange(h.coordinate(n, 0),
                                    h.coordinate(n, 0) + h.info["node_size"][n])
                          for n in nodes])
    W = h.mesh_deflection_rows()[:, idx]
    f = python_meshes_function(W, h.mesh_laws)
    q = np.full(W.shape[1], 1e-5)
    v = np.zeros(W.shape[1])
    t0 = time.perf_counter()
    for i in range(n_calls):
        f(mbs, 1e-6 * i, 0, q, v)
    return 1e6 * (time.perf_counter() - t0) / n_calls


def exudyn_timings(gearbox=None, duration: float = 0.05, step: float = 1e-5,
                   routes=tuple(ROUTES), elements_per_shaft: int = 16,
                   modes_per_plane: int | None = None, repeat: int = 1,
                   profile: bool = False) -> dict:
    """Wall times of the Exudyn simulation routes, measured one after another.

    Parameters
    ----------
    gearbox : Gearbox, optional
        Default the embedded testbed (1710 rpm, backlash, sinusoidal stiffness).
    duration : float
        Simulated time per run (s), from the static state.
    step : float
        Fixed time step (s) of the generalized-alpha solver.
    routes : sequence of str
        Keys of :data:`ROUTES` (and of :data:`PROFILE_ROUTES`).
    elements_per_shaft : int
        Beam elements per shaft (beam routes).
    modes_per_plane : int, optional
        Ritz functions per shaft and plane (modal routes); default the builder's.
    repeat : int
        Runs per route, interleaved (every route once, then again); the fastest of each
        route is reported (less noise from other processes).
    profile : bool
        Also run every route of :data:`PROFILE_ROUTES` and measure ``callback_us``.

    Returns
    -------
    dict
        ``wall_s`` {route: s} (solver time only, model building excluded),
        ``simulated_s`` (= duration), ``realtime_factor`` {route: simulated s per wall s},
        ``newton`` {route: {``iterations_per_step``, ``jacobian_updates``,
        ``us_per_iteration``, ``us_per_step``}}, ``n_ode2`` {route: int}, ``step_s``,
        ``python_over_floor``, ``symbolic_over_floor``, ``beam_over_modal``,
        ``beam_symbolic_over_modal`` (ratios, present when the routes they need were run),
        ``callback_us`` (with ``profile``).
    """
    if gearbox is None:
        gearbox = testbed()
    table = dict(ROUTES, **PROFILE_ROUTES)
    names = list(routes) + ([r for r in PROFILE_ROUTES if r not in routes] if profile else [])
    wall, cpu, n_ode2, newton, runs = {}, {}, {}, {}, {}
    fastest = {}
    for _ in range(max(1, int(repeat))):  # interleaved: each repeat runs every route once
        for name in names:
            model, mesh, opts = table[name]
            r = _run(gearbox, model, mesh, opts, duration, step, elements_per_shaft,
                     modes_per_plane)
            if name not in fastest or r["wall_time_s"] < fastest[name]["wall_time_s"]:
                fastest[name] = r
    for name in names:
        best = fastest[name]
        wall[name] = best["wall_time_s"]
        cpu[name] = best.get("cpu_time_s", float("nan"))
        n_ode2[name] = best["n_ode2"]
        runs[name] = best
        st = best.get("newton", {})
        if st:
            newton[name] = {
                "iterations_per_step": st["iterations_per_step"],
                "jacobian_updates": st["jacobian_updates"],
                "us_per_iteration": 1e6 * best["wall_time_s"] / max(st["iterations"], 1),
                "us_per_step": 1e6 * best["wall_time_s"] / max(st["steps"], 1)}
    out = {"wall_s": wall, "cpu_s": cpu, "simulated_s": float(duration),
           "step_s": float(step), "n_ode2": n_ode2, "newton": newton,
           "realtime_factor": {k: duration / v for k, v in wall.items()}}
    if "modal_linear" in cpu:
        out["cpu_over_floor"] = {k: v / cpu["modal_linear"] for k, v in cpu.items()
                                 if k.startswith("modal_")}
    if "modal_linear" in wall:
        floor = wall["modal_linear"]
        if "modal_python" in wall:
            out["python_over_floor"] = wall["modal_python"] / floor
        if "modal_symbolic" in wall:
            out["symbolic_over_floor"] = wall["modal_symbolic"] / floor
    if "beam_python" in wall and "modal_python" in wall:
        out["beam_over_modal"] = wall["beam_python"] / wall["modal_python"]
    if "beam_symbolic" in wall and "modal_symbolic" in wall:
        out["beam_symbolic_over_modal"] = wall["beam_symbolic"] / wall["modal_symbolic"]
    if "ancf_python" in wall and "modal_python" in wall:
        out["ancf_over_modal"] = wall["ancf_python"] / wall["modal_python"]
    if profile:
        out["callback_us"] = _callback_us(gearbox, modes_per_plane)
        # accuracy of the loose-tolerance routes: against the default-tolerance run of the
        # same route, next to the step error of that run (against a run at half the step)
        dev = {}
        for name in runs:
            if "_newton_" in name:
                base = name.split("_newton_")[0]
                if base in runs:
                    dev[name] = _deviation(runs[base], runs[name])
        if dev:
            model, mesh, opts = table["modal_symbolic"]
            half = _run(gearbox, model, mesh, opts, duration, 0.5 * step, elements_per_shaft,
                        modes_per_plane)
            dev["step_error"] = _deviation(half, runs.get("modal_symbolic") or half)
        out["deviation_from_default_tolerance"] = dev
    return out


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    profile = "--profile" in argv
    argv = [a for a in argv if a != "--profile"]
    duration = float(argv[0]) if argv else 0.05
    step = float(argv[1]) if len(argv) > 1 else 1e-5
    res = exudyn_timings(duration=duration, step=step, profile=profile)
    print(f"testbed, {duration} s simulated, step {step} s")
    for k, v in res["wall_s"].items():
        nw = res["newton"].get(k, {})
        print(f"  {k:28s} wall {v:8.3f} s  simulated/wall {duration / v:8.4f}  "
              f"n_ode2 {res['n_ode2'][k]:4d}  Newton/step "
              f"{nw.get('iterations_per_step', float('nan')):5.2f}  Jacobians "
              f"{nw.get('jacobian_updates', -1):6d}  us/iteration "
              f"{nw.get('us_per_iteration', float('nan')):7.1f}")
    for k in ("python_over_floor", "symbolic_over_floor", "beam_over_modal",
              "beam_symbolic_over_modal", "ancf_over_modal", "callback_us"):
        if k in res:
            print(f"  {k:28s} {res[k]:.2f}")
    for k, v in res.get("cpu_over_floor", {}).items():
        print(f"  cpu over floor {k:28s} {v:.2f}")
    for k, v in res.get("deviation_from_default_tolerance", {}).items():
        print(f"  deviation (of RMS variation) {k:28s} {v:.1e}")


if __name__ == "__main__":
    main()
