"""The one numpy-to-JSON converter of the package.

:func:`jsonable` makes a JSON-ready copy (numpy arrays and scalars to Python, complex to
``[re, im]``, tuples to lists, paths to text).  A NaN is a value that was not determined
and JSON has no NaN: non-finite numbers become ``null`` and their places are listed (or
refused).  :func:`json_ready` and :func:`json_text` add the list and its reason to the
top-level dict, as the CLI's JSON, ``summary.json`` files and sweep results all do.
:func:`canonical_json` is the order-independent text that hashes and cache keys are taken of.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

__all__ = ["jsonable", "json_ready", "json_text", "canonical_json", "NON_FINITE_NOTE"]

NON_FINITE_NOTE = ("null: a value that was not determined (NaN) or is infinite; JSON has "
                   "no NaN")


def jsonable(obj, where: str = "result", non_finite: list | None = None):
    """A JSON-ready copy of ``obj``: numpy arrays to lists, numpy scalars to Python,
    complex to ``[re, im]``, tuples to lists.

    Non-finite numbers (NaN, inf) become ``null``; their places (``result.key[i]``) are
    appended to ``non_finite`` when a list is given, else they raise ValueError, so a
    NaN is never stored as if it were a valid number.
    """
    import numpy as np

    def bad(place, value):
        if non_finite is None:
            raise ValueError(f"{place} = {value}: expected a finite number")
        non_finite.append(place)

    if isinstance(obj, dict):
        return {str(k): jsonable(v, f"{where}.{k}", non_finite) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        if np.iscomplexobj(obj):
            obj = np.stack([obj.real, obj.imag], axis=-1)
        if obj.dtype.kind == "f" and not np.all(np.isfinite(obj)):
            places = np.argwhere(~np.isfinite(obj))
            for idx in places[:10]:
                bad(f"{where}{idx.tolist()}", obj[tuple(idx)])
            if len(places) > 10:
                non_finite.append(f"{where}: {len(places) - 10} more")
            return np.where(np.isfinite(obj), obj, None).tolist()
        return obj.tolist()
    if isinstance(obj, list | tuple):
        return [jsonable(v, f"{where}[{i}]", non_finite) for i, v in enumerate(obj)]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, complex | np.complexfloating):
        return [jsonable(float(obj.real), f"{where}.real", non_finite),
                jsonable(float(obj.imag), f"{where}.imag", non_finite)]
    if isinstance(obj, float | np.floating):
        if not math.isfinite(obj):
            bad(where, float(obj))
            return None
        return float(obj)
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{where}: cannot store a {type(obj).__name__} in a result file")


def json_ready(data: dict) -> dict:
    """:func:`jsonable` of ``data`` with NaN/inf as ``null``, their places listed under
    ``non_finite`` and the reason under ``non_finite_note`` (only when there are any)."""
    places: list[str] = []
    out = jsonable(data, where="", non_finite=places)
    if places:
        out["non_finite"] = [p.lstrip(".") for p in places]
        out["non_finite_note"] = NON_FINITE_NOTE
    return out


def json_text(data: dict) -> str:
    """Valid JSON text of :func:`json_ready` (indented)."""
    return json.dumps(json_ready(data), indent=2, allow_nan=False)


def canonical_json(obj) -> str:
    """JSON text independent of dict order (sorted keys, no whitespace, ASCII).

    Parameters
    ----------
    obj : JSON-ready object
        Plain dicts, lists, numbers, strings (:func:`jsonable` output); NaN is refused.

    Returns
    -------
    str
        The same text for equal objects, whatever the order of their dicts' keys.
    """
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=False)
