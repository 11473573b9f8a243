"""Long periods from a periodic system and a local, piecewise-linear stiffness change.

A tooth fault changes the mesh stiffness only while the faulty tooth is in contact: a short
window once per revolution of its gear.  As a Fourier series over the long common period that
local change is spread over the whole period (Gibbs tails of a truncated series), so no two
stretches of the period have equal coefficients and the monodromy must be integrated over all of
it (:func:`floquet.longperiod.harmonic.long_period_monodromy`).  Kept as what it is, it leaves
most of the period healthy:

    M x'' + C x' + (K_b(t) + sum_i delta_i(t) w_i w_i^T) x = 0,

with ``K_b`` periodic in a short base period ``T_b`` (the healthy gearbox, given by its
harmonics) and each ``delta_i`` piecewise linear on a uniform grid of knots over the long
period ``T = N_rep T_b`` (a tabulated stiffness change, zero away from its windows).

:func:`local_fault_monodromy` cuts the long period at the knots.  On every knot interval the
coefficients are smooth (a Fourier series plus a linear function); a general-purpose integrator
through the kinks of the interpolated ``delta`` converges at first order only.  The intervals
whose coefficients are equal -- the same base phase and the same ``delta`` end values, i.e.
every healthy interval at a given phase of the base period -- are integrated once: a healthy
base period costs one set of ``N_b`` intervals, each faulty interval one more.  Each interval's
propagator comes from exponential Gauss collocation
(:class:`floquet.longperiod._knots.Collocation`): the mean system exactly (its matrix
exponential), the low-rank time-varying part ``U S(t) V^T`` (one rank per mesh) by collocation
of the variation-of-constants integral at ``Q`` Gauss nodes, order ``2 Q``; the weights depend
only on the interval length, so an interval costs a ``Q r x Q r`` solve and one low-rank update.
The monodromy is the ordered product; whole base periods of the same kind share one product and
runs of equal ones are powers (:func:`floquet.longperiod.harmonic.repeated_product`).  The error
estimate is the difference of the multipliers between ``Q`` and ``Q + 2`` nodes (the error of
the ``Q``-node solve: measured equal to it, the ``Q + 2`` result being far more accurate).

Limits: the mean system's state matrix must be diagonalisable (deflate rigid-body motions
first); knot intervals ``h`` longer than :data:`MAX_LAMBDA_H` over the fastest mean-system
exponent ``|lambda|`` are cut into equal parts (the distinct intervals grow in proportion).
The propagators are computed and multiplied a few base phases at a time: memory holds one
``2n x 2n`` product per kind of base period plus :data:`CHUNK` propagators.

Nothing here is tied to gearboxes; :func:`validation.faults.floquet.local_fault_system` and
:func:`validation.spectrum.faulted_knots.knot_load_system` build such systems from a faulted
gearbox description.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from floquet._propagate import ScaledState
from floquet.errors import ShapeError
from floquet.hill import match_exponents
from floquet.longperiod._knots import (
    CHUNK,
    knot_block,
    knot_intervals,
    per_period_samples,
    smallest_divisor_at_least,
    streamed_monodromy,
)
from floquet.longperiod.harmonic import LongPeriodFloquet
from floquet.monodromy import monodromy_result
from floquet.result import STABLE_TOL
from floquet.rigid import RigidBodySplit, split_rigid_body
from floquet.system import PeriodicSystem

__all__ = ["LocallyPerturbedSystem", "deflated", "local_fault_monodromy",
           "smallest_divisor_at_least"]

#: Largest ``|lambda| h`` (fastest mean-system exponent times the integration interval) of
#: the collocation: knot intervals longer than that are cut into equal parts
#: (:meth:`LocallyPerturbedSystem.subdivided`).  Measured on the unreduced faulted testbed
#: (5 modes per plane, no reduction, sinusoidal stiffness): the 3-node solve's error
#: estimate 5.0e-8 at 2.4, 8.7e-10 at 1.2 (cut in two).
MAX_LAMBDA_H = 1.5


@dataclass(frozen=True)
class LocallyPerturbedSystem:
    """``M x'' + C x' + (K_b(t) + sum_i delta_i(t) w_i w_i^T) x = 0`` over ``repeats``
    base periods.

    Attributes
    ----------
    base : PeriodicSystem
        Given by harmonics, period ``T_b`` (s).
    repeats : int
        ``N_rep``: the long period is ``T = N_rep T_b``.
    vectors : ndarray, shape (r, n)
        ``w_i`` (units such that ``delta_i w_i w_i^T`` is a stiffness).
    values : ndarray, shape (r, N)
        ``delta_i`` at the knots ``t_k = k T / N`` (periodic, linear in between); ``N`` a
        multiple of ``repeats`` (``N_b = N / N_rep`` knots per base period).
    """

    base: PeriodicSystem
    repeats: int
    vectors: np.ndarray = field(repr=False)
    values: np.ndarray = field(repr=False)

    def __post_init__(self):
        b = self.base
        if b.is_piecewise or b.K_function is not None or b.C_function is not None:
            raise ValueError("base: expected a PeriodicSystem given by its harmonics")
        if isinstance(self.repeats, bool) or not isinstance(self.repeats, int | np.integer) \
                or self.repeats < 1:
            raise ValueError(f"repeats: expected an integer >= 1, got {self.repeats!r}")
        w = np.atleast_2d(np.asarray(self.vectors, dtype=float))
        d = np.atleast_2d(np.asarray(self.values, dtype=float))
        if w.shape[1] != b.n:
            raise ShapeError("vectors", f"expected shape (r, {b.n}), got {w.shape}")
        if d.shape[0] != w.shape[0]:
            raise ShapeError("values", f"expected {w.shape[0]} rows (one per vector), got "
                             f"{d.shape}")
        if d.shape[1] % int(self.repeats):
            raise ShapeError("values", f"{d.shape[1]} knots is not a multiple of repeats = "
                             f"{self.repeats}")
        if not (np.isfinite(w).all() and np.isfinite(d).all()):
            raise ValueError("vectors/values: expected finite numbers")
        for a in (w, d):
            a.setflags(write=False)
        object.__setattr__(self, "vectors", w)
        object.__setattr__(self, "values", d)
        object.__setattr__(self, "repeats", int(self.repeats))

    @property
    def period(self) -> float:
        """Long period ``T = N_rep T_b`` (s)."""
        return self.repeats * self.base.period

    @property
    def n(self) -> int:
        return self.base.n

    @property
    def knots(self) -> int:
        """``N``: knot intervals over the long period."""
        return self.values.shape[1]

    def mean_system(self) -> PeriodicSystem:
        """The base with the mean of each ``delta_i w_i w_i^T`` added to its mean stiffness
        (same period ``T_b``): the reference of the unfolding."""
        K = dict(self.base.K_harmonics)
        dK = np.einsum("i,ij,ik->jk", self.values.mean(axis=1), self.vectors, self.vectors)
        K[0] = np.asarray(K.get(0, 0)) + dK
        return PeriodicSystem.from_harmonics(self.base.M, dict(self.base.C_harmonics), K,
                                             self.base.period)

    def base_average(self) -> LocallyPerturbedSystem:
        """The system over one base period (``repeats`` 1) with each ``delta_i`` averaged
        over the base periods at each phase."""
        Nb = self.knots // self.repeats
        avg = self.values.reshape(self.values.shape[0], self.repeats, Nb).mean(axis=1)
        return LocallyPerturbedSystem(self.base, 1, self.vectors, avg)

    def subdivided(self, s: int) -> LocallyPerturbedSystem:
        """The same system on ``s`` times as many knots (each interval cut into ``s``
        equal ones; ``delta`` linear in between, so the function is unchanged).  Equal
        stretches of knot values stay bit-identical (the same arithmetic on equal inputs)."""
        s = int(s)
        if s < 1:
            raise ValueError(f"s: expected an integer >= 1, got {s!r}")
        if s == 1:
            return self
        N = self.knots
        k = np.arange(N * s)
        idx, frac = k // s, (k % s) / s
        d = self.values
        vals = d[:, idx] * (1.0 - frac) + d[:, (idx + 1) % N] * frac
        return LocallyPerturbedSystem(self.base, self.repeats, self.vectors, vals)

    def centred(self) -> LocallyPerturbedSystem:
        """The same system with each ``delta_i`` taken relative to its mean, the mean added
        to the base (:meth:`mean_system`): the base is then the time-averaged system."""
        d = self.values - self.values.mean(axis=1, keepdims=True)
        return LocallyPerturbedSystem(self.mean_system(), self.repeats, self.vectors, d)

    def project(self, E) -> LocallyPerturbedSystem:
        """Galerkin projection ``x = E z`` of the base and of the vectors (``E^T w_i``)."""
        E = np.asarray(E, dtype=float)
        return LocallyPerturbedSystem(self.base.project(E), self.repeats,
                                      self.vectors @ E, self.values)

    def stiffness_at(self, t) -> np.ndarray:
        """Total stiffness at time ``t`` (s), shape (n, n): for checks."""
        tb = float(t) % self.base.period
        K = np.asarray(self.base.K_at(tb), dtype=float)
        N = self.knots
        x = (float(t) % self.period) / self.period * N
        d = np.array([np.interp(x, np.arange(N + 1), np.append(v, v[0]))
                      for v in self.values])
        return K + np.einsum("i,ij,ik->jk", d, self.vectors, self.vectors)


def deflated(system: LocallyPerturbedSystem):
    """The rigid-body motions of the mean system split off.

    Parameters
    ----------
    system : LocallyPerturbedSystem
        Its vectors ``w_i`` must not strain the rigid-body motions of its mean system.

    Returns
    -------
    split : floquet.RigidBodySplit
        Of the mean system (``split.count`` motions; ``split.E`` (n, n_e) the elastic basis).
    elastic : LocallyPerturbedSystem
        ``system`` projected on ``split.E`` (``system`` itself without rigid-body motions).
    """
    split: RigidBodySplit = split_rigid_body(system.mean_system())
    if not split.count:
        return split, system
    # rigid-body motions must not strain the local change either
    leak = np.abs(system.vectors @ split.R).max() / max(np.abs(system.vectors).max(), 1e-300)
    if leak > 1e-8:
        raise ValueError(f"vectors: not orthogonal to the rigid-body motions of the base "
                         f"(relative {leak:.1e}); cannot deflate them")
    return split, system.project(split.E)


def _solve(sysm, Q, unfold, stable_tol, chunk, rtol_zero):
    mean = sysm.mean_system()
    split, sys_e = deflated(sysm)
    r, note = split.count, split.note
    centred = sys_e.centred()
    mean_e = centred.base
    st = ScaledState(mean_e)
    # knot intervals cut so that |lambda| h of the fastest mean-system exponent stays below
    # MAX_LAMBDA_H (the collocation's accuracy is set by it)
    lam_h = float(np.abs(np.linalg.eigvals(st.mean_block())).max(initial=0.0)) \
        * sysm.period / sysm.knots
    sub = max(1, int(np.ceil(lam_h / MAX_LAMBDA_H)))
    centred = centred.subdivided(sub)
    keys, labels = knot_intervals(centred, rtol_zero)
    block, info = knot_block(st, centred, keys, Q)
    info["subdivision"] = sub
    Phi = None
    if info["success"]:
        Nb = centred.knots // centred.repeats
        S = (per_period_samples(st, Nb, sysm.repeats, sysm.period)
             if isinstance(unfold, str) and unfold == "centroid" else 0)
        Phi, kinds, samples = streamed_monodromy(block, keys, labels, Nb, sysm.repeats,
                                                  2 * st.n, S, chunk)
        info["base_period_kinds"] = kinds
        if samples is not None:
            info["samples"] = samples
    long = PeriodicSystem.from_harmonics(mean.M, mean.C_harmonic(0).real,
                                         {0: mean.K_harmonic(0).real}, sysm.period)
    long_e = PeriodicSystem.from_harmonics(mean_e.M, mean_e.C_harmonic(0).real,
                                           {0: mean_e.K_harmonic(0).real}, sysm.period)
    return monodromy_result(long, long_e, st, Phi, info, r, note, unfold, stable_tol)


def local_fault_monodromy(system: LocallyPerturbedSystem, *, tol: float = 1e-8,
                          nodes: int = 3, unfold="base", stable_tol: float | None = None,
                          chunk: int = CHUNK, rtol_zero: float = 0.0):
    """Floquet exponents over the long period of a :class:`LocallyPerturbedSystem`, with an
    error estimate from a second solve with two more collocation nodes.

    Parameters
    ----------
    system : LocallyPerturbedSystem
        Rigid-body motions of its mean system are deflated here (the vectors ``w_i`` must
        not strain them); the remaining mean state matrix must be diagonalisable.
    tol : float
        Required error estimate of the determined multipliers (absolute, over the long
        period).  An exponent's error is about that over ``|mu| T``: the most damped
        determined modes (``|mu|`` down to ``1e2 eps`` of the largest) are the least
        accurate; the largest exponent difference between the two solves (1/s) is in the
        message and in ``result.integration["exponent_error_estimate"]``.
    nodes : int
        Gauss collocation nodes per knot interval of the first solve (order ``2 nodes``);
        the reference solve uses ``nodes + 2``.
    unfold : {"base", "centroid", "mean"} or exponents
        How the imaginary parts (known modulo ``2 pi / T``) are chosen.  ``"base"``
        (default): the member nearest an exponent of the *base-period average* system
        (each ``delta_i`` averaged over the ``repeats`` base periods at each phase: for a
        faulted gearbox, the fault spread evenly over the revolutions), itself unfolded by
        ``"centroid"`` over the base period; with ``repeats`` 1 this is ``"centroid"``.
        Over a long period the families are dense (spacing ``1 / T``), so the centroid rule
        applied there would shift a mode by whole multiples of ``1 / T`` wherever its
        base-period modulation moves the rounded centroid; a local change moves the
        exponents far less than ``1 / (2 T)`` from the averaged system's.  ``"centroid"``:
        Hill's eigenvector-centred member of each family, from ``Phi(t)`` sampled at
        ``4 k + 64`` times or more over the period, ``k`` the largest carrier harmonic of
        the determinable modes (the default route's rule; ``"mean"`` when the knots allow
        no such sampling); ``"mean"``: the member nearest an eigenvalue of the mean system.
    chunk : int
        Knot intervals processed together (memory).
    rtol_zero : float
        ``delta`` values below this fraction of the largest count as zero (default exact
        zeros only).

    Returns
    -------
    LongPeriodFloquet
        ``result`` (the reference solve; exponents over the long period, multipliers below
        round-off of the largest NaN and named), ``coarse``, ``error_estimate`` (the largest
        difference of the determined multipliers between the two solves), ``success`` when
        it is at most ``tol``.
    """
    if not isinstance(system, LocallyPerturbedSystem):
        raise TypeError(f"system: expected a LocallyPerturbedSystem, got "
                        f"{type(system).__name__}")
    if isinstance(nodes, bool) or not isinstance(nodes, int | np.integer) or nodes < 1:
        raise ValueError(f"nodes: expected an integer >= 1, got {nodes!r}")
    stable_tol = STABLE_TOL if stable_tol is None else stable_tol
    tic = time.perf_counter()
    reference = None
    unfold_note = ""
    if isinstance(unfold, str) and unfold == "base":
        if system.repeats == 1:
            unfold = "centroid"
        else:
            reference = _solve(system.base_average(), int(nodes) + 2, "centroid",
                               stable_tol, int(chunk), rtol_zero)
            ex = np.asarray(reference.exponents)
            if not np.isfinite(ex).all():
                unfold = "mean"  # the averaged system lost multipliers itself
                unfold_note = (f"; unfolded on the mean system (the base-period average "
                               f"system lost {int(np.sum(~np.isfinite(ex)))} multipliers "
                               f"below round-off)")
            else:
                unfold = ex
    coarse = _solve(system, int(nodes), unfold, stable_tol, int(chunk), rtol_zero)
    fine = _solve(system, int(nodes) + 2, unfold, stable_tol, int(chunk), rtol_zero)
    a, b = np.asarray(coarse.multipliers), np.asarray(fine.multipliers)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size and a.size == b.size:
        ia, ib = match_exponents(a, b)
        err = float(np.abs(a[ia] - b[ib]).max())
        err_ex = float(np.abs(np.log(a[ia] / b[ib])).max()) / system.period
    else:
        err = err_ex = float("nan")
    ok = bool(np.isfinite(err) and err <= tol)
    n_all = np.asarray(fine.multipliers).size
    info = fine.integration
    info["exponent_error_estimate"] = err_ex
    msg = (f"{b.size} of {n_all} multipliers determined (the others below round-off); they "
           f"agree to {err:.2e} between {nodes} and {nodes + 2} collocation nodes"
           + ("" if ok else f" (required <= {tol:g})")
           + f" (exponents to {err_ex:.1e} 1/s)"
           + f"; {info.get('intervals')} distinct of {info.get('knots')} knot intervals"
           + (f" (each of the system's cut into {info['subdivision']})"
              if info.get("subdivision", 1) > 1 else "")
           + f", {info.get('base_period_kinds')} kinds of base period" + unfold_note)
    return LongPeriodFloquet(fine, coarse, err, tol, ok, msg, time.perf_counter() - tic)
