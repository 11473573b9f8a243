"""Side by side with pyHarm (``pyharm-os``, the harmonic-balance continuation peer) on the gear
pair of :data:`validation.bench.nonlinear.GEAR_PAIR`; runs only where ``import pyHarm`` works
(the optional extra ``peers``: ``pip install gearbox-floquet[peers]``), else it prints the
reason and exits 0.

``python -m validation.bench.peers_pyharm [rounds [ds_max]]`` prints, per solver, the median
wall and process time of ``rounds`` alternating rounds in this process (one BLAS thread is
the caller's business: ``OPENBLAS_NUM_THREADS=1``), the number of points and the folds
(pyHarm: the turns of its branch in Omega, each refined by a parabola through its three
points; gearbox-floquet: located on the cubic Hermite interpolant), for:

* gearbox-floquet :func:`floquet.nonlinear.continuation` with stability (Hill's method on the
  HBM Jacobian, monodromy fallback) and without;
* pyHarm 1.2.2 FRF continuation (arc length, tangent predictor, its Newton solver with 15
  iterations a step, steps up to ``ds_max``, default 0.01), without stability (pyHarm
  computes none), the gear pair's law written here as a pyHarm element:
  ``g = k (1 + eps cos Omega t) f(u) + c s(u) u' - F`` on the AFT time samples (1024, as
  gearbox-floquet's HBM at ``H = 16``), the damping indicator ``s`` cell-averaged at the
  contact switches as in gearbox-floquet's HBM (point-sampled, the residual jumps whenever
  a switch passes a sample and pyHarm's branch stalls on its unstable part), with its
  analytic Jacobian, the unit mass as a substructure.  pyHarm runs in a temporary
  directory (it writes ``.pyHarm/`` into the working directory).

The equation is V7's nondimensional gear pair ``u'' + c s(u) u' + (1 + eps cos w t) f(u) = F``
(:class:`validation.suite.cases.v7_nonlinear.GearPair`).  Both solve ``H = 16`` harmonics.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from floquet.nonlinear import continuation
from validation.bench.nonlinear import GEAR_PAIR, gear_pair_case

__all__ = ["main", "pyharm_branch"]


def _cell_fraction(d):
    """Cell average of ``d > 0`` on each sample of a periodic sequence ``d`` (nti,), with
    ``d`` linear between samples and the cell half a spacing either side (the rule of
    :meth:`floquet.nonlinear.HarmonicBalance.force_samples`).

    Returns ``(avg (nti,), j, lo, di, up)``: the average, the samples ``j`` next to a sign
    change (elsewhere the average is ``d > 0`` and its derivative 0) and there the
    derivatives ``d avg_j / d d_{j-1}``, ``/ d d_j``, ``/ d d_{j+1}``.

    Point sampling of the damping switch makes the residual jump by about ``c u' / nti``
    whenever a switch passes a sample; Newton then cycles between the two sides of a jump
    (this is what stalled pyHarm's branch at Omega 0.74).  The cell average is continuous
    in ``d``."""
    pos = d > 0
    avg = pos.astype(float)
    ch = pos != np.roll(pos, 1)  # ch[j]: sign change between samples j-1 and j
    j = np.flatnonzero(ch | np.roll(ch, -1))
    if not j.size:
        return avg, j, j * 0.0, j * 0.0, j * 0.0
    n = d.size
    dj = d[j]
    dl, dr = 0.5 * (d[j - 1] + dj), 0.5 * (d[(j + 1) % n] + dj)

    def frac(x0, x1):
        den = np.abs(x0) + np.abs(x1)
        mixed = (x0 > 0) != (x1 > 0)
        safe = np.where(mixed & (den > 0), den, 1.0)
        f = np.where(mixed, np.maximum(x0, x1) / safe, (x0 > 0) * 1.0)
        return f, np.where(mixed, np.abs(x1) / safe**2, 0.0), np.where(
            mixed, np.abs(x0) / safe**2, 0.0)

    f1, f1a, f1b = frac(dl, dj)
    f2, f2a, f2b = frac(dj, dr)
    avg[j] = 0.5 * (f1 + f2)
    return avg, j, 0.25 * f1a, 0.5 * (0.5 * f1a + f1b + f2a + 0.5 * f2b), 0.25 * f2b


def _element_class():
    """The gear pair's mesh law as a pyHarm NodeToNodeElement (built on first use: pyHarm
    is imported only here)."""
    from pyHarm.Elements.NodeToNodeElements.NodeToNodeElement import NodeToNodeElement

    class GearPairMesh(NodeToNodeElement):
        """``k (1 + eps cos tau) f(u) + c s(u) u' - F`` (dead zone ``|u| <= uc``, ratio
        ``lam``), tau the phase of the period's time samples; the damping indicator ``s``
        cell-averaged at the contact switches (:func:`_cell_fraction`, as in
        gearbox-floquet's HBM), so that residual and Jacobian are continuous / consistent."""

        factory_keyword: str = "GearPairMesh"

        def __post_init__(self):
            d = self.data
            self.k, self.eps, self.c = float(d["k"]), float(d["eps"]), float(d["c"])
            self.uc, self.lam, self.F = float(d["uc"]), float(d["lam"]), float(d["F"])
            nti = self.D["ft"].shape[1]
            self.kt = self.k * (1 + self.eps * np.cos(2 * np.pi * np.arange(nti) / nti))
            self.E = np.ascontiguousarray(self.D["ft"].T)  # (nti, 2H + 1): d u_t / d x
            self.Ed = self.E @ self.nabla  # d u'_t / d x over omega

        def __flag_update__(self):
            self.flag_nonlinear = True
            self.flag_AFT = True

        def adim(self, lc, wc):
            raise NotImplementedError("GearPairMesh: run without adimensionalisation")

        def _parts(self, xg, om):
            x = xg[self.indices]
            P = self.Pdir[0] @ (self.Pslave - self.Pmaster)
            d = P @ x
            u, dv = self.E @ d, self.Ed @ d
            uc, lam = self.uc, self.lam
            s = np.where(np.abs(u) > uc, 1.0, lam)
            off = np.where(u > uc, -(1 - lam) * uc, np.where(u < -uc, (1 - lam) * uc, 0.0))
            hi = _cell_fraction(u - uc)  # contact on the drive flank
            back = _cell_fraction(-uc - u)  # contact on the back flank
            seff = lam + (1 - lam) * (hi[0] + back[0])
            return P, u, dv, s, off, seff, hi, back

        def evalResidual(self, xg, om):
            P, u, dv, s, off, seff, _, _ = self._parts(xg, om)
            g = self.kt * (s * u + off) + self.c * seff * (om * dv) - self.F
            self.R = P.T @ (g @ self.D["tf"])
            return self.R

        def evalJacobian(self, xg, om):
            P, u, dv, s, _, seff, hi, back = self._parts(xg, om)
            E, n = self.E, self.E.shape[0]
            # d g_t / d x: the stiffness and the damping with the cell-averaged indicator,
            # plus, at the samples next to a switch, the derivative of the cell fraction
            # (d/du of the drive flank's, minus that of the back flank's: argument -uc - u)
            G = (self.kt * s)[:, None] * E + (om * self.c * seff)[:, None] * self.Ed
            w = self.c * (1 - self.lam) * om * dv
            for (_, j, lo, di, up), sign in ((hi, 1.0), (back, -1.0)):
                if j.size:
                    wj = sign * w[j]
                    G[j] += ((wj * lo)[:, None] * E[j - 1] + (wj * di)[:, None] * E[j]
                             + (wj * up)[:, None] * E[(j + 1) % n])
            self.J = P.T @ (self.D["tf"].T @ G) @ P
            self.dJdom = P.T @ ((self.c * seff * dv) @ self.D["tf"])
            return self.J, self.dJdom

    return GearPairMesh


def pyharm_model(nti: int = 1024, max_solutions: int = 1000, ds_max: float = 1e-2) -> dict:
    """pyHarm's input dictionary for the gear pair of :data:`GEAR_PAIR`: ``nti`` time
    samples a period (1024: the sample count of gearbox-floquet's HBM at ``H = 16``, so that
    both solve the same discrete equations), arc length with the tangent predictor, steps
    ``1e-5 <= ds <= ds_max`` (the norm of the whole unknown vector), Newton with 15
    iterations a step to ``1e-9``, stopped at ``max_solutions`` solutions or when Omega
    leaves the range."""
    g = GEAR_PAIR
    return {
        "plugin": [_element_class()],
        "system": {"type": "Base", "nh": g["harmonics"], "nti": int(nti),
                   "adim": {"status": False, "lc": 1.0, "wc": 1.0}},
        "substructures": {"gp": {"matrix": {"M": np.array([[1.0]]), "C": np.array([[0.0]]),
                                            "K": np.array([[0.0]]), "G": np.array([[0.0]])},
                                 "ndofs": 1}},
        "connectors": {"mesh": {"type": "GearPairMesh", "connect": {"gp": [0]}, "dirs": [0],
                                "k": 1.0, "eps": g["eps"], "c": g["c"], "uc": 1.0, "lam": 0.0,
                                "F": g["load"]}},
        "analysis": {"frf": {"study": "frf", "puls_inf": g["start"], "puls_sup": g["stop"],
                             "ds0": 1e-2, "ds_min": 1e-5, "ds_max": float(ds_max),
                             "stopper": "solnumber",
                             "stopper_options": {"max_solutions": int(max_solutions)},
                             "solver": "NewtonRaphson",
                             "solver_options": {"max_iter": 15, "tol_residual": 1e-9,
                                                "tol_delta_x": 1e-9},
                             "verbose": False}},
    }


def pyharm_maestro(nti: int = 1024, max_solutions: int = 1000, ds_max: float = 1e-2):
    """pyHarm's ``Maestro`` of :func:`pyharm_model`, built in a temporary directory (pyHarm
    writes its context directory ``.pyHarm/`` into the working directory)."""
    import contextlib
    import io
    import logging
    import tempfile

    from pyHarm.Maestro import Maestro

    logging.disable(logging.CRITICAL)
    with (tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp),
          contextlib.redirect_stdout(io.StringIO())):  # its notice that the plugin overrides
        return Maestro(pyharm_model(nti, max_solutions, ds_max))


