"""``info``'s exact period of a faulted planetary stage against the closed form: a tooth on a
member comes back to the same place relative to the carrier once per revolution of that member
relative to the carrier, and a fixed transducer sees the carrier turn, so the faulted period's
fundamental is gcd(|f_member - f_carrier|, f_carrier) (the ring held: the ring's tooth needs a
carrier revolution)."""

from __future__ import annotations

from fractions import Fraction
from importlib.resources import files

import pytest

from models.description.loading import gearbox_from_dict, load_gearbox
from models.description.schema import gearbox_to_dict
from validation.cli.planetary_info import planetary_info_data

EXAMPLE = files("models") / "examples" / "planetary_transducer.toml"


def _gcd(a: Fraction, b: Fraction) -> Fraction:
    while b:
        a, b = b, a % b
    return abs(a)


@pytest.fixture(scope="module")
def gb():
    return load_gearbox(EXAMPLE)


def _with(gb, *faults):
    return gearbox_from_dict(dict(gearbox_to_dict(gb), faults=list(faults)))


@pytest.mark.parametrize("member", ["sun", "planet[1]", "ring"])
def test_fault_fundamental_is_the_members_relative_revolution(gb, member):
    healthy = planetary_info_data(gb)
    d = planetary_info_data(_with(gb, {"gear": f"stage.{member}", "type": "missing"}))
    st = gb.planetary[0]
    speeds = healthy["planetary"][0]["speeds_hz"]
    fc = Fraction(speeds["carrier"]).limit_denominator(10 ** 6)
    rate = {"sun": Fraction(speeds["sun"]).limit_denominator(10 ** 6) - fc,
            "planet[1]": Fraction(speeds["planet_relative_to_carrier"]).limit_denominator(
                10 ** 6),
            "ring": Fraction(speeds["ring"]).limit_denominator(10 ** 6) - fc}[member]
    expected = float(_gcd(abs(rate), fc))
    assert d["fault_fundamental_hz"] == pytest.approx(expected, rel=1e-12)
    assert "undetermined" not in d
    teeth = {"sun": st.sun.teeth, "planet[1]": st.planet.teeth, "ring": st.ring.teeth}[member]
    # the period holds a whole number of the faulted member's relative revolutions (teeth
    # mesh cycles each): the fault period in mesh cycles is a multiple of its teeth
    assert d["planetary"][0]["fault_period_mesh_cycles"] % teeth == 0


def test_control_healthy_period_is_not_the_faulted_one(gb):
    """Negative control: the healthy fundamental (gcd of mesh and carrier frequencies) is 13x
    the sun-faulted one on this stage, so reporting it for a faulted stage fails the check."""
    healthy = planetary_info_data(gb)["fundamental_hz"]
    faulted = planetary_info_data(_with(gb, {"gear": "stage.sun", "type": "missing"}))
    assert healthy / faulted["fault_fundamental_hz"] == pytest.approx(13.0, rel=1e-12)
