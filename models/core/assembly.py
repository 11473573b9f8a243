"""Elements of a description, and their linear assembly on a model's DOFs.

:func:`gearbox_elements` builds every element of a description through the registries
(:mod:`models.core.registry`).  A model that is linear in its DOFs ``q`` (the AMM, the
Exudyn modal model) gives a *point map*: an object with ``n`` (number of DOFs) and
``row(point, coordinate)``, the (n,) row ``r`` with ``q_point_coordinate = r @ q`` (None
where the model does not have the coordinate: it is held).  The functions below add the
elements' matrices through those rows::

    body    M += m_c r_c r_c^T              per point coordinate c
    spring  K += k w w^T, C += c w w^T      w = sum(t.weight r_t) over its coupling
    support K += K_ij r_i r_j^T (C alike)   over its coordinates
    mesh    W[i] = sum(t.weight r_t)        its coupling row
    load    f += value r
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from models.core.drive import drive_loads, rotor_bodies, torsion_chain
from models.core.elements import (
    ElementOptions,
    GearboxElements,
    LumpedBody,
    PointLoad,
    Spring,
    Support,
)
from models.core.points import Point, Term, gearbox_points
from models.core.registry import build_item
from models.description.schema import Gearbox

__all__ = [
    "PointMap",
    "add_bodies",
    "add_loads",
    "add_springs",
    "add_supports",
    "coupling_row",
    "coupling_rows",
    "gearbox_elements",
    "support_rows",
]


class PointMap(Protocol):
    """A model's kinematic map from point coordinates to its DOFs (module docstring)."""

    n: int

    def row(self, point: Point, coordinate: str) -> np.ndarray | None:
        """(n,) row of the coordinate over the DOFs, None if the model holds it."""


def gearbox_elements(gb: Gearbox, options: ElementOptions | None = None) -> GearboxElements:
    """Every element of a description.

    Parameters
    ----------
    gb : Gearbox
    options : ElementOptions, optional
        Default :class:`ElementOptions` ().

    Returns
    -------
    GearboxElements
        Points; bodies (motor and load rotors, then the gears through their kind);
        the lumped torsion chain; supports (bearings) and meshes through their kinds; the
        load and motor torques.
    """
    options = ElementOptions() if options is None else options
    gears = tuple(build_item(gb, "gears", i, options) for i in range(len(gb.gears)))
    return GearboxElements(
        points=gearbox_points(gb),
        bodies=rotor_bodies(gb) + gears,
        springs=torsion_chain(gb),
        supports=tuple(build_item(gb, "bearings", i, options)
                       for i in range(len(gb.bearings))),
        meshes=tuple(build_item(gb, "meshes", i, options) for i in range(len(gb.meshes))),
        loads=drive_loads(gb),
    )


def coupling_row(pmap: PointMap, points: dict[str, Point], coupling) -> np.ndarray:
    """The (n,) row ``w`` of a coupling (terms over point coordinates) on the DOFs.

    Raises
    ------
    ValueError
        A term with a nonzero weight on a coordinate the model does not have.
    """
    w = np.zeros(pmap.n)
    for t in coupling:
        r = pmap.row(points[t.point], t.coordinate)
        if r is None:
            if t.weight != 0.0:
                raise ValueError(f"point {t.point!r}: the model has no coordinate "
                                 f"{t.coordinate!r} for a coupling term (weight {t.weight})")
            continue
        w += t.weight * r
    return w


def coupling_rows(pmap: PointMap, points: dict[str, Point], couplings) -> np.ndarray:
    """(len(couplings), n): :func:`coupling_row` of each coupling (e.g. the mesh rows W)."""
    W = np.zeros((len(couplings), pmap.n))
    for i, c in enumerate(couplings):
        W[i] = coupling_row(pmap, points, c)
    return W


def add_bodies(M: np.ndarray, pmap: PointMap, points: dict[str, Point],
               bodies: tuple[LumpedBody, ...]) -> None:
    """Add the bodies' masses and inertias to ``M`` (n, n) in place; a coordinate the model
    holds takes no mass."""
    for body in bodies:
        point = points[body.point]
        for c, value in body.diagonal().items():
            r = pmap.row(point, c)
            if r is not None:
                M += value * np.outer(r, r)


def add_springs(K: np.ndarray, C: np.ndarray, pmap: PointMap, points: dict[str, Point],
                springs: tuple[Spring, ...]) -> None:
    """Add spring-dampers along couplings to ``K`` and ``C`` (n, n) in place."""
    for sp in springs:
        w = coupling_row(pmap, points, sp.coupling)
        ww = np.outer(w, w)
        K += sp.stiffness * ww
        C += sp.damping * ww


def add_supports(K: np.ndarray, C: np.ndarray, pmap: PointMap, points: dict[str, Point],
                 supports: tuple[Support, ...]) -> None:
    """Add the supports' stiffness and damping matrices to ``K`` and ``C`` in place."""
    for s in supports:
        rows = support_rows(pmap, points, s)
        for mat, values in ((K, s.stiffness), (C, s.damping)):
            for i, ri in enumerate(rows):
                for j, rj in enumerate(rows):
                    if values[i][j] != 0.0:
                        mat += values[i][j] * np.outer(ri, rj)


def support_rows(pmap: PointMap, points: dict[str, Point], support: Support) -> np.ndarray:
    """(n_c, n): rows of a support's coordinates at its point.

    Raises
    ------
    ValueError
        The model does not have one of the coordinates.
    """
    out = []
    for c in support.coordinates:
        out.append(coupling_row(pmap, points, (Term(support.point, c, 1.0),)))
    return np.array(out)


def add_loads(f: np.ndarray, pmap: PointMap, points: dict[str, Point],
              loads: tuple[PointLoad, ...]) -> None:
    """Add constant point loads to the load vector ``f`` (n,) in place."""
    for ld in loads:
        f += coupling_row(pmap, points, (Term(ld.point, ld.coordinate, ld.value),))
