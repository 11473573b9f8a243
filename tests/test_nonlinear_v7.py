"""V7 (nonlinear backlash): the case passes, and a structural change of the continued model
(10 % stiffer mesh) against the same brute-force sweeps makes it fail."""

from __future__ import annotations

import dataclasses

import pytest

from validation.suite.cases import get_case
from validation.suite.cases import v7_nonlinear as v7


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


@pytest.mark.slow
def test_v7_branch_switch_robust_to_round_off():
    """The period-doubling branch switch lands on the same genuine 2T orbit when the model
    or the starting orbit is perturbed at round-off level (1e-12 relative): it once failed
    under multithreaded BLAS round-off.  The 2T RMS at the test frequency agrees to the
    interpolation between continuation points (<= 1e-3), and the odd sub-harmonics carry
    most of it."""
    import numpy as np

    from floquet.nonlinear import continuation, switch_period_doubling

    rng = np.random.default_rng(7)
    rms, fracs = [], []
    for trial in range(3):
        gp = v7.PARAMETRIC
        if trial < 2:
            gp = dataclasses.replace(gp, **{k: getattr(gp, k) * (1 + 1e-12 * rng.standard_normal())
                                            for k in ("c", "eps", "load")})
        sysm = gp.system()
        br = continuation(sysm, 1.7, 2.3, harmonics=12, max_step=0.1)
        pd = max((b for b in br.bifurcations if b.type == "period_doubling"),
                 key=lambda b: b.parameter)
        if trial == 2:  # perturbed starting orbits instead
            for j in (pd.index, pd.index + 1):
                s = br.solutions[j]
                br.solutions[j] = dataclasses.replace(
                    s, coefficients=s.coefficients * (1 + 1e-12 * rng.standard_normal(
                        s.coefficients.shape)))
        b2 = switch_period_doubling(sysm, br, pd, 1.5, harmonics=24, max_step=0.2,
                                    bounds=(1.5, 2.5))
        assert b2.success, b2.message
        vals = v7._stable_values(b2, 2.03)
        assert len(vals) == 1, vals
        rms.append(vals[0])
        fracs.append(v7._subharmonic_at(b2, 2.03))
    assert np.ptp(rms) / np.mean(rms) < 1e-3, rms
    assert min(fracs) > 0.5, fracs
