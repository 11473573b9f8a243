"""The ``"lumped"`` gear body kind: a gear as a rigid disc lumped at its centre.

Mass and inertias from :func:`models.gears.derived.gear_mass` (given, or a disc of the pitch
diameter and face width); the polar inertia includes the shaft's lumped share when
:attr:`models.core.elements.ElementOptions.lump_shaft_inertia` asks for it
(:func:`models.gears.derived.torsional_inertias`).
"""

from __future__ import annotations

from models.core.elements import ElementOptions, LumpedBody
from models.core.registry import register_body
from models.description.schema import Gearbox
from models.gears.derived import gear_mass, torsional_inertias

__all__ = ["lumped_gear"]


def lumped_gear(gb: Gearbox, index: int, options: ElementOptions) -> LumpedBody:
    """The :class:`LumpedBody` of gear ``gb.gears[index]`` at its point.

    Parameters
    ----------
    gb : Gearbox
    index : int
    options : ElementOptions

    Returns
    -------
    LumpedBody
        ``mass`` (kg), ``inertia = (J_polar, J_diametral, J_diametral)`` (kg m^2).
    """
    g = gb.gears[index]
    gm = gear_mass(gb, g.name)
    polar = torsional_inertias(gb, options.lump_shaft_inertia)[g.name]
    return LumpedBody(g.name, "lumped", g.name, gm.mass,
                      (polar, gm.diametral_inertia, gm.diametral_inertia))


register_body("lumped", lumped_gear)
