"""V9's AMM-against-Exudyn parts: the helical testbed in the Exudyn modal and beam models.

Each function takes the description of the AMM and, separately, the one built in Exudyn
(the same by default): a change made in Exudyn only (stage 1's hands flipped, the thrust
stiffness doubled) is the negative control the tests show failing.

* :func:`modal_frequency_check` -- natural frequencies at mean mesh stiffness, the Exudyn
  modal model (the AMM's structure in Exudyn items, its own helical mesh terms and axial
  nodes) against the AMM: the same equations, the eigensolver's round-off limit
  ``max(1e-10, 100 eps (f_max / f_i)^2)`` (as V1).
* :func:`beam_frequency_check` -- the Exudyn beam model (Timoshenko beams, distributed
  torsion, axial stiffness ``EA`` times :data:`AXIAL_FACTOR`: the AMM's axially rigid shaft)
  h^2-extrapolated from 16/32 and 32/64 elements per shaft against the AMM with the same
  physics (``shaft_theory = "timoshenko"``, ``torsion = "distributed"``), lowest
  :data:`BEAM_MODES`.  Limit per mode: the extrapolation's change from the 16/32 pair (the
  beam's discretization error, measured by refinement), the AMM basis' ``|f(3) - f(6)|``,
  the Timoshenko basis' floor 2e-5 (V1) and the axial compliance the factor leaves,
  ``max_s k_a L_s / (2 AXIAL_FACTOR E A_s)``.
* :func:`floquet_check` -- Floquet exponents of the sampled Exudyn modal linearization
  (``floquet.from_exudyn``, the V1 route) against the AMM's, Hill at the same truncation, on
  the paper's basis (3 free-free modes per plane) with the axial DOFs: 1e-9 relative.
* :func:`response_check` -- a time response from the static start (0.01 s at the operating
  speed): the stage-1 mesh deflection and the input shaft's axial displacement (its thrust
  over ``k_a``), Exudyn modal (generalized-alpha, Python mesh function, step h) against the
  standalone scipy integration (rtol 1e-9); limit twice the Richardson estimate of Exudyn's
  step error from a second run at h / 2 (as V1).

Units: Hz, s, m.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import scipy.linalg

from floquet import hill
from models.exudyn.build import exudyn_natural_frequencies, exudyn_periodic_system, simulate_exudyn
from models.exudyn.builder import build_exudyn_gearbox, new_system
from models.exudyn.helical import axial_stiffen_beams
from validation.amm.model import build_amm
from validation.amm.simulate import simulate
from validation.figures import pyplot, save
from validation.suite.cases.base import Check, check_max

__all__ = [
    "AXIAL_FACTOR",
    "BEAM_ELEMENTS",
    "BEAM_MODES",
    "beam_frequencies",
    "beam_frequency_check",
    "exudyn_variant",
    "floquet_check",
    "modal_frequency_check",
    "response_figure",
    "response_check",
]

#: Factor on the beam elements' axial stiffness EA: the AMM's axially rigid shafts.
AXIAL_FACTOR = 1e4
#: Beam refinements (elements per shaft): h^2-extrapolated from the last two, the error
#: bounded by the change from the first pair.
BEAM_ELEMENTS = (16, 32, 64)
#: Lowest elastic frequencies compared with the beam model.
BEAM_MODES = 16
#: The Timoshenko basis' error floor (V1, docs/shafts.md).
TIMOSHENKO_FLOOR = 2e-5
#: Floquet exponents: relative limit (same equations; round-off of Hill's eigensolver).
FLOQUET_LIMIT = 1e-9
#: Time response: Exudyn step (s), duration (s).
RESPONSE_STEP = 12.5e-6
RESPONSE_DURATION = 0.01


def exudyn_variant(d: dict, flip_stage1_hands: bool = False,
                   thrust_factor: float = 1.0) -> dict:
    """A copy of description dict ``d`` with stage 1's hands flipped and / or every thrust
    stiffness times ``thrust_factor`` (the negative controls' Exudyn-only changes)."""
    d = {k: ([dict(x) for x in v] if isinstance(v, list) else v) for k, v in d.items()}
    if flip_stage1_hands:
        m = d["meshes"][0]
        flip = {"right": "left", "left": "right"}
        for g in d["gears"]:
            if g["name"] in (m["driver"], m["driven"]):
                g["hand"] = flip[g["hand"]]
    for b in d["bearings"]:
        if b.get("axial_stiffness"):
            b["axial_stiffness"] = float(b["axial_stiffness"]) * thrust_factor
    return d


def _rel(a, b):
    n = min(len(a), len(b))
    return np.abs(np.asarray(a[:n]) / np.asarray(b[:n]) - 1)


def modal_frequency_check(gb_amm, gb_exudyn) -> Check:
    """Exudyn modal vs AMM natural frequencies (default basis), round-off limit."""
    amm = build_amm(gb_amm)
    fa = amm.natural_frequencies().frequencies_hz
    fe = exudyn_natural_frequencies(gb_exudyn, model="modal")["frequencies_hz"]
    n = min(30, fa.size, fe.size)
    err = _rel(fe, fa)[:n]
    lam = scipy.linalg.eigvalsh(amm.K_mean, amm.M)
    f_max = float(np.sqrt(lam.max()) / (2 * np.pi))
    roundoff = np.maximum(1e-10, 100 * np.finfo(float).eps * (f_max / fa[:n]) ** 2)
    return check_max(
        "exudyn_modal_vs_amm_frequencies", err / roundoff, 1.0,
        f"relative difference of the lowest {n} natural frequencies, Exudyn modal vs AMM "
        "(helical meshes, axial DOFs; same basis) over max(1e-10, 100 eps (f_max/f_i)^2)",
        {"max_rel_difference": float(err.max()), "n_dof_amm": int(amm.n),
         "n_compared": int(n)})


def beam_frequencies(gb, elements: int, factor: float = AXIAL_FACTOR) -> np.ndarray:
    """Elastic natural frequencies (Hz, ascending) of the Exudyn beam model with the beams'
    ``EA`` times ``factor`` (mean mesh stiffness, free drive train)."""
    SC, mbs = new_system()
    h = build_exudyn_gearbox(mbs, gb, shafts="beam", elements_per_shaft=elements,
                             mesh_function="linear", drive="torque", sensors=False,
                             graphics=False)
    if factor != 1.0:
        axial_stiffen_beams(h, factor)
    mbs.Assemble()
    cons = h.constrained_coordinates()
    f, _ = mbs.ComputeODE2Eigenvalues(constrainedCoordinates=cons, convert2Frequencies=True,
                                      ignoreAlgebraicEquations=bool(cons))
    f = np.sort(np.asarray(f))
    return f[f > 0.5]


def _axial_residual(gb, factor: float) -> float:
    """``max_s k_a L_s / (2 factor E A_s)``: the relative frequency change the beams' finite
    axial stiffness (factor x EA over the whole shaft length) leaves on an axial mode."""
    out = 0.0
    for b in gb.bearings:
        if b.axial_stiffness:
            s = next(s for s in gb.shafts if s.name == b.shaft)
            out = max(out, b.axial_stiffness * s.length / (2 * factor * s.youngs_modulus
                                                             * s.area))
    return out


def beam_frequency_check(gb_amm, gb_exudyn, factor: float = AXIAL_FACTOR,
                         built_factor: float | None = None) -> tuple[Check, dict]:
    """The AMM (Timoshenko, distributed torsion) vs the extrapolated Exudyn beam model, within
    the beam's refinement change and the AMM basis' convergence (module docstring).

    Parameters
    ----------
    gb_amm, gb_exudyn : Gearbox
        The AMM's and the Exudyn model's descriptions.
    factor : float
        The beams' ``EA`` factor of the check (its axial residual in the limit).
    built_factor : float, optional
        The factor the beams are built with (default ``factor``; another one is a negative
        control: 1 leaves the beams' axial flexibility in).

    Returns
    -------
    (Check, dict)
        ``{"f_amm", "f_beam", "limit"}`` (BEAM_MODES,) Hz, Hz, relative.
    """
    n = BEAM_MODES
    built = factor if built_factor is None else built_factor
    fb = {ne: beam_frequencies(gb_exudyn, ne, built)[:n] for ne in BEAM_ELEMENTS}
    e1, e2, e3 = (fb[ne] for ne in BEAM_ELEMENTS)
    coarse, f_beam = e2 + (e2 - e1) / 3, e3 + (e3 - e2) / 3
    beam_err = np.abs(f_beam / coarse - 1)
    f = {m: build_amm(gb_amm, m, shaft_theory="timoshenko", torsion="distributed")
         .natural_frequencies().frequencies_hz[:n] for m in (3, 6)}
    basis_err = _rel(f[3], f[6])
    residual = _axial_residual(gb_amm, factor)
    limit = beam_err + basis_err + TIMOSHENKO_FLOOR + residual
    err = _rel(f[3], f_beam)
    check = check_max(
        "amm_vs_exudyn_beam_frequencies", err / limit, 1.0,
        f"relative difference of the lowest {n} over its limit: AMM (Timoshenko, distributed "
        f"torsion, 3 modes/plane) vs the Exudyn beam model (EA x {factor:g}) h^2-extrapolated "
        f"from {BEAM_ELEMENTS[1]}/{BEAM_ELEMENTS[2]} elements/shaft; limit the extrapolation's "
        f"change from {BEAM_ELEMENTS[0]}/{BEAM_ELEMENTS[1]} + |f(3) - f(6)| / f + "
        f"{TIMOSHENKO_FLOOR:g} + the axial residual {residual:.2g}",
        {"max_rel_difference": float(err.max()), "rel_difference": err.tolist(),
         "limit_per_mode": limit.tolist(), "beam_extrapolation_change": beam_err.tolist(),
         "basis_error": basis_err.tolist(), "axial_residual": residual,
         "elements_per_shaft": list(BEAM_ELEMENTS)})
    return check, {"f_amm": f[3], "f_beam": f_beam, "limit": limit}


def _matched_exponents(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|b_j - a_j| / |a_j| with each exponent of ``a`` matched to the nearest unused of
    ``b`` (inf when the counts differ)."""
    if a.size != b.size:
        return np.array([np.inf])
    left = list(range(b.size))
    out = []
    for x in a:
        j = min(left, key=lambda k: abs(b[k] - x))
        left.remove(j)
        out.append(abs(b[j] - x) / abs(x))
    return np.array(out)


def floquet_check(gb_amm, gb_exudyn, harmonics: int = 9, n_samples: int = 32) -> Check:
    """Hill Floquet exponents of the sampled Exudyn modal system vs the AMM's (3 modes per
    plane, ``modes`` basis, motor speed prescribed), same truncation."""
    amm = build_amm(gb_amm, 3, "modes", fix_motor=True)
    system = exudyn_periodic_system(gb_exudyn, "modal", n_samples=n_samples,
                                    modes_per_plane=3, basis="modes")
    ra = hill(amm.to_periodic_system(), harmonics=harmonics)
    re = hill(system, harmonics=harmonics)
    ok = bool(ra.success and re.success)
    err = (_matched_exponents(np.asarray(ra.exponents), np.asarray(re.exponents)) if ok
           else np.array([np.inf]))
    return check_max(
        "exudyn_floquet_exponents", err, FLOQUET_LIMIT,
        f"Hill (H={harmonics}) basis exponents of the Exudyn modal system sampled at "
        f"{n_samples} phases vs the AMM's, |lambda_e - lambda_a| / |lambda_a| (same "
        "equations; both bases identified)",
        {"max_rel_difference": float(err.max()), "n_exponents": int(np.size(ra.exponents)),
         "amm_message": ra.message, "exudyn_message": re.message})


def _axial_signal(ex, shaft: str) -> np.ndarray:
    """The axial displacement (m) of ``shaft``'s axial node from the stored sensors of a
    :func:`simulate_exudyn` run (``return_handle``)."""
    h = ex["handle"]
    node = h.dofs[f"{shaft}.x"][0]
    return np.asarray(h.mbs.GetSensorStoredData(h.sensors[f"q.{node}"]))[:, 1]


def response_check(gb_amm, gb_exudyn, duration: float = RESPONSE_DURATION,
                   step: float = RESPONSE_STEP) -> tuple[Check, np.ndarray, dict]:
    """Time response of the Exudyn modal model (h, h/2) vs the AMM (module docstring).

    Returns
    -------
    (Check, t, pairs)
        ``t`` (n,) s; ``pairs`` {signal label: (exudyn h, AMM, exudyn h/2)} each (n,).
    """
    shaft = gb_amm.gear(gb_amm.meshes[0].driver).shaft
    runs = [simulate_exudyn(gb_exudyn, model="modal", duration=duration, modes_per_plane=3,
                            basis="modes", step=hh, mesh_function="python",
                            return_handle=True) for hh in (step, step / 2)]
    amm = build_amm(gb_amm, 3, "modes", fix_motor=True)
    sa = simulate(amm, duration, dt_out=float(runs[0]["t"][1] - runs[0]["t"][0]), rtol=1e-9)
    n = min(len(runs[0]["t"]), len(runs[1]["t"]), len(sa.t))
    m1 = gb_amm.meshes[0].name
    pairs = {
        f"{m1} mesh deflection (m)": (runs[0]["mesh_deflection"][m1][:n], sa.u_mesh[:n, 0],
                                      runs[1]["mesh_deflection"][m1][:n]),
        f"{shaft} axial displacement (m)": (_axial_signal(runs[0], shaft)[:n],
                                            sa.x[:n, amm.index(f"{shaft}.x")],
                                            _axial_signal(runs[1], shaft)[:n]),
    }
    half = slice(n // 2, n)
    vals, ratios = {}, []
    for name, (a, b, a2) in pairs.items():
        scale = math.sqrt(float(np.mean(b[half] ** 2)))  # the signal's RMS (axial: static)
        e = math.sqrt(float(np.mean((a[half] - b[half]) ** 2))) / scale
        est = 4.0 / 3.0 * math.sqrt(float(np.mean((a[half] - a2[half]) ** 2))) / scale
        vals[name] = {"difference": e, "step_error_estimate": est}
        ratios.append(e / (2 * est) if est > 0 else math.inf)
    check = check_max(
        "exudyn_time_response", ratios, 1.0,
        "RMS difference over the second half / RMS of the AMM signal, divided by twice the "
        f"Richardson estimate of Exudyn's step error (h = {step * 1e6:g} us vs h/2)",
        {**vals, "duration_s": duration, "step_s": step})
    return check, sa.t[:n], pairs


def response_figure(out, t, pairs) -> str:
    """``v9_time_response.png``: each signal over the compared second half of the record
    (AMM and Exudyn) and, below it, the difference Exudyn - AMM with Exudyn's step-error
    estimate ``4/3 (x_h - x_(h/2))``.  ``pairs`` as :func:`response_check` returns it."""
    plt = pyplot()
    t = np.asarray(t)
    window = slice(t.size // 2, t.size)
    tw = t[window] * 1e3
    fig, axes = plt.subplots(2 * len(pairs), 1, figsize=(8.5, 2.2 * 2 * len(pairs)),
                             sharex=True, layout="constrained",
                             gridspec_kw={"height_ratios": [3, 2] * len(pairs)})
    for i, (name, (a, b, a2)) in enumerate(pairs.items()):
        ax, ad = axes[2 * i], axes[2 * i + 1]
        ax.plot(tw, b[window], "k-", lw=1.6, label="AMM (scipy odeint, rtol 1e-9)")
        ax.plot(tw, a[window], "C1--", lw=1.0, label="Exudyn modal (generalized-alpha, h)")
        ax.set_ylabel(name, fontsize=8)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2), useOffset=False)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        ad.plot(tw, 4.0 / 3.0 * (a - a2)[window], "-", color="C0", lw=3.0, alpha=0.35,
                label="Exudyn step-error estimate\n4/3 (x_h - x_h/2)")
        ad.plot(tw, (a - b)[window], "C3-", lw=0.9, label="Exudyn - AMM")
        ad.axhline(0.0, color="0.6", lw=0.5)
        unit = name[name.rfind("("):] if "(" in name else ""
        ad.set_ylabel(f"difference {unit}", fontsize=8)
        ad.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
        ad.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    axes[-1].set_xlabel("time (ms)")
    axes[-1].set_xlim(tw[0], tw[-1])
    fig.suptitle("Helical testbed, static start at the operating speed: the compared second "
                 f"half of a {t[-1] * 1e3:.0f} ms record (h = {RESPONSE_STEP * 1e6:g} us)",
                 fontsize=9)
    return save(fig, Path(out) / "v9_time_response.png")
