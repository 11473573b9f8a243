"""Physical points of a gearbox and terms over their rigid-body coordinates.

Every element of the model core (:mod:`models.core`) speaks about *points*: a gear centre, a
bearing station on a shaft, the motor and the load.  Each point has six rigid-body
coordinates in the fixed housing frame (:data:`COORDINATES`):

``x``    axial translation (m), along the shafts;
``y``    translation across (m), ``z`` the other one;
``rx``   rotation about +x (rad, physical sense: right-hand rule), i.e. torsion;
``ry``   rotation about +y (rad): a shaft tilting in its Z plane has ``ry = -dz/dx``;
``rz``   rotation about +z (rad): a shaft tilting in its Y plane has ``rz = +dy/dx``.

A model provides the kinematic map from these coordinates to its own DOFs (the AMM and the
Exudyn modal model: :class:`models.core.ritz.RitzLayout`; the Exudyn beam model: the node
coordinates ``(x, y, z, rx, ry, rz)`` of the beam node at the point's station).  A
coordinate a model does not have is held at zero there.

Point keys: a gear's point is keyed by the gear's name, the motor's and the load's by
``"motor"`` and ``"load"`` (gear names may not be these two), a bearing's by
``"bearing:<label>"`` with the label of :func:`bearing_label` (gear and bearing names are
unique only among their own kind).
"""

from __future__ import annotations

from dataclasses import dataclass

from models.description.schema import Gearbox

__all__ = [
    "COORDINATES",
    "Point",
    "Term",
    "bearing_label",
    "bearing_point",
    "gearbox_points",
]

#: The rigid-body coordinates of a point, in this order (see the module docstring).
COORDINATES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class Point:
    """A physical point of a gearbox on a shaft.

    Attributes
    ----------
    key : str
        Unique name of the point (module docstring).
    shaft : str
        Shaft the point sits on (the motor's and load's: the shaft they drive / load).
    station : float
        Axial position along the shaft (m, from the shaft's start).
    torsion : str or None
        Name of the lumped torsional DOF the point carries in lumped-torsion models
        (``theta.<torsion>``: the motor, the load and every gear); None for a bearing
        station.
    """

    key: str
    shaft: str
    station: float
    torsion: str | None = None


@dataclass(frozen=True)
class Term:
    """One term ``weight * coordinate`` of a linear form over point coordinates.

    A coupling (a mesh's deflection, a spring's elongation) is a tuple of terms:
    ``u = sum(t.weight * q[t.point][t.coordinate])``.

    Attributes
    ----------
    point : str
        Point key.
    coordinate : str
        One of :data:`COORDINATES`.
    weight : float
        m per m for translations, m per rad for rotations in a mesh deflection (a base
        radius), 1 for a plain difference of rotations.
    """

    point: str
    coordinate: str
    weight: float

    def __post_init__(self):
        if self.coordinate not in COORDINATES:
            raise ValueError(f"coordinate = {self.coordinate!r}: expected one of "
                             f"{', '.join(COORDINATES)}")


def bearing_label(gb: Gearbox, i: int) -> str:
    """The name of bearing ``i`` in outputs: its ``name``, else ``bearing<i>``."""
    return gb.bearings[i].name or f"bearing{i}"


def bearing_point(gb: Gearbox, i: int) -> str:
    """The point key of bearing ``i``: ``"bearing:<label>"``."""
    return f"bearing:{bearing_label(gb, i)}"


def gearbox_points(gb: Gearbox) -> dict[str, Point]:
    """Every point of a description: motor, gears, load, then the bearings.

    Parameters
    ----------
    gb : Gearbox

    Returns
    -------
    dict
        Point key -> :class:`Point`, in that order.
    """
    pts = {"motor": Point("motor", gb.motor.shaft, float(gb.motor.position), "motor")}
    for g in gb.gears:
        pts[g.name] = Point(g.name, g.shaft, float(g.position), g.name)
    pts["load"] = Point("load", gb.load.shaft, float(gb.load.position), "load")
    for i, b in enumerate(gb.bearings):
        key = bearing_point(gb, i)
        pts[key] = Point(key, b.shaft, float(b.position))
    return pts
