"""The embedded default gearbox (see the comments in ``testbed.toml`` for every choice)."""

from __future__ import annotations

from functools import cache
from importlib.resources import files

from models.description.loading import loads_gearbox
from models.description.schema import Gearbox

__all__ = ["testbed", "testbed_toml", "paper_testbed", "paper_testbed_toml"]


def testbed_toml() -> str:
    """The documented TOML text of the default testbed."""
    return files("models").joinpath("testbed.toml").read_text()


@cache
def testbed() -> Gearbox:
    """The two-stage laboratory testbed (32/80, 48/64 teeth, 15.5 deg, 1710 rpm)."""
    return loads_gearbox(testbed_toml())


def paper_testbed_toml() -> str:
    """TOML text of the testbed calibrated to the paper's four basis frequencies (
    the derivation and its identifiability caveat are in its comments)."""
    return files("models").joinpath("paper_testbed.toml").read_text()


@cache
def paper_testbed() -> Gearbox:
    """The testbed with four parameters fitted to the paper's basis frequencies at 1710 rpm
    (464.6, 937.2, 2401.6, 2939.7 Hz, each matched within 1 %): one of many such sets."""
    return loads_gearbox(paper_testbed_toml())
