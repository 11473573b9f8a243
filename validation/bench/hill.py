"""Hill and beam-model Floquet figures of issue 9 for :mod:`validation.bench.run`.

``hill.default_model_s``
    ``gearbox-floquet floquet --method hill`` on the default model (converged in H).
``hill.modes8_s``
    The same with the ``modes`` basis, 8 functions per plane (54 DOF).
``hill.assembly_share``
    Time to assemble the full sparse Hill matrix (:func:`floquet.hill_operator` and its
    ``H0``) over the time of one Hill solve of the default model at its converged truncation
    (the structured solver itself works on the coefficient blocks and skips that assembly).
``floquet.beam_model_s``
    ``gearbox-floquet floquet --model exudyn-beam --elements-per-shaft 8 --method hill``
    (sampling of the Exudyn linearization, modal reduction, converged Hill).

With ``quick`` the same calls at a fixed truncation (H = 10; 4 beam elements per shaft), so
every key is filled in seconds; the figures then are not the converged ones.
"""

from __future__ import annotations

import time

from floquet import hill, hill_operator
from floquet.rigid import split_rigid_body
from models import testbed
from validation.amm.model import build_amm
from validation.analyses import floquet_data

__all__ = ["bench_hill"]


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def bench_hill(quick: bool = False) -> dict:
    """Measure the keys above; returns ``{"figures": {...}, "details": {...}}``."""

    gb = testbed()
    H = 10 if quick else None
    t_def, d_def = _timed(lambda: floquet_data(gb, method="hill", harmonics=H))
    t_m8, d_m8 = _timed(lambda: floquet_data(gb, method="hill", harmonics=H,
                                             modes_per_plane=8, basis="modes"))
    # assembly share at the converged truncation of the default model
    Hc = int(d_def["harmonics"])
    sys_e = split_rigid_body(build_amm(gb).to_periodic_system()).system
    t_asm, _ = _timed(lambda: hill_operator(sys_e, Hc).H0)  # the full sparse matrix
    t_solve, _ = _timed(lambda: hill(sys_e, harmonics=Hc, rigid_body="keep"))
    elements = 4 if quick else 8
    t_beam, d_beam = _timed(lambda: floquet_data(gb, model="exudyn-beam", method="hill",
                                                 harmonics=H, elements_per_shaft=elements))
    figures = {
        "hill.default_model_s": t_def,
        "hill.modes8_s": t_m8,
        "hill.assembly_share": t_asm / t_solve,
        "floquet.beam_model_s": t_beam,
    }
    details = {
        "default": {k: d_def[k] for k in ("harmonics", "hill_size", "n_dof", "success")},
        "modes8": {k: d_m8[k] for k in ("harmonics", "hill_size", "n_dof", "success")},
        "beam": {k: d_beam[k] for k in ("harmonics", "hill_size", "n_dof", "success")},
        "beam_elements_per_shaft": elements,
        "assembly_s": t_asm, "solve_s": t_solve, "solve_harmonics": Hc,
    }
    return {"figures": figures, "details": details}
