"""Honest flags of the Floquet routes and the fast Hill solver.

* Hill's ``stable`` comes from all Hill eigenvalues: an unstable exponent the basis selection
  misses still makes the gearbox unstable, and an incomplete or unresolved basis is a failure
  (``success`` False, ``stability_determined`` False), not a smaller answer.  Reference: the
  exact monodromy (independent route: time integration of the fundamental matrix).
* Rigid-body detection in physical terms: a 1e-3 N m/rad coupling next to 1e14 N/m bearings
  is an elastic mode (0.1 Hz), not a rigid-body one.
* The structured (Woodbury / Rayleigh-quotient) Hill solver against the dense eigen-solve of
  the same matrix, and the vectorized assembly against a plain loop (same equations: 1e-12).
"""

import re

import numpy as np
import pytest
import scipy.sparse as sp

from floquet import PeriodicSystem, hill, hill_operator, match_exponents, monodromy
from floquet.hill import _state_blocks
from floquet.rigid import split_rigid_body
from models import load_gearbox
from models.testbed import testbed_toml
from validation.amm.model import build_amm


def _gearbox(tmp_path, subs):
    text = testbed_toml()
    for pat, rep in subs:
        text, n = re.subn(pat, rep, text, flags=re.M)
        assert n, pat
    p = tmp_path / "g.toml"
    p.write_text(text)
    return load_gearbox(str(p))


UNSTABLE = [  # zero damping, 2600 rpm, 90 % stiffness variation
    (r"^(damping_[yz]|torsional_damping|coupling_damping|damping_ratio) = .*", r"\1 = 0.0"),
    (r"^speed_rpm = .*", "speed_rpm = 2600.0"),
    (r"variation = 0\.15", "variation = 0.9"),
]


@pytest.fixture(scope="module")
def unstable_system(tmp_path_factory):
    gb = _gearbox(tmp_path_factory.mktemp("u"), UNSTABLE)
    return build_amm(gb, modes_per_plane=3, basis="modes").to_periodic_system()


def test_issue15_hill_does_not_call_an_unstable_gearbox_stable(unstable_system):
    s = unstable_system
    mo = monodromy(s)  # the reference: multiplier 2.5 (growth ~255 1/s)
    assert mo.success and not mo.stable and mo.max_growth_rate > 100
    # low truncation: the basis is unresolved, nothing is shown -> not stable, undetermined
    low = hill(s, harmonics=8)
    assert not low.success and not low.stable and not low.stability_determined
    assert "stability not determined" in low.message
    # higher truncation: a resolved growing eigenvalue outside every basis family is found
    mid = hill(s, harmonics=20, method="sparse")
    assert not mid.stable and mid.stability_determined and not mid.success
    assert mid.max_growth_rate > 1.0
    assert np.any(mid.eigenvalues.real > 1.0) and mid.basis_growth_rate < 1.0
    assert "misses an exponent" in mid.message


def test_stable_gearbox_stays_stable_and_successful(tmp_path):
    """Negative control of the above: the damped testbed at its speed is stable and found so."""
    gb = _gearbox(tmp_path, [(r"^speed_rpm = .*", "speed_rpm = 1710.0")])
    s = build_amm(gb, modes_per_plane=3, basis="modes").to_periodic_system()
    res = hill(s, harmonics="auto")
    assert res.success and res.stable and res.stability_determined, res.message
    mo = monodromy(s)
    ia, ib = match_exponents(res.multipliers, mo.multipliers)
    assert np.abs(res.multipliers[ia] - mo.multipliers[ib]).max() < 1e-7
    assert mo.stable


def test_fixed_truncation_edge_energy_fails():
    """Mathieu-like system at H = 2: the eigenvectors reach the truncation harmonics."""
    s = PeriodicSystem.from_harmonics([[1.0]], [[0.01]], {0: [[9.0]], 1: [[2.0]]}, 2 * np.pi)
    bad = hill(s, harmonics=2)
    assert bad.edge_energy > 1e-3 and not bad.success and not bad.stable
    assert "increase harmonics" in bad.message
    good = hill(s, harmonics=30)
    assert good.edge_energy < 1e-12 and good.success and good.stable


