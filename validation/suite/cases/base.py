"""Structured results of the validation cases: checks with their criterion and numbers."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from floquet.resultstyle import ResultFields
from validation.common.jsonify import NON_FINITE_NOTE, jsonable

__all__ = ["Check", "CaseResult", "check_max"]


@dataclass(frozen=True, repr=False)
class Check(ResultFields):
    """One pass/fail check: ``criterion`` says what was required, ``values`` the numbers."""

    def _summary(self) -> str:
        return f"{self.name} {'passed' if self.passed else 'FAILED'}: {self.criterion}"

    name: str
    passed: bool
    criterion: str
    values: dict = field(default_factory=dict)
    figures: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        """JSON-ready; undetermined (NaN) or infinite values are null, listed under
        ``non_finite``."""
        places: list[str] = []
        d = {"name": self.name, "passed": bool(self.passed), "criterion": self.criterion,
             "values": jsonable(self.values, "values", places), "figures": list(self.figures)}
        if places:
            d["non_finite"] = places
            d["non_finite_note"] = NON_FINITE_NOTE
        return d


def check_max(name: str, errors, limit: float, what: str, values: dict | None = None,
              figures=()) -> Check:
    """A check that the largest of ``errors`` is finite and <= ``limit``."""
    e = np.asarray(errors, float)
    worst = float(np.max(e)) if e.size else float("nan")
    ok = bool(e.size and np.all(np.isfinite(e)) and worst <= limit)
    vals = {"max_error": worst, "limit": limit}
    vals.update(values or {})
    return Check(name, ok, f"{what} <= {limit:g}", vals, tuple(figures))


@dataclass(frozen=True, repr=False)
class CaseResult(ResultFields):
    """The outcome of one validation case."""

    UNITS = {"wall_time_s": "s"}

    def _summary(self) -> str:
        ok = sum(c.passed for c in self.checks)
        return (f"{self.case} {'passed' if self.passed else 'FAILED'}: {ok} of "
                f"{len(self.checks)} checks, {self.wall_time_s:.3g} s")

    case: str
    title: str
    checks: tuple[Check, ...]
    figures: tuple[str, ...] = ()
    notes: str = ""
    tables: tuple = ()  # (caption, header list, rows list) for the report
    wall_time_s: float = 0.0

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)
