"""Transmission errors of the faults as mesh-phase functions for the time integrators.

:func:`models.gears.faults.transmission_error` defines the unloaded transmission error ``e`` (m,
along the line of action, positive = the pair's flanks ahead, i.e. more compression) of a
mesh from runout and pitch errors.  With it the mesh force is (the convention of
:func:`validation.faults.steady.transmission_error_load`)::

    F = k(p) f(u + e(p)) + c f'(u + e(p)) u',

``f`` the backlash function of Eqs. 10-11 (``f(u) = u`` in contact), ``u`` the deflection of
the gear bodies (``u = W x``) and ``p`` the mesh phase in cycles.  The mesh damping acts on
the bodies' relative velocity ``u'`` only, as in the Floquet/spectrum prediction (the
``c e'`` term is left out in both; it is ``2 zeta omega / omega_n`` of ``k e``).

Both time integrators (:func:`validation.amm.simulate.simulate` and the Exudyn mesh laws of
:mod:`models.exudyn.mesh`) evaluate ``e(p)`` through one :class:`MeshTransmissionError`
per mesh: runout terms in closed form, ``a cos(2 pi (p - tooth) / z)``, and the pitch-error
part (a stiffness-weighted mean over the pairs in contact, piecewise smooth with jumps
where pairs enter and leave) sampled at ``per_cycle`` phases per mesh cycle over the
mesh's fault period and interpolated linearly (periodic), as the faulted stiffness is
(:class:`models.gears.faults.RevolutionStiffness`).  So the two models get the same function.

:func:`fault_fundamental_hz` is the common fundamental of the mesh frequencies and the
fault periods (``gcd(f_mesh_i / cycles_i)``), :func:`describe_faults` one line per fault
for outputs and figures.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from models.gears.faults import SAMPLES_PER_CYCLE, mesh_period_cycles, transmission_error
from models.gears.geometry import fraction_gcd, mesh_orders, motor_hz

__all__ = [
    "TE_TYPES",
    "MeshTransmissionError",
    "mesh_transmission_error",
    "fault_fundamental_hz",
    "describe_faults",
    "faults_note",
]

TE_TYPES = ("runout", "pitch_error")


@dataclass(frozen=True)
class MeshTransmissionError:
    """Unloaded transmission error (m) of one mesh as a function of the mesh phase.

    Attributes
    ----------
    runout : tuple of (amplitude, tooth, teeth)
        Closed-form terms ``amplitude cos(2 pi (p - tooth) / teeth)`` (m).
    pitch_samples : tuple of float
        Pitch-error part at phases ``s / per_cycle``, s = 0 .. cycles * per_cycle - 1 (m);
        empty without pitch errors.
    cycles : int
        Period in mesh cycles (lcm of the teeth of the mesh's faulty gears).
    """

    runout: tuple = ()
    pitch_samples: tuple = ()
    cycles: int = 1

    def value(self, p):
        """e (m) at mesh phases p (cycles), array like p."""
        p = np.asarray(p, float)
        e = np.zeros(p.shape)
        for a, tooth, z in self.runout:
            e = e + a * np.cos(2 * np.pi * (p - tooth) / z)
        if self.pitch_samples:
            s = np.asarray(self.pitch_samples, float)
            n = s.size
            x = np.mod(p, self.cycles) * (n / self.cycles)
            e = e + np.interp(x, np.arange(n + 1), np.append(s, s[0]))
        return e

    def scalar(self):
        """The same function of one float with ``math`` (for user functions)."""
        terms = [(float(a), float(tooth), 2 * math.pi / z) for a, tooth, z in self.runout]
        s = [float(v) for v in self.pitch_samples]
        n = len(s)
        cycles = int(self.cycles)
        scale = n / cycles if n else 0.0
        cos = math.cos

        def e(p):
            out = 0.0
            for a, tooth, w in terms:
                out += a * cos(w * (p - tooth))
            if n:
                x = (p % cycles) * scale
                i = int(x)
                v = s[i % n]
                out += v + (x - i) * (s[(i + 1) % n] - v)
            return out

        return e


def mesh_transmission_error(gb, i: int, per_cycle: int | None = None):
    """The :class:`MeshTransmissionError` of mesh ``i``, or None without runout and pitch
    errors on its gears.  ``per_cycle`` samples per mesh cycle of the pitch-error part
    (default :data:`models.gears.faults.SAMPLES_PER_CYCLE`)."""
    m = gb.meshes[i]
    mine = [f for f in getattr(gb, "faults", ())
            if f.type in TE_TYPES and f.gear in (m.driver, m.driven)]
    if not mine:
        return None
    runout = tuple((float(f.amplitude), int(f.tooth), int(gb.gear(f.gear).teeth))
                   for f in mine if f.type == "runout")
    cycles = mesh_period_cycles(gb, i)
    samples = ()
    pitch = tuple(f for f in mine if f.type == "pitch_error")
    if pitch:
        n = int(per_cycle or SAMPLES_PER_CYCLE)
        p = np.arange(cycles * n) / n
        only = dataclasses.replace(gb, faults=pitch)
        samples = tuple(float(v) for v in transmission_error(only, i, p))
    return MeshTransmissionError(runout, samples, cycles)


def fault_fundamental_hz(gb, speed_rpm: float | None = None) -> float:
    """Common fundamental (Hz) of the mesh frequencies and the fault periods:
    ``gcd(f_mesh_i / cycles_i)`` with cycles_i of :func:`models.gears.faults.mesh_period_cycles`
    (the healthy fundamental without faults)."""
    orders = mesh_orders(gb)
    g = fraction_gcd(Fraction(orders[m.name]) / mesh_period_cycles(gb, i)
                      for i, m in enumerate(gb.meshes))
    return float(g) * motor_hz(gb, speed_rpm)


def _size_text(f) -> str:
    if f.type == "crack":
        return f"depth {f.depth * 1e3:.4g} mm at {f.angle_deg:g} deg"
    if f.type in ("spall", "chipped"):
        return f"length {f.length * 1e3:.4g} mm, width {f.width * 1e3:.4g} mm"
    if f.type in TE_TYPES:
        return f"amplitude {f.amplitude * 1e6:.4g} um"
    return ""


def describe_faults(gb) -> list[str]:
    """One line per fault of the description, e.g. ``"crack on gear1 tooth 3 (depth 1 mm at
    45 deg)"``; empty for a healthy gearbox."""
    out = []
    for f in getattr(gb, "faults", ()):
        size = _size_text(f)
        out.append(f"{f.type} on {f.gear} tooth {f.tooth}" + (f" ({size})" if size else ""))
    return out


def faults_note(gb) -> str:
    """``"faults: ..."`` (semicolon-separated) or ``"healthy (no faults)"``."""
    lines = describe_faults(gb)
    return "faults: " + "; ".join(lines) if lines else "healthy (no faults)"
