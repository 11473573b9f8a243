"""predict_spectrum's options: one frozen SpectrumOptions, keyword overrides checked against
its fields, the same result either way."""

from __future__ import annotations

import dataclasses

import pytest

from models import testbed
from validation.spectrum.healthy import SpectrumOptions, predict_spectrum, spectrum_options


def test_overrides_replace_fields_and_unknown_names_are_refused():
    base = SpectrumOptions(fmax_hz=2000.0)
    assert spectrum_options(base, excitation="transient") == dataclasses.replace(
        base, excitation="transient")
    assert spectrum_options(None) == SpectrumOptions()
    assert spectrum_options(base) is base
    with pytest.raises(TypeError, match="'fmax'"):
        spectrum_options(base, fmax=3000.0)
    with pytest.raises(TypeError, match="options"):
        spectrum_options({"fmax_hz": 2000.0})
    with pytest.raises(dataclasses.FrozenInstanceError):
        base.fmax_hz = 1.0


def test_options_object_and_keywords_give_the_same_spectrum():
    gb = testbed()
    a = predict_spectrum(gb, ["stage1.deflection"], fmax_hz=2000.0)
    b = predict_spectrum(gb, ["stage1.deflection"], SpectrumOptions(fmax_hz=2000.0))
    c = predict_spectrum(gb, ["stage1.deflection"], SpectrumOptions(fmax_hz=9.0),
                         fmax_hz=2000.0)
    assert a.to_dict() == b.to_dict() == c.to_dict()
    with pytest.raises(TypeError, match="unexpected keyword argument 'fmax'"):
        predict_spectrum(gb, ["stage1.deflection"], fmax=2000.0)
