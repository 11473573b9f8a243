"""V9's AMM-against-Exudyn checks (validation/suite/cases/v9_helical_exudyn.py): each passes
on the helical testbed and fails under a structural change made in Exudyn only (stage 1's
hands flipped; the thrust stiffness doubled; for the beam also its axial flexibility left
in)."""

from __future__ import annotations

import pytest

from models.description import gearbox_from_dict
from validation.suite.cases import v9_helical_exudyn as vx
from validation.suite.cases.v9_helical import helical_testbed_dict

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

D = helical_testbed_dict()
GB = gearbox_from_dict(D)
FLIPPED = gearbox_from_dict(vx.exudyn_variant(D, flip_stage1_hands=True))
STIFFER = gearbox_from_dict(vx.exudyn_variant(D, thrust_factor=2.0))


def test_modal_frequencies_and_controls():
    c = vx.modal_frequency_check(GB, GB)
    assert c.passed and c.values["max_rel_difference"] < 1e-10, c.values
    for other in (FLIPPED, STIFFER):
        bad = vx.modal_frequency_check(GB, other)
        assert not bad.passed and bad.values["max_rel_difference"] > 1e-3


def test_floquet_exponents_and_controls():
    c = vx.floquet_check(GB, GB)
    assert c.passed and c.values["n_exponents"] == 52, c.values
    for other in (FLIPPED, STIFFER):
        bad = vx.floquet_check(GB, other)
        assert not bad.passed and bad.values["max_rel_difference"] > 1e-3


def test_beam_frequencies_and_hand_control():
    c, data = vx.beam_frequency_check(GB, GB)
    assert c.passed, c.values
    assert data["limit"].max() < 1e-3  # the refinement limit, not a band
    bad, _ = vx.beam_frequency_check(GB, FLIPPED)
    assert not bad.passed and bad.values["max_error"] > 10


@pytest.mark.slow
def test_beam_frequencies_thrust_and_axial_flexibility_controls():
    bad, _ = vx.beam_frequency_check(GB, STIFFER)
    assert not bad.passed and bad.values["max_error"] > 10
    # the beams' own axial flexibility (EA not stiffened) is physics the AMM leaves out
    flexible, _ = vx.beam_frequency_check(GB, GB, built_factor=1.0)
    assert not flexible.passed and flexible.values["max_rel_difference"] > 1e-3


@pytest.mark.slow
def test_time_response_and_controls():
    c, t, pairs = vx.response_check(GB, GB)
    assert c.passed, c.values
    for other in (FLIPPED, STIFFER):
        bad, _, _ = vx.response_check(GB, other)
        assert not bad.passed and bad.values["max_error"] > 100
