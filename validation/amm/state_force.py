"""A state-dependent generalized force in the AMM time integration (e.g. the rolling-element
bearings of :mod:`validation.amm.rolling`): ``simulate(..., state_force=F)``."""

from __future__ import annotations

import numpy as np

__all__ = ["with_state_force"]


def with_state_force(rhs, jac, Minv, state_force, x_ref):
    """``rhs`` and ``jac`` of the first-order system in ``y = [x - x_ref, v]`` with
    ``M^-1 state_force(t, x, v)`` added to the accelerations (``x = x_ref + y[:n]``), and
    ``M^-1 dF/dx``, ``M^-1 dF/dv`` added to the Jacobian when ``state_force`` has a method
    ``jacobian(t, x, v) -> (dF/dx, dF/dv)`` (each (n, n)).

    Parameters
    ----------
    rhs, jac : callable
        ``(t, y) -> (2n,)`` and ``(t, y) -> (2n, 2n)``.
    Minv : (n, n) array
        Inverse mass matrix.
    state_force : callable
        ``(t, x, v) -> (n,)`` generalized force (N, N m).
    x_ref : (n,) array
        The reference state the integrated coordinates are measured from.

    Notes
    -----
    A ``state_force`` with a method ``premultiplied(Minv, x_ref)`` that returns
    ``(add_rhs, add_jac)`` (not None) supplies the same terms in place instead:
    ``add_rhs(t, y, out)`` adds ``M^-1 F`` to ``out[n:]``, ``add_jac(t, y, J)`` adds
    ``M^-1 dF/dx`` to ``J[n:, :n]`` (no velocity dependence), e.g. the compiled law of
    :mod:`validation.amm.rolling_kernel`.
    """
    n = x_ref.size
    fast = getattr(state_force, "premultiplied", None)
    fast = fast(Minv, x_ref) if fast is not None else None
    if fast is not None:  # in-place terms (a compiled law): same equations, fewer calls
        add_rhs, add_jac = fast

        def rhs_p(t, y):
            out = rhs(t, y)
            add_rhs(t, y, out)
            return out

        def jac_p(t, y):
            J = jac(t, y)
            add_jac(t, y, J)
            return J

        return rhs_p, jac_p
    sf_jac = getattr(state_force, "jacobian", None)

    def rhs_s(t, y):
        out = rhs(t, y)
        out[n:] += Minv @ np.asarray(state_force(t, x_ref + y[:n], y[n:]), float).reshape(n)
        return out

    def jac_s(t, y):
        J = jac(t, y)
        if sf_jac is not None:
            dx, dv = sf_jac(t, x_ref + y[:n], y[n:])
            J[n:, :n] += Minv @ dx
            J[n:, n:] += Minv @ dv
        return J

    return rhs_s, jac_s
