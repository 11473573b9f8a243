"""One style for result objects: short repr, HTML repr, table export, NPZ save/load.

A result class mixes in :class:`ResultStyle` and says what it holds in three small methods:

``_summary() -> str``
    One line (no matrices) for ``repr``, e.g. ``"24 modes, 41.2-2890 Hz"``.
``_quantities() -> dict[str, Quantity]``
    Every array it holds, with its unit and meaning; saved to NPZ, listed in the HTML repr.
``_columns() -> tuple[Quantity, dict[str, Quantity]]``
    The index and the columns of :meth:`ResultStyle.to_dataframe` (1-D, one length).

and, to be loadable, ``_from_saved(cls, arrays, meta)`` building the object again from the
arrays and the JSON metadata that ``_metadata()`` returned.  The NPZ file holds the arrays
by name plus ``__meta__``: a JSON text with the class name, the format version, the units
and descriptions of every array, and the metadata (names, flags, scalars).

Numpy only: pandas is imported inside :meth:`ResultStyle.to_dataframe` (optional; a clear
``ImportError`` without it) and matplotlib only inside :func:`figure_axes`.
"""

from __future__ import annotations

import html
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["Quantity", "ResultStyle", "figure_axes", "FORMAT_VERSION"]

FORMAT_VERSION = 1


@dataclass(frozen=True, eq=False)
class Quantity:
    """An array with its unit (``"-"``: dimensionless) and a short description."""

    values: np.ndarray
    unit: str
    description: str = ""


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.generic):
        return o.item()
    return o


def _shape(a) -> str:
    a = np.asarray(a)
    return "scalar" if a.ndim == 0 else " x ".join(str(s) for s in a.shape)


class ResultStyle:
    """Mixin: ``__repr__``, ``_repr_html_``, ``to_dataframe``, ``save`` and ``load``."""

    # ----------------------------------------------------------------- to override
    def _summary(self) -> str:
        raise NotImplementedError

    def _quantities(self) -> dict[str, Quantity]:
        raise NotImplementedError

    def _columns(self) -> tuple[tuple[str, Quantity], dict[str, Quantity]]:
        raise NotImplementedError

    def _metadata(self) -> dict:
        return {}

    @classmethod
    def _from_saved(cls, arrays: dict[str, np.ndarray], meta: dict):
        raise NotImplementedError

    # ----------------------------------------------------------------- display
    def _status(self) -> str:
        ok = getattr(self, "success", None)
        return "" if ok is None else (" ok" if ok else " FAILED")

    def __repr__(self) -> str:
        return f"<{type(self).__name__}{self._status()}: {self._summary()}>"

    def _repr_html_(self) -> str:
        rows = "".join(
            f"<tr><td><code>{html.escape(k)}</code></td><td>{_shape(q.values)}</td>"
            f"<td>{html.escape(q.unit)}</td><td>{html.escape(q.description)}</td></tr>"
            for k, q in self._quantities().items())
        msg = getattr(self, "message", "")
        msg = f"<br><small>{html.escape(str(msg))}</small>" if msg else ""
        return (f"<div><b>{html.escape(type(self).__name__)}</b>{self._status()}: "
                f"{html.escape(self._summary())}{msg}<table><thead><tr><th>field</th>"
                f"<th>shape</th><th>unit</th><th>meaning</th></tr></thead><tbody>{rows}"
                "</tbody></table></div>")

    # ----------------------------------------------------------------- tables
    def to_dataframe(self):
        """A :class:`pandas.DataFrame` of the 1-D quantities; units in ``df.attrs["units"]``.

        Raises
        ------
        ImportError
            Without pandas (an optional dependency: ``pip install pandas``).
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(f"{type(self).__name__}.to_dataframe needs pandas, an optional "
                              "dependency: pip install pandas (or the package's 'frames' "
                              "extra)") from None
        (iname, index), cols = self._columns()
        df = pd.DataFrame({k: np.asarray(q.values) for k, q in cols.items()},
                          index=pd.Index(np.asarray(index.values), name=iname))
        df.attrs["units"] = {iname: index.unit, **{k: q.unit for k, q in cols.items()}}
        return df

    # ----------------------------------------------------------------- files
    def save(self, path) -> Path:
        """Write the result to an NPZ file (``.npz`` appended if missing), atomically.

        The arrays are stored by name; ``__meta__`` holds the units, descriptions and
        metadata as JSON.  :meth:`load` reads it back equal.
        """
        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_name(p.name + ".npz")
        qs = self._quantities()
        meta = {"class": type(self).__name__, "format_version": FORMAT_VERSION,
                "units": {k: q.unit for k, q in qs.items()},
                "descriptions": {k: q.description for k, q in qs.items()},
                "metadata": _jsonable(self._metadata())}
        arrays = {k: np.asarray(q.values) for k, q in qs.items()}
        fd, tmp = tempfile.mkstemp(dir=p.parent if str(p.parent) else ".", suffix=".npz.part")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez_compressed(fh, __meta__=np.array(json.dumps(meta)), **arrays)
            os.replace(tmp, p)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return p

    @classmethod
    def load(cls, path):
        """Read a result written by :meth:`save`.

        Raises
        ------
        ValueError
            If the file is not a saved ``cls`` (naming the file and what it holds).
        """
        p = Path(path)
        with np.load(p, allow_pickle=False) as z:
            if "__meta__" not in z.files:
                raise ValueError(f"{p}: expected a result saved by {cls.__name__}.save "
                                 "(no __meta__ entry)")
            meta = json.loads(str(z["__meta__"]))
            if meta.get("class") != cls.__name__:
                raise ValueError(f"{p}: expected a saved {cls.__name__}, it holds a "
                                 f"{meta.get('class')!r}")
            arrays = {k: z[k] for k in z.files if k != "__meta__"}
        return cls._from_saved(arrays, meta)

    @staticmethod
    def units_of(path) -> dict[str, str]:
        """The units recorded in a saved NPZ file, by array name."""
        with np.load(Path(path), allow_pickle=False) as z:
            return json.loads(str(z["__meta__"]))["units"]


def figure_axes(ax=None, nrows: int = 1, sharex: bool = True, height: float = 2.6):
    """``(fig, axes)``: the given axes' figure, or a new figure of ``nrows`` stacked axes.

    matplotlib is imported here, not at module import.
    """
    if ax is not None:
        axes = np.atleast_1d(ax)
        return axes[0].figure, axes
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, 1, sharex=sharex, figsize=(7.5, 0.8 + height * nrows),
                             squeeze=False, layout="constrained")
    return fig, axes[:, 0]
