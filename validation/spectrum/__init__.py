"""The predicted spectrum per sensor: healthy and faulted lines, their checks and marks."""

from validation.spectrum.healthy import (
    EXCITATIONS,
    Line,
    SensorSpectrum,
    SpectrumInputError,
    SpectrumResult,
    predict_spectrum,
)

__all__ = [
    "EXCITATIONS",
    "Line",
    "SensorSpectrum",
    "SpectrumInputError",
    "SpectrumResult",
    "predict_spectrum",
]
