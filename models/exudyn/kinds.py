"""Exudyn realisations of the model core's element kinds (:mod:`models.core.registry`).

A kind registered in the core (a gear body, a mesh, a support) is realised in Exudyn by a
function registered here, at import of the module that defines it:

* body kinds, per shaft model (``"beam"``, ``"ancf"``, ``"modal"``): ``fn(mbs, eii, h, pmap,
  body)`` adds the items of a :class:`models.core.LumpedBody` on the nodes at its point and
  records the gear in the handle (:func:`register_body`);
* support kinds, per shaft model: ``fn(mbs, eii, h, pmap, support, ground)`` adds the items
  of a :class:`models.core.Support` and appends its ``bearing_terms`` entry
  (:func:`register_support`);
* mesh kinds: ``fn(pmap, points, mesh) -> terms`` gives the mesh deflection ``u`` of a
  :class:`models.core.MeshElement` as (node, coordinate, weight) terms
  (:func:`register_mesh`); the force element (Python, symbolic or linear route) is the same
  for every kind (:mod:`models.exudyn.mesh_elements`).  A kind whose deflection is its
  coupling over point coordinates registers :func:`models.exudyn.point_maps.coupling_terms`.

``pmap`` is the model's point map (:mod:`models.exudyn.point_maps`), ``h`` the
:class:`~models.exudyn.handle.ExudynGearbox` being built, ``eii`` ``exudyn.itemInterface``.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = [
    "body_realisation",
    "mesh_realisation",
    "register_body",
    "register_mesh",
    "register_support",
    "support_realisation",
]

_BODIES: dict[tuple[str, str], Callable] = {}
_SUPPORTS: dict[tuple[str, str], Callable] = {}
_MESHES: dict[str, Callable] = {}


def register_body(kind: str, model: str, fn: Callable) -> None:
    """Register the Exudyn realisation of body kind ``kind`` on shaft model ``model``."""
    _BODIES[(kind, model)] = fn


def register_support(kind: str, model: str, fn: Callable) -> None:
    """Register the Exudyn realisation of support kind ``kind`` on shaft model ``model``."""
    _SUPPORTS[(kind, model)] = fn


def register_mesh(kind: str, fn: Callable) -> None:
    """Register the deflection terms ``fn(pmap, points, mesh)`` of mesh kind ``kind``."""
    _MESHES[kind] = fn


def _lookup(table: dict, key, what: str) -> Callable:
    fn = table.get(key)
    if fn is None:
        known = ", ".join(str(k) for k in table) or "none"
        raise NotImplementedError(f"{what} {key!r} has no Exudyn realisation (registered: "
                                  f"{known})")
    return fn


def body_realisation(kind: str, model: str) -> Callable:
    """The registered realisation of a body kind on a shaft model.

    Raises
    ------
    NotImplementedError
        None registered (the message lists the registered ones).
    """
    return _lookup(_BODIES, (kind, model), "body kind")


def support_realisation(kind: str, model: str) -> Callable:
    """The registered realisation of a support kind on a shaft model (see
    :func:`body_realisation`)."""
    return _lookup(_SUPPORTS, (kind, model), "support kind")


def mesh_realisation(kind: str) -> Callable:
    """The registered deflection terms of a mesh kind (see :func:`body_realisation`)."""
    return _lookup(_MESHES, kind, "mesh kind")
