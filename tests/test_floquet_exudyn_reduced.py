"""Floquet exponents of the Exudyn beam model: reduced sampled linearization vs unreduced.

The linearization of the Exudyn gearbox with beam shafts is sampled over one period
(:func:`floquet.from_exudyn`), reduced to the mean system's modes below a cutoff plus the
static correction of the rest (:func:`floquet.reduction.reduce_modal`) and solved by Hill.
Reference: the unreduced sampled system solved by Hill (same samples, no reduction), on a
small beam mesh (2 elements per shaft, 95 DOF).  Measured relative errors of the exponents
below 3 kHz: at a 6 kHz cutoff median 4.5e-6, largest 1.2e-4 (the strongly damped 139 Hz
mode, zeta ~ 0.08, whose damping coupling to the dropped modes has no static correction: it
falls only slowly with the cutoff, 5.3e-5 at 24 kHz); at 48 kHz 4e-8 for all.  The test
asserts those orders (limits 3x the measured) and the convergence to the unreduced solve.
"""

import numpy as np
import pytest

from floquet import hill, match_exponents
from floquet.reduction import reduce_modal
from floquet.rigid import split_rigid_body
from models import testbed
from models.exudyn.build import exudyn_periodic_system

F_MAX = 3000.0


def _below(ex, f):
    return ex[np.abs(ex.imag) < 2 * np.pi * f]


@pytest.fixture(scope="module")
def beam():
    s = exudyn_periodic_system(testbed(), model="exudyn-beam", elements_per_shaft=2,
                               fix_motor=False)
    full = hill(s, harmonics="auto", tol=1e-10)
    assert full.success and full.rigid_body == 1, full.message  # the free rotation, found
    return s, full


def _errors(s, full, cutoff):
    red = hill(reduce_modal(s, cutoff).system, harmonics="auto", tol=1e-10)
    assert red.success, red.message
    ref = _below(full.unfolded_exponents, F_MAX)
    got = _below(red.unfolded_exponents, 1.1 * F_MAX)
    ia, ib = match_exponents(ref, got)
    assert ia.size == ref.size
    return np.abs(ref[ia] - got[ib]) / np.abs(ref[ia])


@pytest.mark.slow
def test_reduced_beam_exponents_match_unreduced(beam):
    s, full = beam
    e6 = _errors(s, full, 6000.0)
    assert np.median(e6) < 1.5e-5 and e6.max() < 4e-4
    e48 = _errors(s, full, 48000.0)
    assert e48.max() < 1.2e-7  # converges to the unreduced solve


def test_sampled_beam_rigid_rotation_detected_despite_sampling_noise(beam):
    """The imaginary parts of sampled harmonics are pure FFT noise; the rotation stays rigid."""
    s, _ = beam
    assert split_rigid_body(s).count == 1
    fixed = exudyn_periodic_system(testbed(), model="exudyn-beam", elements_per_shaft=2,
                                   fix_motor=True)
    assert split_rigid_body(fixed).count == 0
