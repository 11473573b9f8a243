"""Floquet-type exponents of a gearbox on a rolling-element bearing: the quasi-periodic Hill
method on the model linearized about its static load.

The bearing's tangent stiffness repeats at its element-pass frequency ``f_b`` (BPFO for a
fixed outer ring under a stationary load), the meshes at the fundamental ``f_0``; the two are
in general incommensurate, so the linearized model

    M xi'' + C xi' + [K_amm(t) - R^T K_l R + R^T K_b(t) R] xi = 0

(:func:`validation.spectrum.rolling_lines.rolling_linear_system`: the AMM model with the
bearing's Hertzian tangent sampled over one element-pass period at the static state) has no
period.  Its exponents come from :func:`floquet.quasi_hill` on ``omega = 2 pi (f_0, f_b)``:
``success`` only when they agree to ``tol`` from ``H`` to ``H + e_a`` in each direction.
No Floquet result on the mesh period is given (it is not a period of this model).

Several rolling bearings: one more direction per distinct element-pass frequency,
``omega = 2 pi (f_0, f_b1, ..., f_bm)``, the lattice ``(H_mesh, H_b1, ..., H_bm)`` (default
``(16, 6, 4, ...)``), ``success`` only when converged from ``H`` to ``H + e_a`` in every
direction.  Rational relations ``p f_a = q f_c`` (the same bearing on geared shafts) are kept
as independent directions: the lattice then holds the exponents of every relative cage
phase, which differ only at order ``p + q`` in the bearing variation (bound in the message).

Truncation: the lattice ``H = (H_mesh, H_b)`` (total degree); the bearing stiffness series
is cut at harmonic ``H_b - 1`` of ``f_b`` (the lattice reaches past the coefficient's
harmonics, so the ``H + e_a`` check measures the lattice truncation of that series); the cut
itself is stated (the tail ratio of the last harmonic kept to the first).  What is left out:
the Hertzian force's dependence on ``xi`` beyond first order (a small-vibration result about
the static state) and the contact loss ``xi`` could cause.
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.linalg as sla

from floquet.quasiperiodic import QuasiPeriodicSystem, quasi_hill
from floquet.resultstyle import ResultBunch
from floquet.system import PeriodicSystem
from models.bearings.description import rolling_frequencies
from models.gears.geometry import shaft_speed_ratios
from validation.spectrum.rolling_lines import (
    merge_frequencies,
    rational_relations,
    rolling_linear_system,
)

__all__ = ["RollingFloquet", "rolling_floquet", "rolling_quasi_system", "mesh_periodic_system",
           "reduction_basis", "ROUTE", "ROUTE_SEVERAL", "DEFAULT_HARMONICS"]

#: the route named in every result
ROUTE = ("quasi-periodic hill (mesh f0, ball pass BPFO of {names}), linearized about the "
         "static load")
#: the route with several distinct element-pass frequencies
ROUTE_SEVERAL = ("quasi-periodic hill (mesh f0, ball passes BPFO of {names}), linearized about "
                 "the static load")
#: lattice truncation (mesh fundamental, element-pass frequency) when none is given
DEFAULT_HARMONICS = (16, 8)


class RollingFloquet(ResultBunch):
    """Outcome of :func:`rolling_floquet`.

    Keys: ``model`` (``"amm"``), ``route``, ``method`` (``"quasi-periodic hill"``),
    ``success``, ``message``, ``n_dof``, ``modes_kept`` (Galerkin basis size),
    ``cutoff_hz`` (None: all DOF), ``exponents`` ((2n,) complex, rad/s, NaN where
    undetermined), ``frequencies_hz`` ((2n,), Hz), ``stable``, ``stability_determined``,
    ``max_growth_rate`` (1/s), ``fundamental_hz``, ``bpfo_hz`` ({bearing: Hz}),
    ``base_frequencies_hz`` ((2,), Hz), ``frequency_names``, ``harmonics`` (H),
    ``bearing_harmonics`` (the bearing stiffness series' cut), ``bearing_series_tail``
    (|K_b| of the last harmonic kept over the first), ``variation_scale``,
    ``bearing_variation``, ``lattice_size``, ``hill_size``, ``change``, ``edge_energy``,
    ``undetermined``, ``quasi`` (the :class:`floquet.quasiperiodic.QuasiPeriodicResult`),
    ``system`` (the :class:`floquet.quasiperiodic.QuasiPeriodicSystem`), ``seconds`` (s).
    """

    UNITS = {"exponents": "rad/s", "frequencies_hz": "Hz", "max_growth_rate": "1/s",
             "fundamental_hz": "Hz", "bpfo_hz": "Hz", "base_frequencies_hz": "Hz",
             "seconds": "s"}


def _check_h(harmonics) -> tuple[int, ...] | None:
    """``(H_mesh, H_b1, ...)`` (``H_mesh >= 1``, each ``H_b >= 2``) or None (the default,
    once the number of frequency directions is known)."""
    if harmonics is None:
        return None
    h = list(np.atleast_1d(harmonics))
    if len(h) < 2 or any(isinstance(v, bool) or not isinstance(v, int | np.integer)
                         for v in h) or h[0] < 1 or min(h[1:]) < 2:
        raise ValueError(f"harmonics: expected (H_mesh >= 1, H_bpfo >= 2, ...) integers, got "
                         f"{harmonics!r}")
    return tuple(int(v) for v in h)


def _default_h(m: int) -> tuple[int, ...]:
    """The default lattice for ``m`` distinct element-pass frequencies."""
    return DEFAULT_HARMONICS if m == 1 else (DEFAULT_HARMONICS[0],) + (6,) + (4,) * (m - 1)


def _directions(gb) -> int:
    """Number of distinct element-pass frequencies of the rolling bearings (orders of the
    motor speed: the cage order times the number of elements, as the bearing forces)."""
    ratio = shaft_speed_ratios(gb)
    orders = [rolling_frequencies(b.rolling, 1.0).ftf * abs(float(ratio[b.shaft]))
              * b.rolling.elements for b in gb.bearings if b.rolling is not None]
    return len(merge_frequencies(orders)[0])


def rolling_quasi_system(gb, harmonics=None, *, speed_rpm: float | None = None,
                         modes_per_plane: int = 2, basis: str = "modes",
                         bearing_variation: bool = True, variation_scale: float = 1.0) -> dict:
    """The linearized model's quasi-periodic system on ``(f_0, f_b)``.

    Parameters
    ----------
    gb : Gearbox
        With one healthy ``[bearings.rolling]``.
    harmonics : (int, int), optional
        Lattice truncation ``(H_mesh, H_b)``; the bearing series is cut at ``H_b - 1``.
    speed_rpm, modes_per_plane, basis
        As :func:`validation.spectrum.rolling_lines.rolling_steady_state`.
    bearing_variation : bool
        False: the bearing at its cage-angle mean stiffness (no ``f_b`` harmonics).
    variation_scale : float
        Factor on the bearing stiffness harmonics ``m != 0`` (the mean kept): 1 is the
        model, 0 its cage-mean bearing.

    Returns
    -------
    dict
        :func:`rolling_linear_system`'s dict with ``system`` scaled, plus ``harmonics`` (H),
        ``bearing_harmonics`` and ``bearing_series_tail``.
    """
    H = _check_h(harmonics)
    m = _directions(gb)
    if H is None:
        H = _default_h(m)
    if len(H) != 1 + m:
        raise ValueError(f"harmonics: expected {1 + m} integers (mesh and {m} ball-pass "
                         f"frequencies), got {harmonics!r}")
    if not np.isfinite(variation_scale):
        raise ValueError(f"variation_scale: expected a finite number, got {variation_scale!r}")
    lin = rolling_linear_system(gb, speed_rpm=speed_rpm, modes_per_plane=modes_per_plane,
                                basis=basis, harmonics=(H[0],) + tuple(h - 2 for h in H[1:]),
                                bearing_variation=bearing_variation)
    qs = lin["system"]
    Kh = {k: (v * variation_scale if any(k[1:]) else v) for k, v in qs.K_harmonics.items()}
    qs = QuasiPeriodicSystem.from_harmonics(qs.M, qs.C_harmonics, Kh, qs.omega)
    tails = []
    for a, (_, kb) in enumerate(lin["series"]):
        tails.append(float(np.abs(kb[H[1 + a] - 1]).max() / np.abs(kb[1]).max())
                     if np.any(kb[1]) else 0.0)
    return dict(lin, system=qs, harmonics=H, bearing_harmonics=H[1] - 1,
                bearing_series_tail=tails[0], bearing_harmonics_all=[h - 1 for h in H[1:]],
                bearing_series_tails=tails)


def _relations_note(lin, freqs, dir_names, varied) -> str:
    """The message's account of rational relations ``p f_a = q f_c`` between distinct
    element-pass frequencies.  On such a frequency vector the lattice (the torus lift) has
    the exponents of every relative cage phase of the two bearings (arbitrary in a machine:
    it depends on where the elements stood at start-up); they differ only through coupling
    chains of order ``p + q`` in the bearing variation, bounded by ``v ** (p + q)`` with
    ``v`` the largest harmonic of the stiffness variation relative to the mean."""
    rel = rational_relations(freqs)
    if not rel or not varied:
        return ""
    K0 = np.abs(lin["series"][0][1][0]).max()
    v = max(float(np.abs(kb[1:kb.shape[0] // 2]).max()) for _, kb in lin["series"]) / K0
    order = min(p + q for *_, p, q in rel)
    return ("; rational relations " + ", ".join(
        f"{p} BPFO ({dir_names[a]}) = {q} BPFO ({dir_names[c]})" for a, c, p, q in rel)
        + f" kept as independent directions: the exponents' dependence on the bearings' "
        f"relative cage phase enters at order {order} in the variation ({v:.2g} of the "
        f"mean per harmonic: <= {v ** order:.1g} relative)")


def mesh_periodic_system(system: QuasiPeriodicSystem) -> PeriodicSystem:
    """A system without bearing harmonics (all ``K_(j, 0)``) as the periodic system on the
    mesh period ``2 pi / omega_0``; refuses one that varies at the second frequency."""
    if any(any(k[1:]) and np.any(v) for k, v in system.K_harmonics.items()):
        raise ValueError("system: varies at the element-pass frequency; the mesh period is "
                         "not a period of it")
    K = {k[0]: v for k, v in system.K_harmonics.items()}
    C = {k[0]: v for k, v in system.C_harmonics.items()}
    return PeriodicSystem.from_harmonics(system.M, C, K, 2 * math.pi / system.omega[0])


def reduction_basis(system: QuasiPeriodicSystem, cutoff_hz: float) -> np.ndarray:
    """Galerkin basis (n, r): the mean system's undamped modes below ``cutoff_hz`` (Hz) and
    the static correction of the others on the column space of the varying stiffness (the
    meshes' lines of action and the bearing's two directions)."""
    M, _, K0 = system.mean()
    K0 = 0.5 * (K0 + K0.T)
    lam, phi = sla.eigh(K0, M)
    keep = phi[:, lam < (2 * math.pi * cutoff_hz) ** 2]
    var = [v for k, v in system.K_harmonics.items() if any(k) and np.any(v)]
    if not var or keep.shape[1] == system.n:
        return keep
    B = np.hstack([np.hstack([v.real, v.imag]) for v in var])
    u, sv, _ = np.linalg.svd(B, full_matrices=False)
    S = np.linalg.solve(K0, u[:, sv > 1e-10 * sv[0]])
    S = S - keep @ (keep.T @ M @ S)
    w, q = sla.eigh(S.T @ M @ S)
    S = S @ q[:, w > 1e-12 * w.max()] / np.sqrt(w[w > 1e-12 * w.max()])
    return np.hstack([keep, S])


def rolling_floquet(gb, harmonics=None, *, speed_rpm: float | None = None,
                    modes_per_plane: int = 2, basis: str = "modes",
                    bearing_variation: bool = True, variation_scale: float = 1.0,
                    tol: float = 1e-6, cutoff_hz: float | None = None) -> RollingFloquet:
    """Exponents of the linearized gearbox on its rolling bearing (module doc).

    Parameters as :func:`rolling_quasi_system`; ``tol``: the relative agreement asked of
    the exponents from ``H`` to ``H + e_a`` (:func:`floquet.quasi_hill`); ``cutoff_hz``
    (Hz, None or 0: all DOF): reduce to the mean system's modes below it plus their static
    correction (:func:`reduction_basis`) before the Hill method.

    Returns
    -------
    RollingFloquet
    """
    t0 = time.perf_counter()
    lin = rolling_quasi_system(gb, harmonics, speed_rpm=speed_rpm,
                               modes_per_plane=modes_per_plane, basis=basis,
                               bearing_variation=bearing_variation,
                               variation_scale=variation_scale)
    qs, H, names = lin["system"], lin["harmonics"], lin["names"]
    n_full = qs.n
    if cutoff_hz:
        if not (np.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise ValueError(f"cutoff_hz: expected a frequency > 0 (Hz), got {cutoff_hz!r}")
        qs = qs.project(reduction_basis(qs, cutoff_hz))
    res = quasi_hill(qs, H, tol=tol)
    f0, freqs, group = lin["model"].fundamental_hz, lin["frequencies_hz"], lin["group"]
    dir_names = [", ".join(nm for nm, g in zip(names, group, strict=True) if g == a)
                 for a in range(len(freqs))]
    varied = bearing_variation and variation_scale != 0
    if len(freqs) == 1:
        route = ROUTE.format(names=", ".join(names))
        fb = lin["fb_hz"]
        cut = (f"bearing stiffness series to harmonic {lin['bearing_harmonics']} of BPFO (its "
               f"last / first = {lin['bearing_series_tail']:.2g})" if varied
               else "bearing at its cage-mean stiffness")
        head = f"BPFO {fb:.6g} Hz"
    else:
        route = ROUTE_SEVERAL.format(names="; ".join(dir_names))
        cut = ("bearing stiffness series to harmonics " + ", ".join(
            f"{h} of BPFO ({nm}) (last / first {t:.2g})" for h, nm, t in
            zip(lin["bearing_harmonics_all"], dir_names, lin["bearing_series_tails"],
                strict=True)) if varied else "bearings at their cage-mean stiffness")
        head = "BPFO " + ", ".join(f"{f:.6g}" for f in freqs) + " Hz"
        cut += _relations_note(lin, freqs, dir_names, varied)
    red = (f"{qs.n} of {n_full} DOF: the modes below {cutoff_hz:g} Hz and their static "
           "correction" if cutoff_hz else f"all {n_full} DOF")
    msg = (f"{route}: {head}, mesh fundamental {f0:.6g} Hz (no common period: the "
           f"mesh period is not used); {cut}; {red}; {res['message']}")
    return RollingFloquet(
        model="amm", route=route, method="quasi-periodic hill", success=bool(res["success"]),
        message=msg, n_dof=n_full, modes_kept=qs.n, cutoff_hz=cutoff_hz or None,
        exponents=res["exponents"],
        frequencies_hz=res["frequencies_hz"], stable=bool(res["stable"]),
        stability_determined=bool(res["stability_determined"] and res["success"]),
        max_growth_rate=res["max_growth_rate"], fundamental_hz=f0,
        bpfo_hz=dict(zip(names, lin["bearing_hz"], strict=True)),
        base_frequencies_hz=np.array([f0] + list(freqs)),
        frequency_names=[["mesh fundamental"]] + [[f"BPFO ({nm})"] for nm in dir_names],
        harmonics=list(H),
        bearing_harmonics=lin["bearing_harmonics"],
        bearing_series_tail=lin["bearing_series_tail"], variation_scale=float(variation_scale),
        bearing_variation=bool(bearing_variation), lattice_size=res["lattice_size"],
        hill_size=res["hill_size"], change=res["change"], edge_energy=res["edge_energy"],
        undetermined=res["undetermined"], quasi=res, system=qs,
        seconds=time.perf_counter() - t0)
