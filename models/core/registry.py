"""Registries of element kinds: where a new gear, mesh or support kind plugs in.

A kind is a name and a builder ``builder(gb, index, options) -> element`` that turns item
``index`` of the description's ``gears`` / ``meshes`` / ``bearings`` into a
:class:`models.core.elements.LumpedBody` / :class:`~models.core.elements.MeshElement` /
:class:`~models.core.elements.Support`.  A description item names its kind in a ``kind``
field; an item without one (every item today) is of the default kind (:data:`DEFAULT_KINDS`:
``"lumped"`` gears, ``"spur"`` meshes, ``"spring_damper"`` bearings).  A new kind is a
module that defines its builder and calls :func:`register_mesh` (or :func:`register_body`,
:func:`register_support`) at import, imported by :mod:`models.core`.
"""

from __future__ import annotations

from collections.abc import Callable

from models.description.errors import DescriptionError
from models.description.schema import Gearbox

__all__ = [
    "DEFAULT_KINDS",
    "body_kinds",
    "build_item",
    "kind_of",
    "mesh_kinds",
    "register_body",
    "register_mesh",
    "register_support",
    "support_kinds",
]

#: Kind of a description item without a ``kind`` field, per description list.
DEFAULT_KINDS = {"gears": "lumped", "meshes": "spur", "bearings": "spring_damper"}

_REGISTRIES: dict[str, dict[str, Callable]] = {"gears": {}, "meshes": {}, "bearings": {}}


def _register(group: str, kind: str, builder: Callable) -> None:
    if not isinstance(kind, str) or not kind:
        raise ValueError(f"kind = {kind!r}: expected a non-empty name")
    if not callable(builder):
        raise TypeError(f"builder for {group} kind {kind!r} is not callable")
    _REGISTRIES[group][kind] = builder


def register_body(kind: str, builder: Callable) -> None:
    """Register a gear body kind.

    Parameters
    ----------
    kind : str
        Name used in a gear's ``kind`` field.
    builder : callable
        ``builder(gb, index, options) -> LumpedBody`` for ``gb.gears[index]``
        (``options``: :class:`models.core.elements.ElementOptions`).
    """
    _register("gears", kind, builder)


def register_mesh(kind: str, builder: Callable) -> None:
    """Register a mesh kind: ``builder(gb, index, options) -> MeshElement`` for
    ``gb.meshes[index]`` (see :func:`register_body`)."""
    _register("meshes", kind, builder)


def register_support(kind: str, builder: Callable) -> None:
    """Register a bearing (support) kind: ``builder(gb, index, options) -> Support`` for
    ``gb.bearings[index]`` (see :func:`register_body`)."""
    _register("bearings", kind, builder)


def body_kinds() -> tuple[str, ...]:
    """The registered gear body kinds."""
    return tuple(_REGISTRIES["gears"])


def mesh_kinds() -> tuple[str, ...]:
    """The registered mesh kinds."""
    return tuple(_REGISTRIES["meshes"])


def support_kinds() -> tuple[str, ...]:
    """The registered bearing (support) kinds."""
    return tuple(_REGISTRIES["bearings"])


def kind_of(item, group: str) -> str:
    """The kind of a description item: its ``kind`` field, else the group's default.

    Parameters
    ----------
    item : description item (a gear, mesh or bearing)
    group : {"gears", "meshes", "bearings"}
    """
    return getattr(item, "kind", None) or DEFAULT_KINDS[group]


def build_item(gb: Gearbox, group: str, index: int, options):
    """The element of item ``index`` of ``gb.<group>`` from its kind's builder.

    Raises
    ------
    DescriptionError
        The item's kind is not registered (the message lists the registered kinds).
    """
    item = getattr(gb, group)[index]
    kind = kind_of(item, group)
    builder = _REGISTRIES[group].get(kind)
    if builder is None:
        raise DescriptionError(f"{group}[{index}].kind", kind,
                               f"one of {', '.join(_REGISTRIES[group]) or 'no kind yet'}")
    return builder(gb, index, options)
