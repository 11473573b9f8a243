"""The rigid-body split is robust to the round-off of its own candidate vectors.

The sampled exudyn-beam model (2 elements per shaft, free drive train) has one rigid
rotation.  Its candidate null vector comes from an SVD whose accuracy is ``eps ||S|| / gap``
(gap 3e-7 to the softest elastic mode): the DOFs the rotation leaves at rest carry ~1e-13 of
its largest entry, and a bearing-damping row touching only such DOFs used to be divided by
that round-off.  The verdict then depended on the BLAS kernel (OpenBLAS's Haswell kernel
with a 512 kB L2 setting rejected the rotation; Hill then met an undeflated Jordan pair and
did not converge by H = 60).  Each setting runs in its own process (OpenBLAS reads the
variables when it loads).
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from floquet.rigid import _structural_null, split_rigid_body

_CHILD = r"""
import json
from floquet import hill
from floquet.rigid import split_rigid_body
from models import testbed
from models.exudyn.build import exudyn_periodic_system
s = exudyn_periodic_system(testbed(), model="exudyn-beam", elements_per_shaft=2,
                           fix_motor=False)
full = hill(s, harmonics="auto", tol=1e-10)
print(json.dumps({"rigid": split_rigid_body(s).count, "success": bool(full.success),
                  "rigid_body": int(full.rigid_body), "harmonics": int(full.harmonics),
                  "message": full.message}))
"""

SETTINGS = {
    "default kernel": {},
    "Haswell kernel, L2 512": {"OPENBLAS_CORETYPE": "Haswell", "OPENBLAS_L2_SIZE": "512"},
}


@pytest.mark.exudyn
@pytest.mark.parametrize("setting", list(SETTINGS))
def test_sampled_beam_hill_converges_under_each_blas_kernel(setting):
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    env.update(SETTINGS[setting])
    env["OPENBLAS_NUM_THREADS"] = "1"
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True,
                         text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["rigid"] == 1, got
    assert got["success"] and got["rigid_body"] == 1, got["message"]
    # converged where the default kernel converged before the fix (H = 31), not at the cap
    assert got["harmonics"] < 60, got


def _chain():
    """3 masses: a free rotation-like mode on DOFs 0-1, DOFs 2-3 held by ground springs and
    coupled only by a damper (rows that touch only DOFs the rigid motion leaves at rest)."""
    from floquet import PeriodicSystem

    M = np.diag([1.0, 2.0, 1.0, 1.0])
    K = np.zeros((4, 4))
    K[:2, :2] = 1e4 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    K[2, 2] = K[3, 3] = 1e6
    C = np.zeros((4, 4))
    C[2:, 2:] = 5.0 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    K1 = np.zeros((4, 4), complex)
    K1[:2, :2] = 0.1e4 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return PeriodicSystem.from_harmonics(M, C, {0: K, 1: K1, -1: K1.conj()}, 0.01)


def test_structural_test_floors_candidate_round_off():
    s = _chain()
    mats = [s.K_harmonic(0).real, s.K_harmonic(1).real, s.C_harmonic(0).real]
    refs = [np.abs(mats[0]).sum(axis=1)] * 2 + [np.abs(mats[2]).sum(axis=1)]
    rigid = np.array([[1.0], [1.0], [0.0], [0.0]])
    noisy = rigid + np.array([[0.0], [0.0], [3e-13], [-2e-13]])  # SVD-size round-off
    assert _structural_null(s, noisy, mats, refs, 1e-4).shape[1] == 1
    # without the floor the damper row is divided by its own round-off: rejected
    assert _structural_null(s, noisy, mats, refs, 1e-4, size_floor=0.0).shape[1] == 0
    assert split_rigid_body(s).count == 1


def test_floor_does_not_make_a_soft_spring_rigid():
    """Negative control: a 1e-3 N/m spring between the free pair is elastic, floor or not."""
    s = _chain()
    soft = np.zeros((4, 4))
    soft[2, 2] = soft[0, 0] = 1e-3
    soft[0, 2] = soft[2, 0] = -1e-3
    from floquet import PeriodicSystem

    s2 = PeriodicSystem.from_harmonics(s.M, s.C_harmonic(0).real,
                                       {0: s.K_harmonic(0).real + soft,
                                        1: s.K_harmonic(1), -1: s.K_harmonic(-1)}, 0.01)
    assert split_rigid_body(s2).count == 0
    assert split_rigid_body(s2, struct_tol=np.inf).count == 1  # the candidate step alone