def pyharm_branch(nti: int = 1024, max_solutions: int = 1000, ds_max: float = 1e-2):
    """One pyHarm continuation of the gear pair: ``(omega (n,), rms (n,), seconds,
    solutions)`` of the accepted solutions (``solutions``: all, accepted or not; stopped at
    ``max_solutions`` if it has not left the range by then); ``seconds`` is ``(wall,
    process)`` time, including the building of pyHarm's system (as gearbox-floquet's
    includes its set-up)."""
    import contextlib
    import tempfile

    g = GEAR_PAIR
    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        tic, cic = time.perf_counter(), time.process_time()
        M = pyharm_maestro(nti, max_solutions, ds_max)
        x0 = np.zeros(2 * g["harmonics"] + 1)
        x0[0] = 1.0 + g["load"]  # the static deflection in contact
        M.operate(x0)
        sec = (time.perf_counter() - tic, time.process_time() - cic)
    every = M.nls["frf"].SolList
    sols = [s for s in every if s.flag_accepted]
    om = np.array([s.x[-1] for s in sols])
    rms = np.array([np.sqrt(0.5 * np.sum(s.x[1:-1] ** 2)) for s in sols])
    return om, rms, sec, len(every)


def _turns(p):
    """Parameter values where a sequence turns back: at each sign change of the increments,
    the extremum of the parabola through the three points around the turn (in the point
    index: equal arc-length steps are pyHarm's rule between step-size changes)."""
    d = np.diff(p)
    out = []
    for i in np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1])):
        a, b, c = p[i], p[i + 1], p[i + 2]
        den = a - 2 * b + c
        out.append(float(b - 0.125 * (c - a) ** 2 / den) if den != 0 else float(b))
    return out


