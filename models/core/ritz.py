"""The DOF layout of lumped-torsion, Ritz-shaft models (the AMM and the Exudyn modal model)
and its kinematic map from point coordinates.

DOFs (Eqs. 1-2): the torsional angles ``theta.<t>`` of the torsion points (motor, gears,
load; :func:`models.gears.derived.torsional_dofs`), each in its shaft's nominal rotation
sense ``s``, then per shaft and bending plane the Ritz coordinates ``<shaft>.<y|z>.<k>``
of the shaft's basis (:mod:`models.shaft_basis`).  A point at station ``x_p`` on a shaft
maps as

    rx = s theta.<torsion>       (None for a point without a torsional DOF: bearings)
    y  = phi(x_p) . q_y          z  = phi(x_p) . q_z
    rz = phi'(x_p) . q_y         ry = -phi'(x_p) . q_z
    x  : not a DOF (held)

The shaft bodies' own matrices per plane (Eqs. 4-5) are :func:`shaft_bending_matrices`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from models.core.points import Point
from models.description.schema import Gearbox, Shaft
from models.gears.derived import torsional_dofs
from models.gears.geometry import rotation_senses
from models.shaft_basis import ShaftBasis, make_shaft_basis

__all__ = ["RitzLayout", "ritz_layout", "shaft_bases", "shaft_bending_matrices"]


def shaft_bases(gb: Gearbox, modes_per_plane: int, basis: str) -> dict[str, ShaftBasis]:
    """Each shaft's Ritz basis, enriched (``basis="enriched"``) at its gears and bearings.

    Parameters
    ----------
    gb : Gearbox
    modes_per_plane : int
        Functions per plane before enrichment (:func:`models.shaft_basis.make_shaft_basis`).
    basis : {"modes", "elastic", "enriched"}

    Returns
    -------
    dict
        Shaft name -> :class:`models.shaft_basis.ShaftBasis`.
    """
    bases = {}
    for s in gb.shafts:
        pts = [g.position for g in gb.gears if g.shaft == s.name]
        pts += [b.position for b in gb.bearings if b.shaft == s.name]
        bases[s.name] = make_shaft_basis(s.length, modes_per_plane, basis, pts)
    return bases


def shaft_bending_matrices(shaft: Shaft, basis: ShaftBasis) -> tuple[np.ndarray, np.ndarray]:
    """Mass and stiffness of a shaft's bending in one plane on its Ritz basis (Eq. 5).

    ``M = rho A int phi^T phi + rho I int phi'^T phi'`` (rotary inertia included) and
    ``K = E I int phi''^T phi''`` by the basis' quadrature.

    Returns
    -------
    M, K : ndarray, shape (n_f, n_f)
        kg and N/m per unit generalized coordinate (the functions are dimensionless).
    """
    x, w = basis.quadrature()
    phi, dphi, ddphi = (basis.evaluate(x, d) for d in range(3))
    rho_a = shaft.density * shaft.area
    rho_i = shaft.density * shaft.second_moment
    ei = shaft.youngs_modulus * shaft.second_moment
    M = rho_a * phi.T @ (w[:, None] * phi) + rho_i * dphi.T @ (w[:, None] * dphi)
    K = ei * ddphi.T @ (w[:, None] * ddphi)
    return M, K


@dataclass(frozen=True)
class RitzLayout:
    """DOF names and the point map of a lumped-torsion, Ritz-shaft model (module docstring).

    Attributes
    ----------
    dof_names : tuple of str
    bases : dict
        Shaft name -> ShaftBasis.
    senses : dict
        Shaft name -> nominal rotation sense (+1 / -1 about +x).
    index : dict
        DOF name -> index.
    values : dict
        Basis values at stations already evaluated (:meth:`shape_values`).
    """

    dof_names: tuple[str, ...]
    bases: dict = field(repr=False, compare=False)
    senses: dict = field(repr=False, compare=False)
    index: dict = field(init=False, repr=False, compare=False)
    values: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "index", {nm: i for i, nm in enumerate(self.dof_names)})
        object.__setattr__(self, "values", {})

    def shape_values(self, shaft: str, station: float, d: int = 0) -> np.ndarray:
        """(n_f,) the ``d``-th x-derivative of the shaft's basis functions at ``station``
        (m), evaluated once per (shaft, station, d) and kept in :attr:`values`."""
        key = (shaft, float(station), int(d))
        if key not in self.values:
            self.values[key] = self.bases[shaft].evaluate(np.array([station]), d)[0]
        return self.values[key]

    @property
    def n(self) -> int:
        """Number of DOFs."""
        return len(self.dof_names)

    def plane_indices(self, shaft: str, plane: str) -> list[int]:
        """DOF indices of a shaft's Ritz coordinates in plane ``"y"`` or ``"z"``."""
        nf = self.bases[shaft].n_functions
        return [self.index[f"{shaft}.{plane}.{k}"] for k in range(nf)]

    def station_row(self, shaft: str, station: float, plane: str, d: int = 0) -> np.ndarray:
        """(n,) row of the ``d``-th x-derivative of a shaft's deflection in ``plane`` at
        ``station`` (m): ``d = 0`` the translation (m), ``d = 1`` the slope (rad)."""
        r = np.zeros(self.n)
        r[self.plane_indices(shaft, plane)] = self.shape_values(shaft, station, d)
        return r

    def row(self, point: Point, coordinate: str) -> np.ndarray | None:
        """(n,) row of a point coordinate over the DOFs, None where the layout holds it
        (``x``; ``rx`` of a point without a torsional DOF)."""
        if coordinate == "rx":
            if point.torsion is None:
                return None
            r = np.zeros(self.n)
            r[self.index[f"theta.{point.torsion}"]] = self.senses[point.shaft]
            return r
        if coordinate in ("y", "z"):
            return self.station_row(point.shaft, point.station, coordinate)
        if coordinate == "rz":
            return self.station_row(point.shaft, point.station, "y", 1)
        if coordinate == "ry":
            return -self.station_row(point.shaft, point.station, "z", 1)
        return None


def ritz_layout(gb: Gearbox, bases: dict[str, ShaftBasis]) -> RitzLayout:
    """The :class:`RitzLayout` of a description on the given shaft bases
    (:func:`shaft_bases`): torsional DOFs first, then per shaft the Y then Z coordinates."""
    names = [f"theta.{t}" for t in torsional_dofs(gb)]
    for s in gb.shafts:
        for plane in "yz":
            names += [f"{s.name}.{plane}.{k}" for k in range(bases[s.name].n_functions)]
    return RitzLayout(tuple(names), bases, rotation_senses(gb))
