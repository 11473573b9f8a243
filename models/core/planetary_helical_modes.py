"""Modes of a helical (three-dimensional) planetary stage and their types.

Eritenel & Parker (2009, J. Sound Vib. 325, 397-420) proved for the three-dimensional
lumped model of a helical planetary stage with identical, equally spaced planets that every
mode is of one of three types, the three-dimensional extension of Lin & Parker's (1999):

- **rotational-axial** (single): the central members rotate and move axially only (no
  in-plane translation, no tilt); every planet moves alike;
- **translational-tilting** (in pairs): the central members translate in the plane and
  tilt only (no rotation, no axial motion);
- **planet** (multiplicity N - 3): the central members at rest.

With six coordinates per member there are 12 rotational-axial modes, 12 pairs of
translational-tilting modes and 6 planet-mode frequencies (each N - 3 times); with the tilts
held (four coordinates per member) 10, 7 pairs and 4.  The in-plane part keeps Lin & Parker's
structure: a rotational-axial mode's central members do not translate in the plane (their
rotational type), a translational-tilting mode's do not rotate (their translational type).
:func:`classify_helical_modes` reads the type from the shapes; the counts are a check
(tests), not an assumption.

A planet-mode frequency can coincide exactly with a rotational-axial one when a coordinate is
loaded by the central members in no harmonic: here the planets' tilt about their radial
axis, which the point mesh at mid-face does not load (their tilt bearings alone hold it).
Such a group, central members at rest, is split by its planets-alike subspace: its dimension
counts as rotational-axial modes, the rest as planet modes.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import eigh

from models.core.planetary import PlanetaryModes
from models.core.planetary_helical import HelicalPlanetary, helical_matrices, helical_planetary

__all__ = ["HELICAL_MODE_TYPES", "classify_helical_modes", "helical_planetary_modes"]

#: The mode types of :func:`classify_helical_modes`.
HELICAL_MODE_TYPES = ("rotational-axial", "translational-tilting", "planet", "mixed")


def _groups(f: np.ndarray, rtol: float) -> list[np.ndarray]:
    out, start = [], 0
    for i in range(1, len(f) + 1):
        if i == len(f) or f[i] - f[i - 1] > rtol * max(f[i], 1.0):
            out.append(np.arange(start, i))
            start = i
    return out


def _index_sets(hp: HelicalPlanetary) -> dict[str, list]:
    """DOF indices of the central members' in-plane translations, rotations, axial
    translations and tilts, and each planet's coordinates (planar then added)."""
    n0, per = hp.planar.size, hp.per_member
    central = [hp.index(b) for b in range(3)]
    planets = []
    for j in range(hp.planet_count):
        i = hp.index(3 + j)
        planets.append([9 + 3 * j, 10 + 3 * j, 11 + 3 * j, *range(i, i + per)])
    del n0
    return {"translation": [0, 1, 3, 4, 6, 7], "rotation": [2, 5, 8], "axial": central,
            "tilt": [i + d for i in central for d in range(1, per)], "planets": planets}


def classify_helical_modes(frequencies, shapes, hp: HelicalPlanetary, rtol: float = 1e-7,
                           atol: float = 1e-6) -> tuple[tuple[str, ...], np.ndarray]:
    """Eritenel & Parker's mode types, from the mode shapes (module docstring).

    A group of frequencies equal within ``rtol`` (relative, 1 Hz floor) is one eigenspace; a
    component counts as zero below ``atol`` times the group's largest.

    Parameters
    ----------
    frequencies : array, shape (n,)
        Sorted natural frequencies (Hz).
    shapes : array, shape (n_dof, n)
        Mode shapes as columns (the coordinates of
        :func:`models.core.planetary_helical.helical_dof_names`).
    hp : HelicalPlanetary

    Returns
    -------
    (types, multiplicity) : tuple of str, int array
        Per mode, its group's type (:data:`HELICAL_MODE_TYPES`) and size.
    """
    f = np.asarray(frequencies, float)
    v = np.asarray(shapes)
    ix = _index_sets(hp)
    types, mult = [""] * len(f), np.zeros(len(f), int)
    for grp in _groups(f, rtol):
        sub = v[:, grp]
        scale = np.max(np.abs(sub))

        def part(key, sub=sub, scale=scale):
            return np.max(np.abs(sub[ix[key]]), initial=0.0) / scale

        pl = np.stack([sub[p] for p in ix["planets"]])  # (N, per planet, group)
        alike = np.max(np.abs(pl - pl[:1])) / scale
        in_plane, turn = part("translation") + part("tilt"), part("rotation") + part("axial")
        if in_plane < atol and turn < atol:
            # central members at rest: the planets' common motion (harmonic 0) is a
            # rotational-axial mode that met planet modes at the same frequency
            common = np.linalg.svd(pl.mean(axis=0) / scale, compute_uv=False)
            r0 = int(np.sum(common > atol))
            for k, i in enumerate(grp):
                types[i], mult[i] = (("rotational-axial", 1) if k < r0
                                     else ("planet", len(grp) - r0))
            continue
        if in_plane < atol and alike < atol and len(grp) == 1:
            kind = "rotational-axial"
        elif turn < atol and len(grp) == 2:
            kind = "translational-tilting"
        else:
            kind = "mixed"
        for i in grp:
            types[i], mult[i] = kind, len(grp)
    return tuple(types), mult


def helical_planetary_modes(stage, *, tilts: bool | None = None, rtol: float = 1e-7,
                            sun_drives: bool = True) -> PlanetaryModes:
    """Natural frequencies (mean mesh stiffness) and types of a stand-alone helical stage.

    Parameters
    ----------
    stage : PlanetaryStage or HelicalPlanetary
    tilts : bool, optional
        As :func:`models.core.planetary_helical.helical_planetary`.
    rtol : float
        Relative frequency difference under which modes are one degenerate group.
    sun_drives : bool

    Returns
    -------
    PlanetaryModes
        ``mode_types`` from :func:`classify_helical_modes`; shapes over the
        :func:`models.core.planetary_helical.helical_dof_names` coordinates, mass-normalized.
    """
    hp = stage if isinstance(stage, HelicalPlanetary) else helical_planetary(
        stage, sun_drives, tilts=tilts)
    m, k, _, _ = helical_matrices(hp)
    w2, vec = eigh(k, m)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    f[f < 1e-6 * f.max()] = 0.0
    types, mult = classify_helical_modes(f, vec, hp, rtol)
    return PlanetaryModes(f, vec, types, mult, hp.planet_count, 0.0)
