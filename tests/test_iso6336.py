"""ISO 6336-1 method B mean mesh stiffness vs a hand calculation and plausibility."""

from __future__ import annotations

import math

import pytest

from models import gearbox_from_dict, gearbox_to_dict
from models.gears.derived import mesh_mean_stiffness
from models.gears.geometry import contact_ratio
from models.gears.iso6336 import mesh_stiffness_iso, single_pair_stiffness
from models.testbed import testbed as tb


def _hand(z1, z2, x1, x2, alpha_deg, eps, b_m):
    # ISO 6336-1 eq. (95), constants C1..C9 written out
    q = (0.04723 + 0.15551 / z1 + 0.25791 / z2 + (-0.00635) * x1 + (-0.11654) * x1 / z1
         + (-0.00193) * x2 + (-0.24188) * x2 / z2 + 0.00529 * x1 * x1 + 0.00182 * x2 * x2)
    c_th = 1.0 / q  # N/(mm um)
    c_m, c_r, cos_beta = 0.8, 1.0, 1.0
    h_fp_over_m = 1.25
    c_b = (1.0 + 0.5 * (1.2 - h_fp_over_m)) * (1.0 - 0.02 * (20.0 - alpha_deg))
    c1 = c_th * c_m * c_r * c_b * cos_beta
    c_gamma = c1 * (0.75 * eps + 0.25)  # N/(mm um)
    return c1, c_gamma * (b_m * 1000.0) * 1.0e6  # N/(mm um) -> N/m for b in m


@pytest.mark.parametrize(
    "z1,z2,x1,x2,alpha",
    [(32, 80, 0.0, 0.0, 15.5), (48, 64, 0.0, 0.0, 15.5), (17, 45, 0.3, -0.2, 20.0)],
)
def test_iso_by_hand(z1, z2, x1, x2, alpha):
    eps, b = 1.73, 0.02
    c1, k = _hand(z1, z2, x1, x2, alpha, eps, b)
    assert single_pair_stiffness(z1, z2, x1, x2, alpha) == pytest.approx(c1, rel=1e-12)
    assert mesh_stiffness_iso(z1, z2, b, eps, x1, x2, alpha) == pytest.approx(k, rel=1e-12)


def test_standard_pair_near_iso_default_values():
    # ISO 6336-1 quotes c' ~ 14 and c_gamma ~ 20 N/(mm um) for standard solid spur gears
    c1 = single_pair_stiffness(32, 80, pressure_angle_deg=20.0)
    assert 13.0 < c1 < 15.0
    c_gamma = c1 * (0.75 * 1.7 + 0.25)
    assert 19.0 < c_gamma < 23.0


def test_testbed_mean_stiffness_hand_and_magnitude():
    gb = tb()
    for i, (z1, z2) in enumerate([(32, 80), (48, 64)]):
        eps = contact_ratio(gb, i)
        _, k = _hand(z1, z2, 0.0, 0.0, 15.5, eps, 0.020)
        got = mesh_mean_stiffness(gb, i)
        assert got == pytest.approx(k, rel=1e-12)
        assert 1e8 < got < 1e9  # 20 mm face: a few 1e8 N/m


def test_given_mean_overrides_iso():
    d = gearbox_to_dict(tb())
    d["meshes"][1]["stiffness"]["mean"] = 2.5e8
    assert mesh_mean_stiffness(gearbox_from_dict(d), 1) == 2.5e8


def test_stiffness_scales_with_face_width_and_not_module():
    k20 = mesh_stiffness_iso(32, 80, 0.02, 2.0, pressure_angle_deg=15.5)
    k40 = mesh_stiffness_iso(32, 80, 0.04, 2.0, pressure_angle_deg=15.5)
    assert k40 == pytest.approx(2 * k20, rel=1e-14)
    assert math.isfinite(k20)


def test_low_high_only_set_the_mean_of_rectangular_model():
    # low/high given with another model must not turn the mean into 0 N/m
    d = gearbox_to_dict(tb())
    d["meshes"][0]["stiffness"] = {"model": "constant", "low": 2e8, "high": 3e8}
    k = mesh_mean_stiffness(gearbox_from_dict(d), 0)
    assert 1e8 < k < 1e9
    d["meshes"][0]["stiffness"] = {"model": "rectangular", "low": 2e8, "high": 3e8}
    eps = contact_ratio(gearbox_from_dict(d), 0)
    assert mesh_mean_stiffness(gearbox_from_dict(d), 0) == pytest.approx(
        2e8 + 1e8 * (eps - 2), rel=1e-12)
