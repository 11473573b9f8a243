"""The ``"spring_damper"`` bearing kind: linear springs and dampers in Y and Z.

A bearing of the description (``stiffness_y``, ``stiffness_z``, ``damping_y``,
``damping_z``) supports the shaft's bearing station in its two transverse directions; it
leaves the axial motion, the tilts and the torsion free.
"""

from __future__ import annotations

from models.core.elements import ElementOptions, Support
from models.core.points import bearing_label, bearing_point
from models.core.registry import register_support
from models.description.schema import Gearbox

__all__ = ["spring_damper_bearing"]


def spring_damper_bearing(gb: Gearbox, index: int, options: ElementOptions) -> Support:
    """The :class:`Support` of bearing ``gb.bearings[index]``: diagonal stiffness
    ``(k_y, k_z)`` (N/m) and damping ``(c_y, c_z)`` (N s/m) on ``("y", "z")``.

    Parameters
    ----------
    gb : Gearbox
    index : int
    options : ElementOptions
        Not used by this kind.
    """
    del options
    b = gb.bearings[index]
    return Support(bearing_label(gb, index), "spring_damper", index, bearing_point(gb, index),
                   ("y", "z"), ((b.stiffness_y, 0.0), (0.0, b.stiffness_z)),
                   ((b.damping_y, 0.0), (0.0, b.damping_z)))


register_support("spring_damper", spring_damper_bearing)
