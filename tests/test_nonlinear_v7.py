"""V7 (nonlinear backlash): the case passes, and a structural change of the continued model
(10 % stiffer mesh) against the same brute-force sweeps makes it fail."""

from __future__ import annotations

import dataclasses

import pytest

from validation.cases import get_case
from validation.cases import v7_nonlinear as v7


@pytest.fixture(scope="module")
def sweeps():
    return (v7.sweep(v7.PRIMARY, v7.SWEEP[0], v7.SWEEP[1]),
            v7.sweep(v7.PRIMARY, v7.SWEEP[1], v7.SWEEP[0]))


@pytest.mark.slow
def test_v7_sweeps_follow_the_continued_branches(sweeps):
    up, down = sweeps
    br = v7.primary_branch()
    checks = v7.sweep_checks(br, up, down, v7.PRIMARY.system())
    assert all(c.passed for c in checks), [(c.name, c.values) for c in checks if not c.passed]


@pytest.mark.slow
def test_v7_negative_control_stiffer_mesh_fails(sweeps):
    up, down = sweeps
    stiff = dataclasses.replace(v7.PRIMARY, k=1.1)
    br = v7.primary_branch(stiff)
    checks = v7.sweep_checks(br, up, down)  # interpolated branch RMS: the miss is large
    failed = {c.name for c in checks if not c.passed}
    assert {"jump_up", "rms_lower_branch_sweep_up"} <= failed


@pytest.mark.slow
def test_v7_period_doubling():
    checks, data = v7.parametric_checks()
    assert all(c.passed for c in checks), [(c.name, c.values) for c in checks if not c.passed]
    # negative control: without parametric excitation there is no period doubling
    checks0, _ = v7.parametric_checks(dataclasses.replace(v7.PARAMETRIC, eps=0.0))
    assert not checks0[0].passed


def test_v7_registered():
    assert get_case("V7") is v7
