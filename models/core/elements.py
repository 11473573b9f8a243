"""The element types of the model core: bodies, springs, supports, meshes, point loads.

Every element is a frozen dataclass over point coordinates (:mod:`models.core.points`),
independent of any model's DOFs: a model maps the point coordinates to its DOFs and
assembles (the AMM: :mod:`models.core.assembly`; the Exudyn builder: bodies, connectors
and user functions on the nodes at the points).  Units: m, kg, N, s, rad.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property

from models.core.points import COORDINATES, Point, Term

__all__ = [
    "ElementOptions",
    "GearboxElements",
    "LumpedBody",
    "MeshElement",
    "PointLoad",
    "Spring",
    "Support",
]


@dataclass(frozen=True)
class ElementOptions:
    """Options the element builders share.

    Attributes
    ----------
    lump_shaft_inertia : bool
        Lump the shafts' own polar inertia onto the nearest gear of each shaft point
        (:func:`models.gears.derived.torsional_inertias`): for lumped-torsion models (AMM,
        Exudyn modal); a beam shaft carries its own.
    """

    lump_shaft_inertia: bool = True


@dataclass(frozen=True)
class LumpedBody:
    """A rigid body lumped at a point: mass and principal inertias about the point's axes.

    Its kinetic energy is ``1/2 (m (x'^2 + y'^2 + z'^2) + J_x rx'^2 + J_y ry'^2 +
    J_z rz'^2)`` in the point coordinates.

    Attributes
    ----------
    name : str
    kind : str
        Registered body kind (``"lumped"`` for gears; ``"rotor"`` for the motor and load).
    point : str
        Point key.
    mass : float
        kg (0 for a rotor that only turns).
    inertia : tuple of 3 float
        ``(J_x, J_y, J_z)`` in kg m^2: polar (about the shaft axis, including a lumped shaft
        share when the options ask for it) and diametral.
    """

    name: str
    kind: str
    point: str
    mass: float
    inertia: tuple[float, float, float]

    def diagonal(self) -> dict[str, float]:
        """Mass (kg) or inertia (kg m^2) per point coordinate, in :data:`COORDINATES`
        order; zero entries are left out."""
        values = (self.mass, self.mass, self.mass, *self.inertia)
        return {c: v for c, v in zip(COORDINATES, values, strict=True) if v != 0.0}


@dataclass(frozen=True)
class Spring:
    """A spring-damper along a coupling between points: energy ``1/2 k u^2``,
    ``u = sum(t.weight * q[t.point][t.coordinate] for t in coupling)``.

    Attributes
    ----------
    name : str
    kind : str
        ``"torsion"`` for the lumped shaft torsion chain.
    coupling : tuple of Term
    stiffness : float
        N/m or N m/rad.
    damping : float
        N s/m or N m s/rad.
    """

    name: str
    kind: str
    coupling: tuple[Term, ...]
    stiffness: float
    damping: float


@dataclass(frozen=True)
class Support:
    """A support from ground to one point: stiffness and damping matrices on some of the
    point's coordinates (a bearing: ``("y", "z")``).

    The force on the point is ``-(K q_c + C q_c')`` with ``q_c`` the listed coordinates;
    the support transmits ``K q_c + C q_c'`` to the housing.

    Attributes
    ----------
    name : str
        Output label (a bearing's: :func:`models.core.points.bearing_label`).
    kind : str
        Registered support kind (``"spring_damper"``).
    index : int
        Index of the item in the description (``gb.bearings[index]``).
    point : str
        Point key.
    coordinates : tuple of str
    stiffness, damping : tuple of tuple of float
        ``(n_c, n_c)`` matrices over ``coordinates`` (N/m, N s/m; N m/rad for rotations).
    """

    name: str
    kind: str
    index: int
    point: str
    coordinates: tuple[str, ...]
    stiffness: tuple[tuple[float, ...], ...]
    damping: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class MeshElement:
    """A gear mesh: its coupling over the two gears' point coordinates and its laws.

    The deflection along the line of action (compression positive) is
    ``u = sum(t.weight * q[t.point][t.coordinate] for t in coupling)``; the mesh force
    ``F = k(p) f(u + e(p)) + c f'(u + e(p)) u'`` (Eqs. 10-12, ``f`` the backlash function)
    acts on the gears through the same weights (``-F * weight`` is the generalized force
    on each coordinate).

    Attributes
    ----------
    name : str
    kind : str
        Registered mesh kind (``"spur"``).
    index : int
        Index of the mesh in the description (``gb.meshes[index]``).
    driver, driven : str
        Point keys of the two gears.
    coupling : tuple of Term
        The mesh coupling vector over point coordinates.
    stiffness : object
        Stiffness law over the mesh phase ``p`` (cycles): ``value(p)`` (N/m),
        ``coefficients(n)``, ``mean`` (:mod:`models.gears.mesh_stiffness`).
    order : Fraction
        Mesh frequency over the motor rotation frequency: the phase is
        ``p = order * motor angle / 2 pi``.
    harmonic : int
        Mesh frequency over the common fundamental of all meshes.
    damping : float
        Mesh damping ``c`` (N s/m).
    half_backlash : float
        ``u_c`` (m).
    stiffness_ratio : float
        ``lambda`` of the dead zone (-).
    excitation : callable or None
        Zero-argument function giving the unloaded transmission error ``e(p)``
        (:attr:`transmission_error`); evaluated on first use only (sampling pitch errors
        takes seconds, and a linear, healthy analysis never needs it).  None: no excitation.
    """

    name: str
    kind: str
    index: int
    driver: str
    driven: str
    coupling: tuple[Term, ...]
    stiffness: object
    order: Fraction
    harmonic: int
    damping: float
    half_backlash: float
    stiffness_ratio: float
    excitation: Callable[[], object | None] | None = field(default=None, repr=False,
                                                           compare=False)

    @cached_property
    def transmission_error(self):
        """Unloaded transmission error ``e(p)`` (m;
        :class:`models.gears.transmission_error.MeshTransmissionError`), None when healthy:
        ``excitation()``, computed once."""
        return None if self.excitation is None else self.excitation()


@dataclass(frozen=True)
class PointLoad:
    """A constant generalized force on one point coordinate (N, or N m on a rotation,
    physical sense).

    Attributes
    ----------
    name : str
        ``"motor.torque"`` (the balancing drive torque) or ``"load.torque"``.
    point : str
    coordinate : str
    value : float
    """

    name: str
    point: str
    coordinate: str
    value: float


@dataclass(frozen=True)
class GearboxElements:
    """All elements of one description (:func:`models.core.assembly.gearbox_elements`).

    Attributes
    ----------
    points : dict
        Point key -> :class:`models.core.points.Point`.
    bodies : tuple of LumpedBody
        The rotors (motor, load) and the gears' bodies.
    springs : tuple of Spring
        The lumped torsion chain (for lumped-torsion models; a beam model has its own).
    supports : tuple of Support
        The bearings.
    meshes : tuple of MeshElement
        In description order.
    loads : tuple of PointLoad
        The load torque and the balancing motor torque.
    """

    points: dict[str, Point]
    bodies: tuple[LumpedBody, ...]
    springs: tuple[Spring, ...]
    supports: tuple[Support, ...]
    meshes: tuple[MeshElement, ...]
    loads: tuple[PointLoad, ...]

    def support(self, index: int) -> Support:
        """The support of bearing ``index`` of the description."""
        for s in self.supports:
            if s.index == index:
                return s
        raise KeyError(f"no support for bearings[{index}]")
