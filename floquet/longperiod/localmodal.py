"""Transient (free-response) lines of a locally perturbed system over its long period.

The free response of a :class:`~floquet.longperiod.localfault.LocallyPerturbedSystem` (a
periodic base plus piecewise-linear rank-one stiffness changes on a knot grid over
``T = N_rep T_b``) from ``y(0) = y0`` is, as in :mod:`floquet.longperiod.modal`,

    s(t) = sum_k c_k exp(lambda_k t) [C(t) Phi(t) v_k exp(-lambda_k t)],

the bracket ``T``-periodic.  Here ``Phi`` comes from the knot-interval propagators of
:mod:`floquet.longperiod.localfault` (exponential Gauss collocation, the stiffness exact on
every knot interval, no Fourier series): the monodromy is their ordered product and ``C(t_s)
Phi(t_s)`` at ``Ps`` equally spaced times (a divisor of the knots per base period in each
base period) is formed from the per-base-period partial products with the output rows
applied first, so only ``Ps x p x 2n`` numbers are stored.  The eigenvectors ``v_k`` of the
monodromy, the initial-state projection ``c = V^-1 y0``, the FFT of the bracket into
harmonics of ``1 / T``, the unfolding on the time-averaged system's eigenvalues (one-to-one,
each mode labelled by the one it is matched to) and the left-out modes are those of
:func:`floquet.longperiod.modal.sampled_lines` and
:func:`floquet.longperiod.modal.transient_result`.

Error estimate per mode and output: the largest change of a line amplitude between ``Q``
and ``Q + 2`` collocation nodes (the ``Q``-node solve's error; the ``Q + 2`` one is
reported) and between the ``Ps``-point transform and that of every other sample (the
aliasing of the sampled bracket: the kinks of the stiffness spread its spectrum; an odd
``Ps`` has no every-other subset, and ``success`` then needs the tail indicator instead).
A mode whose lines change by more than ``tol`` of the output's ``scale`` is left out
(``"inaccurate"``); multipliers below round-off of the largest (``|mu| < 1e2 eps
||Phi(T)||``, modes damped by more than ~31 / T) are left out too (``"underflow"``).

Output rows may vary in time: as Fourier rows of the long period
(:class:`floquet.modal.Outputs`, summed exactly at the samples) and as rows times a periodic
factor given by its Fourier coefficients (``modulated_rows``, ``modulation``: a mesh force
``k(t) u`` with the kinked, piecewise-linear stiffness, whose samples would alias; its lines
are the convolution of the factor's coefficients with those of the smooth ``u``).

Cost: the distinct knot-interval propagators at ``Q`` and ``Q + 2`` nodes, computed and
multiplied a few base phases at a time
(:func:`floquet.longperiod._knots.streamed_monodromy`), the two ordered products, ``Ps``
products of ``p x 2n`` rows; memory the partial products (``8 kinds S (2n)^2`` bytes, ``S``
samples per base period) and the ``Ps x p x 2n`` sampled rows.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from floquet._linalg import real_modal_form
from floquet._propagate import ScaledState
from floquet.errors import ShapeError
from floquet.longperiod._knots import (
    CHUNK,
    knot_block,
    knot_intervals,
    smallest_divisor_at_least,
    streamed_monodromy,
)
from floquet.longperiod.localfault import MAX_LAMBDA_H, LocallyPerturbedSystem, deflated
from floquet.longperiod.modal import (
    LongPeriodTransient,
    output_samples,
    sampled_lines,
    transient_result,
)
from floquet.modal import Outputs

__all__ = ["local_fault_transient"]

#: The tail-indicator limit of ``success`` when the aliasing cannot be estimated by every
#: other sample (an odd number of samples): :func:`floquet.longperiod.modal.transient_result`'s.
TAIL_MAX = 1e-4


def local_fault_transient(system: LocallyPerturbedSystem, y0, outputs: Outputs, *,
                          modulated_rows=None, modulation=None,
                          nodes: int = 3, tol: float = 1e-6,
                          samples: int | None = None, fmax_hz: float | None = None,
                          scale=None, chunk: int = CHUNK) -> LongPeriodTransient:
    """Lines of the free response from ``y0`` over the long period of ``system``.

    Parameters
    ----------
    system : LocallyPerturbedSystem
        Rigid-body motions of its mean system are split off (their motion is a drift, no
        line; the vectors ``w_i`` must not strain them); the remaining mean state matrix
        must be diagonalisable.
    y0 : array_like, shape (2n,)
        State ``[x, x']`` at ``t = 0``.
    outputs : floquet.modal.Outputs
        Rows on ``[x, x']`` (harmonics of the long period), derivatives, names, units.
    modulated_rows : array_like, shape (p, 2n), optional
        Rows ``D_i`` whose output is multiplied by a periodic factor ``g_i(t)``: output
        ``i`` is ``C_i(t) y + g_i(t) D_i y`` (e.g. a mesh force ``k(t) u`` with a kinked
        ``k``, whose samples would alias).  Its lines are the convolution of ``g_i``'s
        Fourier coefficients with the lines of ``D_i y`` (smooth), exact for the factor;
        derivative 0 for those outputs.
    modulation : callable, optional
        ``modulation(l)`` with integer harmonics ``l`` (L,) of ``1 / T`` returns the
        complex coefficients (p, L) of ``g_i(t) = sum_l g_il exp(i l w t)``.
    nodes : int
        Gauss collocation nodes ``Q`` per knot interval of the check solve; the reported
        one uses ``Q + 2``.
    tol : float
        A mode is reported when its line amplitudes change by at most ``tol`` times
        ``scale`` (per output) between the two solves and with every other sample.
    samples : int, optional
        Samples per long period, at least (rounded up to ``N_rep`` times a divisor of the
        knots per base period; the knots are cut further if they are too few); default
        four times the highest harmonic of ``1 / T`` expected in a line: the fastest
        mean-system frequency, plus twice the base's and the rows' harmonics, plus 4.
    fmax_hz : float, optional
        Only lines with ``|f| <= fmax_hz`` enter the estimate and ``scale``.
    scale : array_like, shape (p,), optional
        ``tol`` is relative to the larger of this amplitude and the strongest determined
        free line of the band, per output.
    chunk : int
        Knot intervals whose propagators are computed together.

    Returns
    -------
    floquet.longperiod.modal.LongPeriodTransient
        ``success`` does not use ``tail`` (the kinks of the stiffness give the lines a
        slowly decaying spectrum; the every-other-sample comparison estimates the
        aliasing instead), except with an odd number of samples (no every-other subset:
        ``tail <= 1e-4`` is then required, and the message says so); modes over ``tol``
        are left out, not failed.  ``info``:
        ``knots``, ``distinct_intervals``, ``subdivision``, ``base_period_kinds``,
        ``nodes``, ``state_size``, ``rigid_body``, ``samples_per_base_period``,
        ``propagators_s`` (collocation and products, both solves).
    """
    tic = time.perf_counter()
    y0 = _checked(system, y0, outputs, nodes)
    split, sys_e = deflated(system)
    E = split.E if split.count else np.eye(system.n)
    st = ScaledState(sys_e.mean_system())
    reference = np.linalg.eigvals(st.mean_block())
    grid = _sample_grid(system, sys_e.centred(), outputs, reference, samples)
    to_state = _scaled_to_state(st, E)
    rows = _OutputRows(outputs, to_state, grid.Ps, modulated_rows, modulation)
    z0 = _scaled_initial_state(system, E, st, y0)
    runs, half, info = _solves(st, grid, rows, reference, z0, system.period, int(nodes),
                               int(chunk))
    info["rigid_body"] = int(split.count)
    info = {k: info[k] for k in ("knots", "distinct_intervals", "subdivision",
                                 "base_period_kinds", "nodes", "state_size", "rigid_body",
                                 "samples_per_base_period", "propagators_s")}
    between = f"{nodes} and {nodes + 2} collocation nodes per knot interval"
    notes, tail_max = [], np.inf
    if half is None:
        # an odd number of samples has no every-other subset: the aliasing is judged by
        # the tail indicator instead (floquet.longperiod.modal's limit)
        tail_max = TAIL_MAX
        notes.append(f"aliasing not estimated by every other sample ({grid.Ps} samples, "
                     f"odd): success needs the tail indicator <= {TAIL_MAX:g}")
    else:
        between += f" and with every other of the {grid.Ps} samples"
    return transient_result(runs[int(nodes) + 2], [runs[int(nodes)], half], reference,
                            outputs, system.period, tol=float(tol), fmax_hz=fmax_hz,
                            scale=scale, system=system.base, split=split, y0=y0,
                            between=between, notes=notes, info=info, tic=tic,
                            tail_max=tail_max)


def _checked(system, y0, outputs, nodes) -> np.ndarray:
    """The arguments checked; ``y0`` as a float array (2n,)."""
    if not isinstance(system, LocallyPerturbedSystem):
        raise TypeError(f"system: expected a LocallyPerturbedSystem, got "
                        f"{type(system).__name__}")
    if not isinstance(outputs, Outputs):
        raise TypeError("outputs: expected a floquet.modal.Outputs")
    if isinstance(nodes, bool) or not isinstance(nodes, int | np.integer) or nodes < 1:
        raise ValueError(f"nodes: expected an integer >= 1, got {nodes!r}")
    n = system.n
    if outputs.state_size != 2 * n:
        raise ShapeError("outputs", f"rows act on a state of size {outputs.state_size}, the "
                         f"system's is {2 * n}")
    y0 = np.asarray(y0, float)
    if y0.shape != (2 * n,) or not np.all(np.isfinite(y0)):
        raise ShapeError("y0", f"expected a finite vector of shape ({2 * n},), got "
                         f"{y0.shape}")
    return y0


@dataclass(frozen=True)
class _Grid:
    """The knots cut ``sub`` times (``centred``), ``S`` samples per base period, ``Ps``
    over the long period, ``Nb`` knots per base period."""

    centred: LocallyPerturbedSystem
    sub: int
    S: int
    Ps: int
    Nb: int


def _sample_grid(system, centred, outputs, reference, samples) -> _Grid:
    """Samples enough for the fastest mean frequency and the base's and rows' harmonics, on
    knots cut so that ``|lambda| h`` stays below :data:`MAX_LAMBDA_H` and the samples per
    base period divide the knots."""
    T = system.period
    reps = system.repeats
    Jb = int(system.base.max_harmonic or 0) * reps
    L_out = int(max((abs(int(v)) for v in outputs.rows), default=0))
    if samples is None:
        kmax = np.abs(reference.imag).max(initial=0.0) / (2 * np.pi / T) + 2 * Jb + L_out + 4
        samples = int(np.ceil(4 * kmax))
    want = -(-int(samples) // reps)
    lam_h = float(np.abs(reference).max(initial=0.0)) * T / system.knots
    sub = max(1, int(np.ceil(lam_h / MAX_LAMBDA_H)))
    Nb0 = system.knots // reps
    while smallest_divisor_at_least(Nb0 * sub, want) == 0:
        sub += 1
    centred = centred.subdivided(sub)
    Nb = centred.knots // reps
    S = smallest_divisor_at_least(Nb, want)
    return _Grid(centred, sub, S, reps * S, Nb)


def _scaled_to_state(st: ScaledState, E) -> np.ndarray:
    """``[x, x'] = blockdiag(E, E) [L^-T y1, s L^-T y2]``: (2n, 2 n_e) from the scaled
    elastic state."""
    n, ne = E.shape
    to_state = np.zeros((2 * n, 2 * ne))
    to_state[:n, :ne] = E @ st.Li.T
    to_state[n:, ne:] = st.s * (E @ st.Li.T)
    return to_state


def _scaled_initial_state(system, E, st: ScaledState, y0) -> np.ndarray:
    """The initial state in the scaled elastic state (M-orthogonal projection of x, x')."""
    n = system.n
    Mf = np.asarray(system.base.M, float)
    Ep = np.linalg.solve(E.T @ Mf @ E, E.T @ Mf)
    return np.concatenate([st.L.T @ (Ep @ y0[:n]), st.L.T @ (Ep @ y0[n:]) / st.s])


class _OutputRows:
    """Output rows at the samples on the scaled elastic state (``Cz`` (Ps, p + p_mod, m)),
    the modulated rows appended as hidden outputs folded back by :meth:`modulate`."""

    def __init__(self, outputs, to_state, Ps, modulated_rows, modulation):
        Cz = output_samples(outputs, to_state, Ps)
        p, m = outputs.p, to_state.shape[1]
        n2 = to_state.shape[0]
        self.p, self.Ps = p, Ps
        if (modulated_rows is None) != (modulation is None):
            raise ValueError("modulated_rows/modulation: give both or neither")
        if modulated_rows is not None:
            D = np.asarray(modulated_rows, float)
            if D.shape != (p, n2):
                raise ShapeError("modulated_rows", f"expected shape ({p}, {n2}), got "
                                 f"{D.shape}")
            mod = np.flatnonzero(np.abs(D).max(axis=1) > 0)
            if np.any(np.asarray(outputs.derivative)[mod]):
                raise ValueError("modulated_rows: only on outputs without a time derivative")
            ll = np.arange(-(Ps - 1), Ps)
            G = np.asarray(modulation(ll), complex)
            if G.shape != (p, ll.size):
                raise ShapeError("modulation", f"expected coefficients of shape ({p}, "
                                 f"{ll.size}), got {G.shape}")
            Cz = np.concatenate([Cz, np.broadcast_to(D[mod] @ to_state, (Ps, mod.size, m))],
                                axis=1)
            deriv = np.concatenate([np.asarray(outputs.derivative, int),
                                    np.zeros(mod.size, int)])
        else:
            mod, G = np.zeros(0, int), None
            deriv = np.asarray(outputs.derivative, int)
        self.Cz = np.ascontiguousarray(Cz)
        self.mod, self.G, self.deriv = mod, G, deriv

    def __call__(self, idx):
        return self.Cz[idx]

    def modulate(self, run):
        """Fold the hidden outputs' lines into theirs: conv(g_i, lines of D_i y)."""
        if run is None or not self.mod.size:
            return run
        from scipy.signal import fftconvolve  # lazy: scipy.signal takes ~1 s to import

        p, Ps = self.p, self.Ps
        lam_r, mu_r, st_r, amp, hs = run
        out = amp[:p].copy()
        A = np.nan_to_num(amp[p:])  # (len(mod), N, L)
        L = hs.size
        for a, i in enumerate(self.mod):
            # sum_{h'} g_{h - h'} A_{h'} for h, h' in hs: g at l = h - h' in [-(L-1), L-1]
            g = self.G[i, Ps - 1 - (L - 1):Ps - 1 + L]
            c = fftconvolve(A[a], g[None, :], axes=1)[:, L - 1:2 * L - 1]
            out[i] = out[i] + np.where(np.isfinite(amp[p + a]), c, np.nan)
        return lam_r, mu_r, st_r, out, hs


def _solves(st, grid: _Grid, rows: _OutputRows, reference, z0, T: float, nodes: int,
            chunk: int):
    """The lines of the ``nodes`` and ``nodes + 2`` solves over the period ``T`` (and of
    every other sample of the latter, None for an odd sample count) and the run details."""
    m = 2 * st.n
    reps = grid.centred.repeats
    Psi = real_modal_form(st.mean_block())[0]
    zm = np.linalg.solve(Psi, z0)
    keys, labels = knot_intervals(grid.centred, 0.0)
    runs, t_prod, kinds = {}, 0.0, 0
    half = None
    for Q in (nodes, nodes + 2):
        t1 = time.perf_counter()
        block, _ = knot_block(st, grid.centred, keys, Q)
        Phi, kinds, CPhi = streamed_monodromy(block, keys, labels, grid.Nb, reps, m, grid.S,
                                              chunk, rows)
        t_prod += time.perf_counter() - t1
        # eigen-decomposition in the mean system's modal coordinates (near-normal: the
        # round-off threshold of the multipliers is relative to ||Phi|| there)
        Phi = np.linalg.solve(Psi, Phi @ Psi)
        CPhi = CPhi @ Psi
        runs[Q] = rows.modulate(sampled_lines(Phi, CPhi, reference, T, zm, rows.deriv))
        if Q == nodes + 2 and grid.Ps % 2 == 0:
            half = rows.modulate(sampled_lines(Phi, CPhi[::2], reference, T, zm, rows.deriv))
        del CPhi
    info = {"knots": int(grid.centred.knots), "distinct_intervals": int(len(keys)),
            "subdivision": int(grid.sub), "base_period_kinds": int(kinds),
            "nodes": (nodes, nodes + 2), "state_size": int(m),
            "samples_per_base_period": int(grid.S), "propagators_s": t_prod}
    return runs, half, info
