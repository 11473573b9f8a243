"""Tooth faults and manufacturing errors on named teeth: the description's ``[[faults]]``.

Each fault sits on one gear (``gear``) and, where it matters, one tooth (``tooth``, 0 to
z - 1, numbered in engagement order: tooth k is in the k-th pair to engage after the pair
in contact at mesh phase 0, see :mod:`models.gears.tooth_stiffness`).  Types and sizes (SI):

==============  =======================  ================================================
``type``        sizes                    effect
==============  =======================  ================================================
``crack``       ``depth`` (m),           root crack of the loaded flank: reduced section in
                ``angle_deg`` (45)       the tooth's bending/shear/axial energies (PEM)
``spall``       ``length``, ``width``    lost contact width ``width`` while the contact
                (m)                      point is within ``length`` (along the path of
                                         contact) centred on the pitch point
``chipped``     ``length``, ``width``    lost width over the last ``length`` of the path
                (m)                      towards the tooth's tip
``missing``     --                       the tooth carries no load
``runout``      ``amplitude`` (m)        eccentricity: once-per-revolution transmission
                                         error ``a cos(2 pi (p - tooth) / z)`` along the
                                         line of action (peak at ``tooth``)
``pitch_error`` ``amplitude`` (m)        the tooth's flank is ``amplitude`` ahead: the
                                         pair's unloaded gap; the mesh's transmission error
                                         is the stiffness-weighted mean over the pairs
==============  =======================  ================================================

The stiffness of a mesh with faulty teeth is periodic in the faulty gear's revolution,
``z`` mesh cycles (``lcm(z_1, z_2)`` when both gears of the mesh are faulty).  It is the
mesh's own model (any of :mod:`models.gears.mesh_stiffness`) times the potential-energy ratio
faulted / healthy of :mod:`models.gears.tooth_stiffness`, sampled at ``SAMPLES_PER_CYCLE``
phases per mesh cycle with periodic linear interpolation (:class:`RevolutionStiffness`).
For ``potential_energy`` meshes this is the faulted PEM stiffness itself.

Checks (one-line :class:`models.description.errors.DescriptionError`, field path named): unknown
gear, a tooth index outside 0..z-1, sizes that do not belong to the type or are missing, a
crack that goes through the tooth, a spall or chip wider than the face or longer than the
path of contact, a runout or pitch error larger than half the backlash of a mesh of the gear
(the flanks would jam).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from models.description.errors import DescriptionError
from models.gears.healthy_mesh import healthy_stiffness_model
from models.gears.mesh_stiffness import TabulatedStiffness
from models.gears.tooth_stiffness import ToothDamage, mesh_pem

__all__ = [
    "FAULT_TYPES",
    "SAMPLES_PER_CYCLE",
    "STIFFNESS_TYPES",
    "Fault",
    "parse_faults",
    "RevolutionStiffness",
    "mesh_period_cycles",
    "tooth_damage",
    "faulted_stiffness_model",
    "transmission_error",
]

SAMPLES_PER_CYCLE = 256

# type -> (required sizes, optional sizes with defaults)
FAULT_TYPES = {
    "crack": (("depth",), {"angle_deg": 45.0}),
    "spall": (("length", "width"), {}),
    "chipped": (("length", "width"), {}),
    "missing": ((), {}),
    "runout": (("amplitude",), {}),
    "pitch_error": (("amplitude",), {}),
}
_SIZES = ("depth", "angle_deg", "length", "width", "amplitude")
#: Fault types that change a mesh stiffness (the others force the mesh through its
#: unloaded transmission error).
STIFFNESS_TYPES = ("crack", "spall", "chipped", "missing")
_STIFFNESS_TYPES = STIFFNESS_TYPES
_TE_TYPES = ("runout", "pitch_error")


@dataclass(frozen=True)
class Fault:
    """One fault (see the module docstring); sizes not used by the type are None."""

    gear: str
    type: str
    tooth: int = 0
    depth: float | None = None  # m, crack
    angle_deg: float | None = None  # crack angle to the centreline's normal
    length: float | None = None  # m, spall / chip, along the path of contact
    width: float | None = None  # m, lost face width
    amplitude: float | None = None  # m, runout / pitch error along the line of action


def _num(path, v, *, gt=None, ge=None, lt=None, le=None, unit="m", nonzero=False):
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise DescriptionError(path, v, f"a finite number ({unit})")
    bad = ((gt is not None and not v > gt) or (ge is not None and not v >= ge)
           or (lt is not None and not v < lt) or (le is not None and not v <= le)
           or (nonzero and v == 0))
    if bad:
        cond = [f"{op} {lim:g}" for op, lim in ((">", gt), (">=", ge), ("<", lt), ("<=", le))
                if lim is not None]
        if nonzero:
            cond.append("nonzero")
        raise DescriptionError(path, v, f"a number {' and '.join(cond)} ({unit})")
    return float(v)


def _mesh_of(gb, gear_name):
    return [(i, m) for i, m in enumerate(gb.meshes) if gear_name in (m.driver, m.driven)]


def parse_faults(items, gb) -> tuple[Fault, ...]:
    """Check the ``[[faults]]`` list (plain dicts) against the gearbox ``gb``.

    Raises :class:`models.description.errors.DescriptionError` naming ``faults[i].<field>``.
    """
    if items is None:
        return ()
    if not isinstance(items, list | tuple):
        raise DescriptionError("faults", items, "a list of [[faults]] tables")
    gears = {g.name: g for g in gb.gears}
    known = {f.name for f in dataclasses.fields(Fault)}
    out = []
    for i, d in enumerate(items):
        path = f"faults[{i}]"
        if isinstance(d, Fault):
            d = {k: v for k, v in dataclasses.asdict(d).items() if v is not None}
        if not isinstance(d, dict):
            raise DescriptionError(path, d, "a table")
        for key in d:
            if key not in known:
                raise DescriptionError(f"{path}.{key}", d[key],
                                       f"no such key (known: {', '.join(sorted(known))})")
        for req in ("gear", "type"):
            if req not in d:
                raise DescriptionError(f"{path}.{req}", None, "a value (required)")
        name = d["gear"]
        if not isinstance(name, str) or name not in gears:
            raise DescriptionError(f"{path}.gear", name, f"one of the gears ({', '.join(gears)})")
        kind = d["type"]
        if kind not in FAULT_TYPES:
            raise DescriptionError(f"{path}.type", kind,
                                   f"one of {', '.join(repr(t) for t in FAULT_TYPES)}")
        gear = gears[name]
        tooth = d.get("tooth", 0)
        if isinstance(tooth, bool) or not isinstance(tooth, int) or not 0 <= tooth < gear.teeth:
            raise DescriptionError(f"{path}.tooth", tooth,
                                   f"an integer from 0 to {gear.teeth - 1} "
                                   f"(gear {name!r} has {gear.teeth} teeth)")
        required, optional = FAULT_TYPES[kind]
        for key in _SIZES:
            if key in d and key not in required and key not in optional:
                sizes = ", ".join((*required, *optional)) or "none"
                raise DescriptionError(f"{path}.{key}", d[key],
                                       f"no such size for type {kind!r} (sizes: {sizes})")
        for key in required:
            if key not in d:
                raise DescriptionError(f"{path}.{key}", None, f"a value (required for {kind!r})")
        meshes = _mesh_of(gb, name)
        if not meshes:
            raise DescriptionError(f"{path}.gear", name, "a gear in mesh")
        sizes = dict(optional)
        sizes.update({k: d[k] for k in (*required, *optional) if k in d})
        f = Fault(gear=name, type=kind, tooth=int(tooth))
        if kind == "crack":
            ang = _num(f"{path}.angle_deg", sizes["angle_deg"], gt=0, le=90, unit="deg")
            depth = _num(f"{path}.depth", sizes["depth"], gt=0)
            mi, _ = meshes[0]
            pem = mesh_pem(gb, mi)
            tooth_geo = pem.driver if gb.meshes[mi].driver == name else pem.driven
            h_root = float(tooth_geo.centreline(tooth_geo.root_radius)[1])
            limit = 2 * h_root / math.sin(math.radians(ang))
            if depth >= limit:
                raise DescriptionError(f"{path}.depth", depth,
                                       f"a crack depth < {limit:.4g} m (through the "
                                       f"{2 * h_root:.4g} m root section at {ang:g} deg)")
            f = dataclasses.replace(f, depth=depth, angle_deg=ang)
        elif kind in ("spall", "chipped"):
            face = min(min(gb.gear(m.driver).face_width, gb.gear(m.driven).face_width)
                       for _, m in meshes)
            width = _num(f"{path}.width", sizes["width"], gt=0)
            if width >= face:
                raise DescriptionError(f"{path}.width", width,
                                       f"a width < the face width {face:g} m")
            path_len = min(mesh_pem(gb, mi).contact_ratio * mesh_pem(gb, mi).base_pitch
                           for mi, _ in meshes)
            length = _num(f"{path}.length", sizes["length"], gt=0)
            if length > path_len:
                raise DescriptionError(f"{path}.length", length,
                                       f"a length <= the path of contact {path_len:.4g} m")
            f = dataclasses.replace(f, width=width, length=length)
        elif kind in _TE_TYPES:
            amp = _num(f"{path}.amplitude", sizes["amplitude"], gt=0 if kind == "runout"
                       else None, nonzero=True)
            for _, m in meshes:
                if m.backlash > 0 and abs(amp) >= m.backlash / 2:
                    raise DescriptionError(
                        f"{path}.amplitude", amp,
                        f"|amplitude| < half the backlash of mesh {m.name!r} "
                        f"({m.backlash / 2:g} m): larger errors jam the flanks")
            f = dataclasses.replace(f, amplitude=amp)
        out.append(f)
    return tuple(out)


# --------------------------------------------------------------------------- stiffness
@dataclass(frozen=True)
class RevolutionStiffness:
    """Mesh stiffness periodic over ``cycles`` mesh cycles (a gear revolution), N/m.

    ``samples`` at phases ``p = s / per_cycle``, s = 0 .. cycles * per_cycle - 1;
    periodic linear interpolation.  Its Fourier series is in harmonics of the revolution:
    ``k(p) = sum_j c_j exp(2 pi i j p / cycles)`` (:meth:`revolution_coefficients`, exact
    for the interpolant).  :meth:`coefficients` in mesh harmonics is refused: the mesh
    period is not a period of this stiffness (use
    :func:`validation.faults.steady.long_period_system`).
    """

    samples: tuple[float, ...]
    cycles: int

    @property
    def mean(self) -> float:
        return float(np.mean(self.samples))

    @property
    def per_cycle(self) -> int:
        return len(self.samples) // self.cycles

    def value(self, p):
        s = np.asarray(self.samples, float)
        n = len(s)
        x = np.mod(np.asarray(p, float), self.cycles) * (n / self.cycles)
        return np.interp(x, np.arange(n + 1), np.append(s, s[0]))

    def revolution_coefficients(self, n: int) -> np.ndarray:
        s = np.asarray(self.samples, float)
        N = len(s)
        dft = np.fft.fft(s) / N
        j = np.arange(n + 1)
        return np.sinc(j / N) ** 2 * dft[j % N]

    def coefficients(self, n: int) -> np.ndarray:
        raise ValueError(
            f"the mesh stiffness is periodic over {self.cycles} mesh cycles (a faulty gear's "
            "revolution), not one: use validation.faults.steady for its Fourier blocks")


def mesh_period_cycles(gb, i: int) -> int:
    """Period (mesh cycles) of mesh ``i``'s stiffness and transmission error: the lcm of
    the teeth of its faulty gears (1 without faults)."""
    m = gb.meshes[i]
    p = 1
    for f in getattr(gb, "faults", ()):
        if f.gear in (m.driver, m.driven):
            p = math.lcm(p, gb.gear(f.gear).teeth)
    return p


def tooth_damage(gb, i: int):
    """Callable ``j -> (ToothDamage | None, ToothDamage | None)``: the damage of the driver's
    and the driven tooth of pair ``j`` of mesh ``i`` (stiffness faults only)."""
    m = gb.meshes[i]
    pem = mesh_pem(gb, i)
    rho_end = pem.rho_start + pem.contact_ratio * pem.base_pitch
    rho_pitch = pem.driver.base_radius * math.tan(pem.pressure_angle)
    per_tooth = {}
    for f in gb.faults:
        if f.type not in _STIFFNESS_TYPES or f.gear not in (m.driver, m.driven):
            continue
        role = 0 if f.gear == m.driver else 1
        key = (role, f.tooth)
        dmg = per_tooth.get(key, ToothDamage())
        if f.type == "crack":
            dmg = dataclasses.replace(dmg, crack_depth=max(dmg.crack_depth, f.depth),
                                      crack_angle=math.radians(f.angle_deg))
        elif f.type == "missing":
            dmg = dataclasses.replace(dmg, missing=True)
        else:
            if f.type == "spall":
                lo, hi = rho_pitch - f.length / 2, rho_pitch + f.length / 2
            elif role == 0:  # chip at the driver's tip: end of the path of contact
                lo, hi = rho_end - f.length, rho_end
            else:  # the driven tooth's tip meets the start of the path
                lo, hi = pem.rho_start, pem.rho_start + f.length
            dmg = dataclasses.replace(dmg, lost_width=dmg.lost_width + ((lo, hi, f.width),))
        per_tooth[key] = dmg
    za, zb = gb.gear(m.driver).teeth, gb.gear(m.driven).teeth

    def damage(j: int):
        return per_tooth.get((0, j % za)), per_tooth.get((1, j % zb))

    return damage


def faulted_stiffness_model(gb, i: int, per_cycle: int | None = None):
    """The stiffness model of mesh ``i`` with the description's faults.

    Without stiffness faults on the mesh's gears: the healthy model.  Otherwise a
    :class:`RevolutionStiffness`: the healthy model times the PEM ratio faulted / healthy,
    ``per_cycle`` samples per mesh cycle (default: the healthy model's own for tabulated
    models, so that the healthy teeth's stiffness is unchanged, else
    :data:`SAMPLES_PER_CYCLE`).
    """
    healthy_gb = dataclasses.replace(gb, faults=())
    base = healthy_stiffness_model(healthy_gb, i)
    m = gb.meshes[i]
    if not any(f.type in _STIFFNESS_TYPES and f.gear in (m.driver, m.driven)
               for f in gb.faults):
        return base
    if per_cycle is None:
        per_cycle = (len(base.samples) if isinstance(base, TabulatedStiffness)
                     else SAMPLES_PER_CYCLE)
    cycles = mesh_period_cycles(gb, i)
    pem = mesh_pem(gb, i)
    p = np.arange(cycles * per_cycle) / per_cycle
    k_h = pem.mesh_stiffness(p[:per_cycle])
    k_f = pem.mesh_stiffness(p, damage=tooth_damage(gb, i))
    ratio = k_f / np.tile(k_h, cycles)
    # the healthy model over one cycle, tiled: bit-identical cycles where no faulty tooth
    # is in contact (repetition detection relies on it)
    k = np.tile(np.asarray(base.value(p[:per_cycle]), float), cycles) * ratio
    return RevolutionStiffness(tuple(float(v) for v in k), cycles)


def transmission_error(gb, i: int, p):
    """Unloaded transmission error (m, along the line of action, positive = the pair's
    flanks ahead) of mesh ``i`` at mesh phases ``p`` (cycles) from runout and pitch errors:
    runout terms plus the stiffness-weighted mean of the pairs' pitch errors."""
    m = gb.meshes[i]
    p = np.asarray(p, float)
    e = np.zeros(p.shape)
    pitch = {}
    for f in gb.faults:
        if f.gear not in (m.driver, m.driven):
            continue
        z = gb.gear(f.gear).teeth
        if f.type == "runout":
            e = e + f.amplitude * np.cos(2 * np.pi * (p - f.tooth) / z)
        elif f.type == "pitch_error":
            role = 0 if f.gear == m.driver else 1
            pitch[(role, f.tooth)] = pitch.get((role, f.tooth), 0.0) + f.amplitude
    if pitch:
        pem = mesh_pem(gb, i)
        za, zb = gb.gear(m.driver).teeth, gb.gear(m.driven).teeth
        J, Q = pem.pairs_at(p.ravel())
        on = np.isfinite(Q)
        k = np.zeros(Q.shape)
        k[on] = pem.pair_stiffness(Q[on])
        ej = np.vectorize(lambda j: pitch.get((0, j % za), 0.0) + pitch.get((1, j % zb), 0.0))
        eJ = ej(J)
        e = e + ((k * eJ).sum(axis=1) / k.sum(axis=1)).reshape(p.shape)
    return e
