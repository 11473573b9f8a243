"""Periodic mesh stiffness models: value at a mesh phase and analytic Fourier coefficients.

The mesh phase ``p`` is counted in mesh cycles (one tooth passing = 1), so
``p = teeth * gear_angle / (2 pi)``.  Every model gives ``value(p)`` and the complex
Fourier coefficients ``c_j`` (j >= 0) of ``k(p) = sum_j c_j exp(2 pi i j p)`` with
``c_{-j} = conj(c_j)``.  The coefficients are exact (closed form), never FFT samples of a
discontinuous function, which alias.

Models (registry :data:`MODELS`, keyed by the description's ``stiffness.model``):

``constant``     k = mean.
``sinusoidal``   k = mean (1 + variation cos 2 pi p).
``rectangular``  n = floor(eps) or n + 1 tooth pairs in contact; the higher level lasts the
                 fraction d = eps - n of the cycle, centred on p = 0.  Levels ``low``/``high``,
                 by default n k_p and (n + 1) k_p with the per-pair stiffness k_p = mean/eps.
                 c_0 = low + (high - low) d, c_j = (high - low) sin(j pi d) / (j pi).
``tabulated``    samples s_0..s_{N-1} at p = i/N, periodic linear interpolation; the Fourier
                 coefficients of the interpolant are c_j = sinc^2(j/N) * DFT_j / N.
``potential_energy``  the tooth-pair stiffnesses of :mod:`models.gears.tooth_stiffness` summed over
                 the pairs in contact, sampled at N phases per cycle and interpolated as
                 ``tabulated`` (same exact coefficients of the interpolant); built from the
                 gear geometry by :func:`models.gears.derived.mesh_stiffness_model`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "MODELS",
    "scalar_function",
    "ConstantStiffness",
    "SinusoidalStiffness",
    "RectangularStiffness",
    "TabulatedStiffness",
    "PotentialEnergyStiffness",
    "make_stiffness",
]


@dataclass(frozen=True)
class ConstantStiffness:
    mean: float

    def value(self, p):
        return np.full_like(np.asarray(p, float), self.mean)

    def coefficients(self, n: int) -> np.ndarray:
        c = np.zeros(n + 1, complex)
        c[0] = self.mean
        return c


@dataclass(frozen=True)
class SinusoidalStiffness:
    mean: float
    variation: float

    def value(self, p):
        return self.mean * (1.0 + self.variation * np.cos(2 * np.pi * np.asarray(p, float)))

    def coefficients(self, n: int) -> np.ndarray:
        c = np.zeros(n + 1, complex)
        c[0] = self.mean
        if n >= 1:
            c[1] = 0.5 * self.mean * self.variation
        return c


@dataclass(frozen=True)
class RectangularStiffness:
    low: float
    high: float
    duty: float  # fraction of the cycle at the high level, centred on p = 0

    @classmethod
    def from_contact_ratio(cls, mean: float, eps: float) -> RectangularStiffness:
        n = math.floor(eps)
        kp = mean / eps
        return cls(low=n * kp, high=(n + 1) * kp, duty=eps - n)

    @property
    def mean(self) -> float:
        return self.low + (self.high - self.low) * self.duty

    def value(self, p):
        frac = np.mod(np.asarray(p, float) + 0.5, 1.0) - 0.5  # in [-0.5, 0.5)
        return np.where(np.abs(frac) < self.duty / 2, self.high, self.low)

    def coefficients(self, n: int) -> np.ndarray:
        j = np.arange(1, n + 1)
        c = np.zeros(n + 1, complex)
        c[0] = self.mean
        c[1:] = (self.high - self.low) * np.sin(j * np.pi * self.duty) / (j * np.pi)
        return c

    def switch_phases(self) -> tuple[float, float]:
        """Phases (cycles, in [0, 1)) where the level changes: high -> low, low -> high."""
        return self.duty / 2, 1.0 - self.duty / 2


@dataclass(frozen=True)
class TabulatedStiffness:
    samples: tuple[float, ...]

    @property
    def mean(self) -> float:
        return float(np.mean(self.samples))

    def value(self, p):
        s = np.asarray(self.samples, float)
        n = len(s)
        x = np.mod(np.asarray(p, float), 1.0) * n
        return np.interp(x, np.arange(n + 1), np.append(s, s[0]))

    def coefficients(self, n: int) -> np.ndarray:
        s = np.asarray(self.samples, float)
        N = len(s)
        dft = np.fft.fft(s) / N
        j = np.arange(n + 1)
        return np.sinc(j / N) ** 2 * dft[j % N]


@dataclass(frozen=True)
class PotentialEnergyStiffness(TabulatedStiffness):
    """``potential_energy``: PEM mesh stiffness samples over one mesh cycle (N/m), with the
    periodic linear interpolation and exact coefficients of :class:`TabulatedStiffness`.

    ``contact_ratio`` is the mesh's; the double/triple-contact interval is centred on p = 0.
    """

    contact_ratio: float = 0.0


def scalar_function(model):
    """A scalar ``k(p)`` (N/m, p in cycles) with ``math`` for the closed-form models.

    Same values as ``model.value(p)``, about 20x cheaper per call than the numpy version:
    for integrator right-hand sides and Exudyn user functions called ~10^4 times per
    simulated 10 ms.  Other models fall back to ``value``.
    """
    if isinstance(model, ConstantStiffness):
        mean = float(model.mean)
        return lambda p: mean
    if isinstance(model, SinusoidalStiffness):
        mean, var = float(model.mean), float(model.variation)
        two_pi = 2.0 * math.pi
        return lambda p: mean * (1.0 + var * math.cos(two_pi * p))
    if isinstance(model, RectangularStiffness):
        lo, hi, half = float(model.low), float(model.high), 0.5 * float(model.duty)

        def rect(p):
            frac = (p + 0.5) % 1.0 - 0.5
            return hi if abs(frac) < half else lo

        return rect
    samples = getattr(model, "samples", None)
    if samples is not None:  # tabulated-like: periodic linear interpolation over `cycles`
        s = [float(v) for v in samples]
        n = len(s)
        cycles = int(getattr(model, "cycles", 1))
        scale = n / cycles

        def interp(p):
            x = (p % cycles) * scale
            i = int(x)
            a = s[i % n]
            return a + (x - i) * (s[(i + 1) % n] - a)

        return interp
    return lambda p: float(model.value(p))


MODELS = {
    "constant": ConstantStiffness,
    "sinusoidal": SinusoidalStiffness,
    "rectangular": RectangularStiffness,
    "tabulated": TabulatedStiffness,
    "potential_energy": PotentialEnergyStiffness,
}


def make_stiffness(spec, mean: float, contact_ratio: float):
    """The stiffness model of a :class:`models.description.schema.MeshStiffness`.

    ``mean`` is the resolved mean stiffness (the description's or ISO 6336's), N/m;
    ``contact_ratio`` the mesh's transverse contact ratio.
    """
    if spec.model not in MODELS:
        raise ValueError(
            f"stiffness.model = {spec.model!r}: expected one of {', '.join(MODELS)}"
        )
    if spec.model == "potential_energy":
        raise ValueError("stiffness.model = 'potential_energy' needs the gear geometry: "
                         "use models.gears.derived.mesh_stiffness_model")
    if spec.model == "constant":
        return ConstantStiffness(mean)
    if spec.model == "sinusoidal":
        return SinusoidalStiffness(mean, spec.variation)
    if spec.model == "rectangular":
        if spec.low is not None:
            duty = contact_ratio - math.floor(contact_ratio)
            return RectangularStiffness(spec.low, spec.high, duty)
        return RectangularStiffness.from_contact_ratio(mean, contact_ratio)
    return TabulatedStiffness(tuple(spec.samples))
