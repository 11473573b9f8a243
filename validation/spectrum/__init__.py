"""The predicted spectrum per sensor: healthy and faulted lines, their checks and marks.

The line and result types come from :mod:`validation.spectrum.lines`; :func:`predict_spectrum`
and :class:`SpectrumOptions` (:mod:`validation.spectrum.healthy`) are loaded on first use, so
that importing a leaf module of the package (``lines``, ``sampled``, ``marks``, as
:mod:`validation.analyses` does) does not load the Floquet forced-response and long-period
stack behind the prediction.
"""

from validation.spectrum.lines import (
    EXCITATIONS,
    Line,
    SensorSpectrum,
    SpectrumInputError,
    SpectrumResult,
)

__all__ = [
    "EXCITATIONS",
    "Line",
    "SensorSpectrum",
    "SpectrumInputError",
    "SpectrumOptions",
    "SpectrumResult",
    "predict_spectrum",
]


def __getattr__(name: str):
    """``predict_spectrum`` and ``SpectrumOptions`` from :mod:`validation.spectrum.healthy`,
    imported when first asked for (module attribute hook, PEP 562)."""
    if name in ("predict_spectrum", "SpectrumOptions"):
        from validation.spectrum import healthy

        return getattr(healthy, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
