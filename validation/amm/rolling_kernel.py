"""Compiled (numba) law of the rolling-element bearings of :mod:`validation.amm.rolling`.

The same equations as :class:`validation.amm.rolling.RollingBearingForces`'s numpy path (the
reference it is tested against to 1e-12): cage angle with per-revolution slip, element
angles, the spalls' extra clearance (the tabulated profile of
:class:`models.bearings.defects.SpallTable`, wrapped and linearly interpolated), approach,
Hertzian loads ``Q_j = K cos(alpha) delta_j^n``, the bearing loads ``F(u)`` and the tangent
stiffness ``dF/du``, for all bearings in one call. In the time integration one call per
right-hand side adds ``M^-1 (R^T K_lin R x - R^T F(R x))`` to the accelerations in place
(:meth:`CompiledLaw.add_accelerations`), so the per-call cost is one small compiled
function instead of some forty numpy operations.

numba is imported here only: :mod:`validation.amm.rolling` imports this module when a
compiled law is asked for (``compiled=True``, the default), so importing the package stays
fast. Compiled functions are cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["CompiledLaw"]

_TWO_PI = 2.0 * math.pi
# columns of the per-element table
_J_OFF, _CA, _C2, _KCA, _N, _K = range(6)
# columns of the per-bearing table
_CAGE_ORDER, _OFFSET, _LOC, _DEPTH, _CENTRE, _SHAFT, _SPIN, _SLIP, _NSLIP, _FIRST = range(10)
_LOC_CODE = {None: 0.0, "outer": 1.0, "inner": 2.0, "element": 3.0}


@numba.njit(cache=True)
def _table(grid, values, offset):
    """Linear interpolation of one spall table at ``offset`` (rad) wrapped to [-pi, pi)."""
    x = (offset + math.pi) % _TWO_PI - math.pi
    g = grid.size
    j = np.searchsorted(grid, x, side="right") - 1
    if j < 0:
        j = 0
    elif j > g - 2:
        j = g - 2
    return values[j] + (x - grid[j]) * (values[j + 1] - values[j]) / (grid[j + 1] - grid[j])


@numba.njit(cache=True)
def _contacts(th, u, bidx, ef, bp, sstart, sfactor, sgrid, svals, cs, sn, d):
    """Fill ``cs``, ``sn`` and the compression ``d`` (m, 0 without contact) of every element
    at motor angle ``th`` (rad) and bearing displacements ``u`` (m, (2 n_b,))."""
    nb = bp.shape[0]
    cage = np.empty(nb)
    for b in range(nb):
        phi = bp[b, _CAGE_ORDER] * th
        if bp[b, _SLIP] > 0.0:
            k = int(math.floor(phi / _TWO_PI))
            nf = int(bp[b, _NSLIP])
            if k < 0:
                k = 0
            elif k > nf - 1:
                k = nf - 1
            phi = sstart[b, k] + sfactor[b, k] * (phi - _TWO_PI * k)
        cage[b] = bp[b, _OFFSET] + phi
    for e in range(bidx.size):
        b = bidx[e]
        psi = cage[b] + ef[e, _J_OFF]
        c, s = math.cos(psi), math.sin(psi)
        cs[e], sn[e] = c, s
        delta = ef[e, _CA] * (u[2 * b] * c + u[2 * b + 1] * s - ef[e, _C2])
        loc = bp[b, _LOC]
        if loc == 1.0:
            delta -= bp[b, _DEPTH] * _table(sgrid[b], svals[b], psi - bp[b, _CENTRE])
        elif loc == 2.0:
            delta -= bp[b, _DEPTH] * _table(sgrid[b], svals[b], psi - bp[b, _CENTRE]
                                            - bp[b, _SHAFT] * th)
        elif loc == 3.0 and e == int(bp[b, _FIRST]):
            gam = bp[b, _CENTRE] + bp[b, _SPIN] * (cage[b] - bp[b, _OFFSET])
            delta -= bp[b, _DEPTH] * (_table(sgrid[b], svals[b], gam)
                                      + _table(sgrid[b], svals[b], gam - math.pi))
        d[e] = delta if delta > 0.0 else 0.0


@numba.njit(cache=True)
def _loads(th, u, bidx, ef, bp, sstart, sfactor, sgrid, svals, fb):
    """Bearing loads ``F(u)`` (N) into ``fb`` (2 n_b,): y, z per bearing."""
    ne = bidx.size
    cs, sn, d = np.empty(ne), np.empty(ne), np.empty(ne)
    _contacts(th, u, bidx, ef, bp, sstart, sfactor, sgrid, svals, cs, sn, d)
    fb[:] = 0.0
    for e in range(ne):
        if d[e] > 0.0:
            q = ef[e, _KCA] * d[e] ** ef[e, _N]
            b = bidx[e]
            fb[2 * b] += q * cs[e]
            fb[2 * b + 1] += q * sn[e]


@numba.njit(cache=True)
def _tangent(th, u, bidx, ef, bp, sstart, sfactor, sgrid, svals, kt):
    """Block-diagonal tangent stiffness ``dF/du`` (N/m) into ``kt`` (2 n_b, 2 n_b)."""
    ne = bidx.size
    cs, sn, d = np.empty(ne), np.empty(ne), np.empty(ne)
    _contacts(th, u, bidx, ef, bp, sstart, sfactor, sgrid, svals, cs, sn, d)
    kt[:, :] = 0.0
    for e in range(ne):
        if d[e] > 0.0:
            n = ef[e, _N]
            w = n * ef[e, _K] * d[e] ** (n - 1.0) * ef[e, _CA] ** 2
            i = 2 * bidx[e]
            kt[i, i] += w * cs[e] * cs[e]
            kt[i, i + 1] += w * cs[e] * sn[e]
            kt[i + 1, i + 1] += w * sn[e] * sn[e]
    for b in range(bp.shape[0]):
        kt[2 * b + 1, 2 * b] = kt[2 * b, 2 * b + 1]


#: entries of the header of the packed integer array (:func:`_pack`)
_HEADER = 17


@numba.njit(cache=True)
def _views(P, I):
    """The arrays packed by :func:`_pack` into ``P`` (float) and ``I`` (int): one call
    passes two arrays instead of a dozen (a compiled function's call cost grows with its
    arguments)."""
    n, m, nb, ne, g, w = I[0], I[1], I[2], I[3], I[4], I[5]
    o = I[6:_HEADER]
    u0 = P[o[0]:o[0] + m]
    R = P[o[1]:o[1] + m * n].reshape((m, n))
    c0 = P[o[2]:o[2] + n]
    A = P[o[3]:o[3] + n * n].reshape((n, n))
    B = P[o[4]:o[4] + n * m].reshape((n, m))
    ef = P[o[5]:o[5] + ne * 6].reshape((ne, 6))
    bp = P[o[6]:o[6] + nb * 10].reshape((nb, 10))
    sstart = P[o[7]:o[7] + nb * w].reshape((nb, w))
    sfactor = P[o[8]:o[8] + nb * w].reshape((nb, w))
    sgrid = P[o[9]:o[9] + nb * g].reshape((nb, g))
    svals = P[o[10]:o[10] + nb * g].reshape((nb, g))
    bidx = I[_HEADER:_HEADER + ne]
    return n, u0, R, c0, A, B, bidx, ef, bp, sstart, sfactor, sgrid, svals


@numba.njit(cache=True)
def _add_accelerations(th, y, out, P, I):
    """``out[n:] += c0 + A y[:n] - B F(u0 + R y[:n])`` (the rolling bearings' part of the
    accelerations: ``A = M^-1 R^T K_lin R``, ``B = M^-1 R^T``, ``c0 = A x_ref``,
    ``u0 = R x_ref``; packed in ``P``, ``I``)."""
    n, u0, R, c0, A, B, bidx, ef, bp, sstart, sfactor, sgrid, svals = _views(P, I)
    m = R.shape[0]
    u = np.empty(m)
    for i in range(m):
        acc = u0[i]
        for j in range(n):
            acc += R[i, j] * y[j]
        u[i] = acc
    fb = np.empty(m)
    _loads(th, u, bidx, ef, bp, sstart, sfactor, sgrid, svals, fb)
    for i in range(n):
        acc = c0[i]
        for j in range(n):
            acc += A[i, j] * y[j]
        for j in range(m):
            acc -= B[i, j] * fb[j]
        out[n + i] += acc


@numba.njit(cache=True)
def _tangent_at(th, y, P, I, kt):
    """:func:`_tangent` at the displacements ``u0 + R y[:n]`` (packed as in
    :func:`_add_accelerations`)."""
    n, u0, R, c0, A, B, bidx, ef, bp, sstart, sfactor, sgrid, svals = _views(P, I)
    m = R.shape[0]
    u = np.empty(m)
    for i in range(m):
        acc = u0[i]
        for j in range(n):
            acc += R[i, j] * y[j]
        u[i] = acc
    _tangent(th, u, bidx, ef, bp, sstart, sfactor, sgrid, svals, kt)


@numba.njit(cache=True)
def _loads_along(th, U, bidx, ef, bp, sstart, sfactor, sgrid, svals, out):
    """:func:`_loads` at each motor angle ``th[k]`` with displacements ``U[k]`` into
    ``out[k]`` ((n_t, 2 n_b))."""
    for k in range(th.size):
        _loads(th[k], U[k], bidx, ef, bp, sstart, sfactor, sgrid, svals, out[k])


def _pack(law_args, u0, R, c0, A, B):
    """``(P, I)``: the law's arrays and the integration's matrices in one float and one
    int array (:func:`_views`)."""
    bidx, ef, bp, sstart, sfactor, sgrid, svals = law_args
    n, m = A.shape[0], R.shape[0]
    parts = [u0, R, c0, A, B, ef, bp, sstart, sfactor, sgrid, svals]
    sizes = [np.asarray(a).size for a in parts]
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    P = np.concatenate([np.ascontiguousarray(a, dtype=float).ravel() for a in parts])
    head = [n, m, bp.shape[0], bidx.size, sgrid.shape[1], sstart.shape[1], *offsets]
    I = np.concatenate([np.array(head, dtype=np.int64), bidx.astype(np.int64)])
    return P, I


def _pad(rows, width):
    out = np.zeros((len(rows), max(width, 2)))
    for i, r in enumerate(rows):
        out[i, :r.size] = r
    return out


class CompiledLaw:
    """The bearing law of a :class:`validation.amm.rolling.RollingBearingForces`, compiled.

    Parameters
    ----------
    forces : RollingBearingForces
        Its ``parts`` (per bearing), element tables and station rows ``R`` (2 n_b, n).
    """

    def __init__(self, forces):
        parts, nb = forces.parts, forces.nb
        self.motor_angle = forces.motor_angle
        self.R = np.ascontiguousarray(forces.R, dtype=float)
        self.nb = nb
        ef = np.column_stack([forces.j_off, forces.e_ca, forces.e_c2, forces.e_Kca,
                              forces.e_n, forces.e_K]) if nb else np.zeros((0, 6))
        bp = np.zeros((nb, 10))
        starts, factors, grids, values = [], [], [], []
        for b, q in enumerate(parts):
            cage, spall = q["cage"], q["spall"]
            bp[b, [_CAGE_ORDER, _OFFSET, _SHAFT, _SPIN, _FIRST]] = (
                q["cage_order"], q["offset"], q["shaft_ratio"], q["spin_per_cage"],
                forces.first[b])
            bp[b, _SLIP], bp[b, _NSLIP] = cage.slip, cage.factor.size
            starts.append(np.asarray(cage.start, float))
            factors.append(np.asarray(cage.factor, float))
            if spall is None:
                grids.append(np.array([-math.pi, math.pi]))
                values.append(np.zeros(2))
            else:
                loc, depth, table, centre = spall
                bp[b, [_LOC, _DEPTH, _CENTRE]] = (_LOC_CODE[loc], depth, centre)
                grids.append(np.asarray(table.grid, float))
                values.append(np.asarray(table.values, float))
        width = max([g.size for g in grids], default=2)
        # a shorter table is padded by repeating its last point past +pi (never reached)
        grids = [np.concatenate([g, math.pi + np.arange(1, width - g.size + 1)]) for g in grids]
        values = [np.concatenate([v, np.full(width - v.size, v[-1])]) for v in values]
        self.args = (np.ascontiguousarray(forces.bidx, dtype=np.int64), np.ascontiguousarray(ef),
                     bp, _pad(starts, max([s.size for s in starts], default=2)),
                     _pad(factors, max([f.size for f in factors], default=2)),
                     _pad(grids, width), _pad(values, width))

    def _theta(self, t) -> float:
        return float(self.motor_angle(t))

    def loads(self, t: float, u) -> np.ndarray:
        """``F(u)`` (N, (2 n_b,)) at time ``t`` (s), bearing displacements ``u`` (m)."""
        fb = np.empty(2 * self.nb)
        _loads(self._theta(t), np.ascontiguousarray(u, dtype=float), *self.args, fb)
        return fb

    def tangent(self, t: float, u) -> np.ndarray:
        """``dF/du`` (N/m, (2 n_b, 2 n_b)) at time ``t`` (s), displacements ``u`` (m)."""
        kt = np.empty((2 * self.nb, 2 * self.nb))
        _tangent(self._theta(t), np.ascontiguousarray(u, dtype=float), *self.args, kt)
        return kt

    def loads_along(self, t, U) -> np.ndarray:
        """``F`` (N, (n_t, 2 n_b)) at times ``t`` (s, (n_t,)), displacements ``U`` (m,
        (n_t, 2 n_b))."""
        th = np.asarray(self.motor_angle(np.asarray(t, float)), float).reshape(-1)
        out = np.empty((th.size, 2 * self.nb))
        _loads_along(th, np.ascontiguousarray(U, dtype=float), *self.args, out)
        return out

    def premultiplied(self, Minv, x_ref, RtKlR):
        """The right-hand side and Jacobian terms of the bearings in the first-order system
        in ``y = [x - x_ref, v]`` (:func:`validation.amm.state_force.with_state_force`).

        Parameters
        ----------
        Minv : (n, n) array
            Inverse mass matrix.
        x_ref : (n,) array
            Reference state of the integrated coordinates.
        RtKlR : (n, n) array
            ``R^T K_lin R``: the linear bearing springs the law replaces.

        Returns
        -------
        add_rhs : callable
            ``(t, y, out)``: adds ``M^-1 F_gen`` to ``out[n:]`` in place.
        add_jac : callable
            ``(t, y, J)``: adds ``M^-1 dF_gen/dx`` to ``J[n:, :n]`` in place.
        """
        n = x_ref.size
        R = self.R
        A = Minv @ RtKlR
        B = Minv @ R.T
        P, I = _pack(self.args, R @ x_ref, R, A @ x_ref, A, B)
        angle, nb2 = self.motor_angle, 2 * self.nb

        def add_rhs(t, y, out):
            _add_accelerations(float(angle(t)), y, out, P, I)

        def add_jac(t, y, J):
            kt = np.empty((nb2, nb2))
            _tangent_at(float(angle(t)), y, P, I, kt)
            J[n:, :n] += A - B @ kt @ R

        return add_rhs, add_jac