def test_rigid_body_detection_in_physical_terms(tmp_path):
    """Coupling 1e-3 N m/rad, bearings 1e14 N/m: one rigid rotation, the couplings elastic."""
    gb = _gearbox(tmp_path, [(r"^coupling_stiffness = .*", "coupling_stiffness = 1.0e-3"),
                             (r"^stiffness_([yz]) = .*", r"stiffness_\1 = 1.0e14")])
    free = build_amm(gb, modes_per_plane=3, basis="modes").to_periodic_system()
    split = split_rigid_body(free)
    assert split.count == 1
    # the rigid vector is annihilated row by row by every coefficient (exact null vector, to
    # the structural tolerance 1e-8 of split_rigid_body; measured 6e-10)
    r = split.R[:, 0]
    for K in free.K_harmonics.values():
        assert np.all(np.abs(K @ r) <= 1e-8 * (np.abs(K) @ np.abs(r)))
    # the coupling modes (~0.1 Hz) stay in the elastic system; the mass-normalized
    # candidate step alone (struct_tol = inf) would have deflated them: negative control
    assert split_rigid_body(free, struct_tol=np.inf).count > 1
    fixed = build_amm(gb, modes_per_plane=3, basis="modes", fix_motor=True).to_periodic_system()
    assert split_rigid_body(fixed).count == 0


def _loop_assembly(system, H):
    """Plain double loop over harmonic blocks (the former implementation)."""
    blocks, _ = _state_blocks(system, H)
    m, nb = 2 * system.n, 2 * H + 1
    A = np.zeros((nb * m, nb * m), complex)
    for d, Ad in blocks.items():
        for j in range(nb):
            k = j - d
            if 0 <= k < nb:
                A[j * m:(j + 1) * m, k * m:(k + 1) * m] = Ad
    return A


@pytest.fixture(scope="module")
def meshlike():
    """Five DOF, two rank-one "meshes" on harmonics 3 and 5 (low-rank variation)."""
    rng = np.random.default_rng(7)
    n = 5
    X = rng.standard_normal((n, n))
    M = np.diag(rng.uniform(0.5, 2.0, n))
    K0 = 400.0 * (X @ X.T / n + np.eye(n))
    C = 0.001 * K0 + 0.05 * M
    g1, g2 = rng.standard_normal(n), rng.standard_normal(n)
    K3 = 30.0 * np.outer(g1, g1) * (0.5 - 0.3j)
    K5 = 20.0 * np.outer(g2, g2) * (0.2 + 0.4j)
    Kh = {0: K0, 3: K3, -3: K3.conj(), 5: K5, -5: K5.conj()}
    return PeriodicSystem.from_harmonics(M, C, Kh, period=2 * np.pi / 3.0)


def test_vectorized_assembly_equals_loop(meshlike):
    op = hill_operator(meshlike, 7)
    assert sp.issparse(op.H0)
    np.testing.assert_array_equal(op.H0.toarray(), _loop_assembly(meshlike, 7))


def test_structured_solver_matches_dense(meshlike):
    op = hill_operator(meshlike, 30)
    assert op.lowrank is not None and op.lowrank.rank == (2, 2)
    dense = hill(meshlike, harmonics=30, method="dense")
    fast = hill(meshlike, harmonics=30, method="sparse")
    assert dense.success and fast.success, (dense.message, fast.message)
    ia, ib = match_exponents(dense.unfolded_exponents, fast.unfolded_exponents)
    scale = np.abs(dense.unfolded_exponents).max()
    assert np.abs(dense.unfolded_exponents[ia] - fast.unfolded_exponents[ib]).max() < 1e-10 * scale
    assert fast.stable == dense.stable
    assert fast.max_growth_rate == pytest.approx(dense.max_growth_rate, abs=1e-10 * scale)
