"""The embedded default gearbox (see the comments in ``testbed.toml`` for every choice)."""

from __future__ import annotations

from functools import cache
from importlib.resources import files

from .description import Gearbox, loads_gearbox

__all__ = ["testbed", "testbed_toml"]


def testbed_toml() -> str:
    """The documented TOML text of the default testbed."""
    return files("models").joinpath("testbed.toml").read_text()


@cache
def testbed() -> Gearbox:
    """The two-stage laboratory testbed (32/80, 48/64 teeth, 15.5 deg, 1710 rpm)."""
    return loads_gearbox(testbed_toml())
