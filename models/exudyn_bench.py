"""Side-by-side timings of the Exudyn gearbox simulation routes (one process, one after another).

:func:`exudyn_timings` runs the same fixed-step simulation of a gearbox (default the testbed
at its operating speed, 1710 rpm) with

* ``modal_python``   modal shafts, Python mesh user function (backlash, periodic stiffness);
* ``modal_symbolic`` modal shafts, C++ (``exudyn.symbolic``) mesh function;
* ``modal_linear``   modal shafts, constant linear mesh springs (no user function: the
  engine's own floor for this model);
* ``beam_python``    beam shafts, Python mesh function;

and returns wall times, simulated seconds and the ratios ``python_over_floor``,
``symbolic_over_floor`` (modal wall time over ``modal_linear``) and ``beam_over_modal``
(``beam_python`` over ``modal_python``).  The comparison with the standalone integrator
(``vs_standalone``) is done by the project's bench command from these figures.

Run ``python -m models.exudyn_bench [duration] [step]`` to print them.
"""

from __future__ import annotations

import sys

from .exudyn_build import simulate_exudyn

__all__ = ["exudyn_timings", "ROUTES"]

#: route name -> (shaft model, mesh function)
ROUTES = {
    "modal_python": ("modal", "python"),
    "modal_symbolic": ("modal", "symbolic"),
    "modal_linear": ("modal", "linear"),
    "beam_python": ("beam", "python"),
}


def exudyn_timings(gearbox=None, duration: float = 0.05, step: float = 1e-5,
                   routes=tuple(ROUTES), elements_per_shaft: int = 16,
                   modes_per_plane: int = 3, repeat: int = 1) -> dict:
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
        Keys of :data:`ROUTES`.
    elements_per_shaft : int
        Beam elements per shaft (beam route).
    modes_per_plane : int
        Ritz functions per shaft and plane (modal routes).
    repeat : int
        Runs per route; the fastest is reported (less noise from other processes).

    Returns
    -------
    dict
        ``wall_s`` {route: s} (solver time only, model building excluded),
        ``simulated_s`` (= duration), ``realtime_factor`` {route: simulated s per wall s},
        ``n_ode2`` {route: int}, ``step_s``, ``python_over_floor``,
        ``symbolic_over_floor``, ``beam_over_modal`` (ratios, present when the routes they
        need were run).
    """
    if gearbox is None:
        from .testbed import testbed

        gearbox = testbed()
    wall, n_ode2 = {}, {}
    for name in routes:
        model, mesh = ROUTES[name]
        best = None
        for _ in range(max(1, int(repeat))):
            r = simulate_exudyn(gearbox, model, duration=duration, step=step,
                                mesh_function=mesh, elements_per_shaft=elements_per_shaft,
                                modes_per_plane=modes_per_plane)
            best = r["wall_time_s"] if best is None else min(best, r["wall_time_s"])
        wall[name] = best
        n_ode2[name] = r["n_ode2"]
    out = {"wall_s": wall, "simulated_s": float(duration), "step_s": float(step),
           "n_ode2": n_ode2,
           "realtime_factor": {k: duration / v for k, v in wall.items()}}
    if "modal_linear" in wall:
        floor = wall["modal_linear"]
        if "modal_python" in wall:
            out["python_over_floor"] = wall["modal_python"] / floor
        if "modal_symbolic" in wall:
            out["symbolic_over_floor"] = wall["modal_symbolic"] / floor
    if "beam_python" in wall and "modal_python" in wall:
        out["beam_over_modal"] = wall["beam_python"] / wall["modal_python"]
    return out


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    duration = float(argv[0]) if argv else 0.05
    step = float(argv[1]) if len(argv) > 1 else 1e-5
    res = exudyn_timings(duration=duration, step=step)
    print(f"testbed, {duration} s simulated, step {step} s")
    for k, v in res["wall_s"].items():
        print(f"  {k:15s} wall {v:8.3f} s   simulated/wall {duration / v:8.4f}   "
              f"n_ode2 {res['n_ode2'][k]}")
    for k in ("python_over_floor", "symbolic_over_floor", "beam_over_modal"):
        if k in res:
            print(f"  {k:20s} {res[k]:.2f}")


if __name__ == "__main__":
    main()
