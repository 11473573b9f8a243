"""Backlash dead zone of Eqs. 10-11 and the mesh force of Eq. 12.

``u_c`` is half the backlash; ``lam`` (lambda) the relative stiffness inside the dead zone.
"""

from __future__ import annotations

import numpy as np

__all__ = ["backlash_displacement", "backlash_velocity", "mesh_force"]


def backlash_displacement(u, u_c: float, lam: float):
    """f(u) of Eq. 10 (m); continuous, slope 1 outside and ``lam`` inside |u| <= u_c."""
    u = np.asarray(u, float)
    return np.where(
        u > u_c, u - (1 - lam) * u_c, np.where(u < -u_c, u + (1 - lam) * u_c, lam * u)
    )


def backlash_velocity(u, du, u_c: float, lam: float):
    """f(u') of Eq. 11 (m/s): ``du`` in contact, ``lam * du`` inside the dead zone."""
    u = np.asarray(u, float)
    return np.where(np.abs(u) > u_c, du, lam * np.asarray(du, float))


def mesh_force(u, du, k, c, u_c: float, lam: float):
    """F = k f(u) + c f(u') (Eq. 12), N; compression positive."""
    return k * backlash_displacement(u, u_c, lam) + c * backlash_velocity(u, du, u_c, lam)