def _import_pyharm():
    """``import pyHarm`` in a temporary directory (the import writes ``.pyHarm/`` into the
    working directory)."""
    import contextlib
    import importlib
    import tempfile

    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        return importlib.import_module("pyHarm")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    rounds = int(argv[0]) if argv else 3
    ds_max = float(argv[1]) if len(argv) > 1 else 1e-2
    try:
        _import_pyharm()
    except ImportError as exc:
        print(f"peers_pyharm: skipped, pyHarm is not importable ({exc}); "
              "install the optional extra: pip install 'gearbox-floquet[peers]'")
        return 0
    sysm, opts = gear_pair_case()
    a, b = GEAR_PAIR["start"], GEAR_PAIR["stop"]
    names = ("gearbox-floquet, stability", "gearbox-floquet, no stability",
             "pyHarm 1.2.2, no stability")
    t = {k: [] for k in names}
    cpu = {k: [] for k in names}
    res = {}
    pyharm_branch(max_solutions=3)  # warm-up: imports
    continuation(sysm, a, b, **opts)

    def ours(name, key, stability):
        tic, cic = time.perf_counter(), time.process_time()
        res[key] = continuation(sysm, a, b, stability=stability, **opts)
        t[name].append(time.perf_counter() - tic)
        cpu[name].append(time.process_time() - cic)

    for _ in range(rounds):
        ours(names[0], "s", True)
        ours(names[1], "n", False)
        om, rms, sec, n_all = pyharm_branch(ds_max=ds_max)
        res["p"] = (om, rms, n_all)
        t[names[2]].append(sec[0])
        cpu[names[2]].append(sec[1])
    rows = []
    for name, key in zip(names[:2], "sn", strict=True):
        br = res[key]
        rows.append((name, len(br), sorted(f.parameter for f in br.folds)))
    om, _, n_all = res["p"]
    turns = _turns(om)
    rows.append((names[2], len(om), sorted(turns)))
    ref, cref = float(np.median(t[names[2]])), float(np.median(cpu[names[2]]))
    print(f"gear pair: Omega {a}..{b}, H = {GEAR_PAIR['harmonics']}, medians (min-max) of "
          f"{rounds} alternating rounds in one process; pyHarm ds_max {ds_max:g}; wall and "
          "process time")
    for name, n, folds in rows:
        sec, cs = float(np.median(t[name])), float(np.median(cpu[name]))
        print(f"  {name:<30} wall {sec:6.3f} s ({min(t[name]):.3f}-{max(t[name]):.3f}, "
              f"{sec / ref:4.2f} x pyHarm)  process {cs:6.3f} s ({cs / cref:4.2f} x)  {n:4d} "
              "points  folds " + ", ".join(f"{f:.5f}" for f in folds))
    covered = bool(om.size and om.max() >= b * (1 - 1e-6))
    print(f"  pyHarm: {n_all} solutions ({len(om)} accepted), Omega {om.min():.5f}.."
          f"{om.max():.5f}, {len(turns)} turns: "
          + ("the whole range" if covered else "NOT the whole range (stopped at its solution "
             "limit; a zig-zag of turns is a stalled continuation, not folds)"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
