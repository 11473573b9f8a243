"""Structured results of the validation cases: checks with their criterion and numbers."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Check", "CaseResult", "check_max"]


def _plain(v):
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v.tolist()] if v.ndim else _plain(v.item())
    if isinstance(v, np.generic):
        return _plain(v.item())
    if isinstance(v, float) and not np.isfinite(v):
        return str(v)
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    return v


@dataclass(frozen=True)
class Check:
    """One pass/fail check: ``criterion`` says what was required, ``values`` the numbers."""

    name: str
    passed: bool
    criterion: str
    values: dict = field(default_factory=dict)
    figures: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {"name": self.name, "passed": bool(self.passed), "criterion": self.criterion,
                "values": _plain(self.values), "figures": list(self.figures)}


def check_max(name: str, errors, limit: float, what: str, values: dict | None = None,
              figures=()) -> Check:
    """A check that the largest of ``errors`` is finite and <= ``limit``."""
    e = np.asarray(errors, float)
    worst = float(np.max(e)) if e.size else float("nan")
    ok = bool(e.size and np.all(np.isfinite(e)) and worst <= limit)
    vals = {"max_error": worst, "limit": limit}
    vals.update(values or {})
    return Check(name, ok, f"{what} <= {limit:g}", vals, tuple(figures))


@dataclass(frozen=True)
class CaseResult:
    """The outcome of one validation case."""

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
