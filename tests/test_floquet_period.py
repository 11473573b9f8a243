"""Common fundamental of commensurate mesh frequencies."""

from fractions import Fraction

import numpy as np
import pytest

from floquet import (
    IncommensurateError,
    PeriodError,
    common_fundamental,
    gear_train_frequencies,
    harmonic_numbers,
)


def test_testbed_meshes():
    assert common_fundamental([912.0, 547.2]) == pytest.approx(182.4, rel=1e-14)
    np.testing.assert_array_equal(harmonic_numbers([912.0, 547.2], 182.4), [5, 3])


def test_exact_from_teeth():
    # 1710 rpm = 28.5 Hz input; 32/80 then 48/64
    out = gear_train_frequencies(Fraction(1710, 60), [(32, 80), (48, 64)])
    assert out["shaft_hz"] == pytest.approx([28.5, 11.4, 8.55], rel=1e-15)
    assert out["mesh_hz"] == pytest.approx([912.0, 547.2], rel=1e-15)
    assert out["fundamental_hz"] == pytest.approx(182.4, rel=1e-15)
    assert out["harmonics"] == [5, 3]
    # integers and Fractions stay exact
    assert common_fundamental([Fraction(912), Fraction(2736, 5)]) == Fraction(912, 5)
    assert common_fundamental([12, 18, 30]) == 6


def test_single_and_integer_multiples():
    assert common_fundamental([50.0]) == 50.0
    assert common_fundamental([100.0, 300.0, 250.0]) == pytest.approx(50.0)


def test_tolerance_and_incommensurate():
    # a ratio perturbed by 1e-12 is accepted, a tiny irrational offset is rejected
    assert common_fundamental([912.0, 547.2 * (1 + 1e-12)]) == pytest.approx(182.4, rel=1e-9)
    with pytest.raises(IncommensurateError, match="frequencies"):
        common_fundamental([1.0, np.sqrt(2.0)])
    with pytest.raises(IncommensurateError):
        common_fundamental([912.0, 547.2 * (1 + 1e-6)], rtol=1e-9)
    # a looser tolerance with small denominators accepts it
    assert common_fundamental([912.0, 547.2 * (1 + 1e-6)], rtol=1e-5, max_denominator=10) == (
        pytest.approx(182.4)
    )


def test_bad_input():
    with pytest.raises(PeriodError, match="frequencies"):
        common_fundamental([912.0, -1.0])
    with pytest.raises(PeriodError):
        common_fundamental([])
    with pytest.raises(PeriodError, match="stages"):
        gear_train_frequencies(28.5, [(32, 0)])
    with pytest.raises(PeriodError, match="input_hz"):
        gear_train_frequencies(-1.0, [(32, 80)])
    assert issubclass(IncommensurateError, ValueError)
