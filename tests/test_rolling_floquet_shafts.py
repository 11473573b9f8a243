"""``floquet`` with rolling bearings on several shafts (examples/bearing_6205_all_shafts.toml:
three SKF 6205, three distinct ball-pass frequencies): the quasi-periodic Hill method on the
four base frequencies (f_0, BPFO_input, BPFO_intermediate, BPFO_output)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from floquet.hill import hill, match_exponents
from floquet.quasiperiodic import quasi_hill
from floquet.system import PeriodicSystem
from models import load_gearbox
from validation.amm.rolling_quasi import mesh_periodic_system, rolling_quasi_system

CONFIG = str(Path(__file__).resolve().parents[1] / "examples" / "bearing_6205_all_shafts.toml")


@pytest.fixture(scope="module")
def gb():
    return load_gearbox(CONFIG)


def _rel(a, b, floor):
    ia, ib = match_exponents(a, b)
    return float(np.max(np.abs(a[ia] - b[ib]) / np.maximum(np.abs(b[ib]), floor)))


@pytest.mark.slow
def test_cage_mean_bearings_give_the_periodic_hill_exponents(gb):
    """All three bearings at their cage-mean stiffness: the 4-frequency lattice gives the
    periodic Hill exponents on the mesh period (floquet.hill, converged to 1e-8; limit
    1e-7, the two truncations); control: one bearing (the intermediate) frozen at its cage
    angle 0 instead, another mean stiffness, differs by > 1e-3."""
    lin = rolling_quasi_system(gb, (24, 2, 2, 2), bearing_variation=False)
    qs = lin["system"]
    assert qs.d == 4 and len(lin["frequencies_hz"]) == 3
    q = quasi_hill(qs, (24, 2, 2, 2))
    assert q.success and q.change < 1e-8, q.message
    ps = mesh_periodic_system(qs)
    h = hill(ps, "auto")
    assert h["success"], h["message"]
    floor = float(qs.omega.min())
    assert _rel(q.exponents, np.asarray(h["exponents"]), floor) < 1e-7
    full = rolling_quasi_system(gb, (24, 2, 4, 2))["system"]
    K = dict(ps.K_harmonics)
    K[0] = ps.K_harmonics[0] + sum(v for k, v in full.K_harmonics.items()
                                   if k[0] == 0 and k[2] != 0).real
    frozen = hill(PeriodicSystem.from_harmonics(ps.M, ps.C_harmonics, K, ps.period), "auto")
    assert _rel(q.exponents, np.asarray(frozen["exponents"]), floor) > 1e-3
    with pytest.raises(ValueError, match="^system: varies at the element-pass frequency"):
        mesh_periodic_system(full)
    with pytest.raises(ValueError, match=r"^harmonics: expected 4 integers"):
        rolling_quasi_system(gb, (16, 8))
