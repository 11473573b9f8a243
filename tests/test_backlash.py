"""Backlash dead zone (Eqs. 10-11) and mesh force (Eq. 12): piecewise values, continuity,
symmetry, limits."""

from __future__ import annotations

import numpy as np
import pytest

from models.gears.backlash import backlash_displacement, backlash_velocity, mesh_force

UC = 50e-6  # half backlash (m)


@pytest.mark.parametrize("lam", [0.0, 0.2, 0.7])
def test_displacement_piecewise_values(lam):
    # u > u_c: u - (1 - lam) u_c ; |u| <= u_c: lam u ; u < -u_c: u + (1 - lam) u_c
    assert backlash_displacement(120e-6, UC, lam) == pytest.approx(120e-6 - (1 - lam) * UC)
    assert backlash_displacement(-120e-6, UC, lam) == pytest.approx(-120e-6 + (1 - lam) * UC)
    assert backlash_displacement(20e-6, UC, lam) == pytest.approx(lam * 20e-6)
    assert backlash_displacement(-35e-6, UC, lam) == pytest.approx(-lam * 35e-6)
    assert backlash_displacement(0.0, UC, lam) == 0.0


@pytest.mark.parametrize("lam", [0.0, 0.3, 1.0])
def test_displacement_continuous_and_slopes(lam):
    h = 1e-12
    for uc in (UC, -UC):
        lo, hi = backlash_displacement(uc - h, UC, lam), backlash_displacement(uc + h, UC, lam)
        assert abs(hi - lo) < 3 * h
        assert backlash_displacement(uc, UC, lam) == pytest.approx(lam * uc, abs=1e-18)
    # slope 1 in contact, lam inside the dead zone
    u = np.array([-3e-4, -2e-4, 2e-4, 3e-4])
    f = backlash_displacement(u, UC, lam)
    assert (f[1] - f[0]) / 1e-4 == pytest.approx(1.0)
    assert (f[3] - f[2]) / 1e-4 == pytest.approx(1.0)
    u = np.array([-2e-5, 3e-5])
    f = backlash_displacement(u, UC, lam)
    assert (f[1] - f[0]) / 5e-5 == pytest.approx(lam, abs=1e-12)


@pytest.mark.parametrize("lam", [0.0, 0.4])
def test_odd_symmetry(lam):
    u = np.linspace(-3 * UC, 3 * UC, 601)
    du = np.linspace(-1, 1, 601)
    assert np.allclose(backlash_displacement(-u, UC, lam), -backlash_displacement(u, UC, lam),
                       atol=1e-20)
    assert np.allclose(backlash_velocity(-u, -du, UC, lam), -backlash_velocity(u, du, UC, lam))


def test_velocity_piecewise():
    for lam in (0.0, 0.25):
        assert backlash_velocity(2 * UC, 0.3, UC, lam) == pytest.approx(0.3)
        assert backlash_velocity(-2 * UC, 0.3, UC, lam) == pytest.approx(0.3)
        assert backlash_velocity(0.5 * UC, 0.3, UC, lam) == pytest.approx(lam * 0.3)


def test_lambda_one_and_zero_backlash_are_linear():
    u = np.linspace(-4 * UC, 4 * UC, 101)
    du = np.linspace(2.0, -1.0, 101)
    assert np.allclose(backlash_displacement(u, UC, 1.0), u, rtol=0, atol=1e-20)
    assert np.allclose(backlash_velocity(u, du, UC, 1.0), du)
    assert np.allclose(backlash_displacement(u, 0.0, 0.0), u, rtol=0, atol=1e-20)
    assert np.allclose(mesh_force(u, du, 4e8, 1e3, 0.0, 0.0), 4e8 * u + 1e3 * du)


def test_mesh_force_eq12():
    k, c = 4e8, 900.0
    # in contact: k (u - u_c) + c du ; in the dead zone with lam = 0: no force
    assert mesh_force(80e-6, 0.01, k, c, UC, 0.0) == pytest.approx(k * 30e-6 + c * 0.01)
    assert mesh_force(10e-6, 0.01, k, c, UC, 0.0) == 0.0
    assert mesh_force(-80e-6, -0.01, k, c, UC, 0.0) == pytest.approx(-k * 30e-6 - c * 0.01)
    # arrays broadcast (time series)
    f = mesh_force(np.full(5, 80e-6), np.zeros(5), k, c, UC, 0.0)
    assert f.shape == (5,)
