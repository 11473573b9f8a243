"""Kinematics, contact ratio and derived mass/torsion quantities vs hand calculations.

Every expected value is computed here from textbook formulas written out explicitly,
never by calling the code under test a second time.
"""

from __future__ import annotations

import math

import pytest

from models import gearbox_from_dict, gearbox_to_dict
from models.gears.derived import gear_mass, mesh_damping, torsion_springs, torsional_inertias
from models.gears.geometry import (
    contact_ratio,
    fundamental_hz,
    mesh_frequencies_hz,
    mesh_geometry,
    rotation_senses,
    shaft_centres,
    shaft_speeds_hz,
)
from models.testbed import testbed as tb


def _variant(**teeth):
    """Testbed copy with other teeth counts, e.g. ``_variant(gear1=20, gear2=60)``."""
    d = gearbox_to_dict(tb())
    for g in d["gears"]:
        if g["name"] in teeth:
            g["teeth"] = teeth[g["name"]]
    return gearbox_from_dict(d)


def _pair(z1, z2, module, alpha_deg, addendum=1.0):
    """Testbed copy whose stage-1 pair is z1/z2 with the given module and pressure angle."""
    d = gearbox_to_dict(tb())
    for g in d["gears"]:
        g["pressure_angle_deg"] = alpha_deg
        g["module"] = module
        if g["name"] == "gear1":
            g["teeth"] = z1
            g["addendum_coefficient"] = addendum
        elif g["name"] == "gear2":
            g["teeth"] = z2
            g["addendum_coefficient"] = addendum
    return gearbox_from_dict(d)


# ------------------------------------------------------------------ testbed kinematics
def test_testbed_kinematics_1710_rpm():
    gb = tb()
    assert gb.operating.speed_rpm == 1710.0
    s = shaft_speeds_hz(gb)
    assert s["input"] == pytest.approx(28.5, rel=1e-12)
    assert s["intermediate"] == pytest.approx(11.4, rel=1e-12)
    assert s["output"] == pytest.approx(8.55, rel=1e-12)
    f = mesh_frequencies_hz(gb)
    assert f["stage1"] == pytest.approx(912.0, rel=1e-12)
    assert f["stage2"] == pytest.approx(547.2, rel=1e-12)
    assert fundamental_hz(gb) == pytest.approx(182.4, rel=1e-12)
    # the meshes are harmonics 5 and 3 of the fundamental
    harm = {g.name: g.harmonic for g in mesh_geometry(gb)}
    assert harm == {"stage1": 5, "stage2": 3}


@pytest.mark.parametrize("rpm", [600.0, 1000.0, 2100.0, 3000.0])
def test_testbed_kinematics_scale_with_speed(rpm):
    gb = tb()
    fm = rpm / 60.0
    s = shaft_speeds_hz(gb, rpm)
    assert s["input"] == pytest.approx(fm, rel=1e-12)
    assert s["intermediate"] == pytest.approx(fm * 32 / 80, rel=1e-12)
    assert s["output"] == pytest.approx(fm * 32 / 80 * 48 / 64, rel=1e-12)
    f = mesh_frequencies_hz(gb, rpm)
    assert f["stage1"] == pytest.approx(32 * fm, rel=1e-12)
    assert f["stage2"] == pytest.approx(48 * fm * 32 / 80, rel=1e-12)
    # gcd(32, 19.2) = 6.4 motor orders
    assert fundamental_hz(gb, rpm) == pytest.approx(6.4 * fm, rel=1e-12)


def test_other_teeth_counts_by_hand():
    # 20/60 then 25/50 at 1200 rpm: motor 20 Hz, shafts 20, 20/3, 10/3 Hz;
    # meshes 400 Hz and 500/3 Hz; orders 20 and 25/3 -> gcd = 5/3 orders = 100/3 Hz.
    gb = _variant(gear1=20, gear2=60, gear3=25, gear4=50)
    s = shaft_speeds_hz(gb, 1200.0)
    assert s["input"] == pytest.approx(20.0, rel=1e-12)
    assert s["intermediate"] == pytest.approx(20.0 / 3, rel=1e-12)
    assert s["output"] == pytest.approx(10.0 / 3, rel=1e-12)
    f = mesh_frequencies_hz(gb, 1200.0)
    assert f["stage1"] == pytest.approx(400.0, rel=1e-12)
    assert f["stage2"] == pytest.approx(500.0 / 3, rel=1e-12)
    assert fundamental_hz(gb, 1200.0) == pytest.approx(100.0 / 3, rel=1e-12)
    assert {g.name: g.harmonic for g in mesh_geometry(gb)} == {"stage1": 12, "stage2": 5}


def test_coprime_teeth_fundamental_is_motor_order_fraction():
    # 17/31 then 19/23: orders 17 and 17*19/31 = 323/31 -> gcd(527/31, 323/31) = 17/31
    gb = _variant(gear1=17, gear2=31, gear3=19, gear4=23)
    fm = 1710.0 / 60
    assert fundamental_hz(gb) == pytest.approx(17 / 31 * fm, rel=1e-12)
    assert {g.name: g.harmonic for g in mesh_geometry(gb)} == {"stage1": 31, "stage2": 19}


def test_rotation_senses_and_centres():
    gb = tb()
    # the motor turns negatively about +x; every external mesh reverses the sense
    assert rotation_senses(gb) == {"input": -1, "intermediate": 1, "output": -1}
    c = shaft_centres(gb)
    # centre distances m (z1 + z2) / 2: 2 mm * 112 / 2 = 112 mm for both stages
    assert math.dist(c["input"], c["intermediate"]) == pytest.approx(0.112, rel=1e-12)
    assert math.dist(c["intermediate"], c["output"]) == pytest.approx(0.112, rel=1e-12)
    # reverted train: the output shaft is coaxial with the input shaft
    assert math.dist(c["input"], c["output"]) == pytest.approx(0.0, abs=1e-15)


# ------------------------------------------------------------------ paper's Eqs. 6-7
# u1 = R1 th1 - R2 th2 - sin(a) y1 + cos(a) z1 + sin(a) y2 - cos(a) z2       (Eq. 6)
# u2 = R3 th3 - R4 th4 + sin(a) y2 + cos(a) z2 - sin(a) y3 - cos(a) z3       (Eq. 7)
# (y_k, z_k: translation of the gear centre of that mesh on shaft k; R: base radii)
_PAPER = {
    "stage1": {"theta.gear1": +1, "theta.gear2": -1, "input.y": -1, "input.z": +1,
               "intermediate.y": +1, "intermediate.z": -1},
    "stage2": {"theta.gear3": +1, "theta.gear4": -1, "intermediate.y": +1,
               "intermediate.z": +1, "output.y": -1, "output.z": -1},
}


def _mesh_coefficients(gb):
    """The 12 coefficients of u1, u2 read off the AMM mesh vectors W (u = W x).

    Torsion: the entry of theta.<gear>.  Translation: the deflection caused by a rigid unit
    translation of the whole shaft in y or z (built from the Ritz basis by least squares
    on a grid of points and checked to be rigid); only one gear of each mesh sits on the
    shaft, so this is the coefficient of that gear centre's translation.
    """
    from gearbox_cases import rigid_translation

    from validation.amm.model import build_amm

    amm = build_amm(gb, modes_per_plane=3, basis="modes")
    out = {}
    for i, name in enumerate(amm.mesh_names):
        co = {}
        for dof in _PAPER[name]:
            if dof.startswith("theta."):
                co[dof] = amm.W[i, amm.index(dof)]
                continue
            shaft, plane = dof.split(".")
            co[dof] = float(amm.W[i] @ rigid_translation(amm, shaft, plane))
        out[name] = co
    return out


def _departures_from_paper(gb):
    """Coefficients whose sign or magnitude differs from Eqs. 6-7 (empty: all 12 agree)."""
    alpha = math.radians(15.5)
    bad = []
    for mesh, co in _mesh_coefficients(gb).items():
        for dof, value in co.items():
            sign = _PAPER[mesh][dof]
            if dof.startswith("theta."):
                mag = gb.gear(dof.split(".")[1]).base_radius_value
            else:
                mag = math.sin(alpha) if dof.endswith(".y") else math.cos(alpha)
            if abs(value - sign * mag) > 1e-12 * max(mag, 1.0):
                bad.append((mesh, dof, value, sign * mag))
    return bad


def test_testbed_reproduces_paper_eqs_6_7_coefficient_by_coefficient():
    assert _departures_from_paper(tb()) == []


@pytest.mark.parametrize(
    "changes",
    [
        # the former inline layout (both centre angles 0, motor positive)
        {"meshes[0].center_angle_deg": 0.0, "motor.rotation": "positive"},
        # the reverted train's mirror image (motor turning the other way)
        {"motor.rotation": "positive"},
        # the inline layout with the negative motor sense
        {"meshes[0].center_angle_deg": 0.0},
    ],
)
def test_other_layouts_depart_from_paper_eqs_6_7(changes):
    from models import with_value

    gb = tb()
    for path, value in changes.items():
        gb = with_value(gb, path, value)
    assert len(_departures_from_paper(gb)) >= 2


def test_line_of_action_is_unit_at_pressure_angle():
    gb = tb()
    alpha = math.radians(15.5)
    for geo in mesh_geometry(gb):
        lvec = geo.line_of_action
        assert math.hypot(*lvec) == pytest.approx(1.0, abs=1e-14)
        # separating component sin(alpha) along the centre line
        assert float(lvec @ geo.centre_direction) == pytest.approx(math.sin(alpha), abs=1e-14)
        assert geo.base_radius_driver == pytest.approx(
            0.002 * gb.gear(geo.driver).teeth / 2 * math.cos(alpha), rel=1e-14
        )


# ------------------------------------------------------------------ contact ratio
def _eps_by_hand(z1, z2, m, alpha_deg, ha=1.0):
    """Transverse contact ratio from the involute roll angles (independent form):
    eps = [z1 (tan a_a1 - tan a) + z2 (tan a_a2 - tan a)] / (2 pi), cos a_a = r_b / r_a."""
    a = math.radians(alpha_deg)
    rb1, rb2 = m * z1 / 2 * math.cos(a), m * z2 / 2 * math.cos(a)
    ra1, ra2 = m * z1 / 2 + ha * m, m * z2 / 2 + ha * m
    aa1, aa2 = math.acos(rb1 / ra1), math.acos(rb2 / ra2)
    return (z1 * (math.tan(aa1) - math.tan(a)) + z2 * (math.tan(aa2) - math.tan(a))) / (
        2 * math.pi
    )


def test_contact_ratio_20deg_z20_z40_textbook():
    gb = _pair(20, 40, 0.001, 20.0)
    eps = contact_ratio(gb, 0)
    # written out: ra1 = 11, rb1 = 10 cos20, ra2 = 21, rb2 = 20 cos20, a = 30 (mm)
    c20, s20 = math.cos(math.radians(20)), math.sin(math.radians(20))
    by_path = (
        math.sqrt(11**2 - (10 * c20) ** 2) + math.sqrt(21**2 - (20 * c20) ** 2) - 30 * s20
    ) / (math.pi * 1.0 * c20)
    assert by_path == pytest.approx(_eps_by_hand(20, 40, 1.0, 20.0), rel=1e-12)
    assert eps == pytest.approx(by_path, rel=1e-12)
    assert eps == pytest.approx(1.6, abs=0.05)  # textbook ~1.6 for a 20/40 pair at 20 deg


@pytest.mark.parametrize("z1,z2,alpha", [(17, 50, 20.0), (30, 30, 25.0), (20, 40, 15.5)])
def test_contact_ratio_other_pairs(z1, z2, alpha):
    gb = _pair(z1, z2, 0.002, alpha)
    assert contact_ratio(gb, 0) == pytest.approx(_eps_by_hand(z1, z2, 2.0, alpha), rel=1e-12)


def test_testbed_15p5deg_pairs_exceed_two():
    gb = tb()
    e1, e2 = contact_ratio(gb, 0), contact_ratio(gb, 1)
    assert e1 == pytest.approx(_eps_by_hand(32, 80, 2.0, 15.5), rel=1e-12)
    assert e2 == pytest.approx(_eps_by_hand(48, 64, 2.0, 15.5), rel=1e-12)
    assert 2.0 < e1 < 2.2 and 2.0 < e2 < 2.2
    # the same pairs at 20 deg stay below 2
    assert _eps_by_hand(32, 80, 2.0, 20.0) < 2.0


def test_contact_ratio_override():
    d = gearbox_to_dict(tb())
    d["meshes"][0]["stiffness"]["contact_ratio"] = 1.37
    assert contact_ratio(gearbox_from_dict(d), 0) == 1.37


# ------------------------------------------------------------------ derived quantities
def test_gear_mass_of_a_disc():
    gb = tb()
    # gear2: 80 teeth, m = 2 mm -> r = 80 mm; bore = intermediate shaft 30 mm; b = 20 mm
    r, ri, b, rho = 0.080, 0.015, 0.020, 7850.0
    m = rho * math.pi * (r**2 - ri**2) * b
    gm = gear_mass(gb, "gear2")
    assert gm.mass == pytest.approx(m, rel=1e-12)
    assert gm.mass == pytest.approx(3.05, abs=0.01)  # a ~3 kg steel disc
    assert gm.polar_inertia == pytest.approx(0.5 * m * (r**2 + ri**2), rel=1e-12)
    assert gm.diametral_inertia == pytest.approx(m * (3 * (r**2 + ri**2) + b**2) / 12,
                                                 rel=1e-12)
    # perpendicular-axis check for a thin disc: J_d -> J_p / 2 as b -> 0
    assert gm.diametral_inertia > gm.polar_inertia / 2


def test_given_gear_mass_is_kept():
    d = gearbox_to_dict(tb())
    d["gears"][0].update(mass=1.5, polar_inertia=2e-3, diametral_inertia=1e-3)
    gm = gear_mass(gearbox_from_dict(d), "gear1")
    assert (gm.mass, gm.polar_inertia, gm.diametral_inertia) == (1.5, 2e-3, 1e-3)


def test_torsion_chain_input_shaft_by_hand():
    gb = tb()
    springs = {(s.a, s.b): s for s in torsion_springs(gb)}
    assert set(springs) == {("motor", "gear1"), ("gear2", "gear3"), ("gear4", "load")}
    # input shaft: d = 25 mm, G = E / (2 (1 + nu)), motor at 0, gear1 at 0.16 m
    G = 2.1e11 / (2 * 1.3)
    J = math.pi * 0.025**4 / 32
    k_shaft = G * J / 0.16
    k_coup = 1500.0
    k = 1.0 / (1.0 / k_coup + 1.0 / k_shaft)
    assert springs["motor", "gear1"].stiffness == pytest.approx(k, rel=1e-12)
    # damping of Kelvin-Voigt elements in series (low frequency): c = k^2 (c1/k1^2 + c2/k2^2)
    c = k**2 * (0.3 / k_coup**2 + 0.1 / k_shaft**2)
    assert springs["motor", "gear1"].damping == pytest.approx(c, rel=1e-12)
    # intermediate shaft between gear2 (0.10) and gear3 (0.20): G J / 0.1, d = 30 mm
    J2 = math.pi * 0.030**4 / 32
    assert springs["gear2", "gear3"].stiffness == pytest.approx(G * J2 / 0.10, rel=1e-12)


def test_torsional_inertias_lump_shaft():
    gb = tb()
    inert = torsional_inertias(gb)
    bare = torsional_inertias(gb, lump_shaft_inertia=False)
    # gear1 is the only gear on the input shaft: it gets the whole shaft's rho J L
    shaft = 7850.0 * math.pi * 0.025**4 / 32 * 0.25
    assert inert["gear1"] - bare["gear1"] == pytest.approx(shaft, rel=1e-12)
    # intermediate shaft is split at the midpoint between its gears (0.15 m)
    per_len = 7850.0 * math.pi * 0.030**4 / 32
    assert inert["gear2"] - bare["gear2"] == pytest.approx(per_len * 0.15, rel=1e-12)
    assert inert["gear3"] - bare["gear3"] == pytest.approx(per_len * 0.15, rel=1e-12)
    assert inert["motor"] == 0.006 and inert["load"] == 0.02


def test_mesh_damping_from_ratio_by_hand():
    gb = tb()
    from models.gears.derived import mesh_mean_stiffness

    a = math.radians(15.5)
    ia, ib = gear_mass(gb, "gear1").polar_inertia, gear_mass(gb, "gear2").polar_inertia
    rb1, rb2 = 0.032 * math.cos(a), 0.080 * math.cos(a)
    me = 1.0 / (rb1**2 / ia + rb2**2 / ib)
    k = mesh_mean_stiffness(gb, 0)
    assert mesh_damping(gb, 0) == pytest.approx(2 * 0.02 * math.sqrt(k * me), rel=1e-12)


def test_gear_smaller_than_its_shaft_has_no_disc_mass():
    """A 20-tooth, 1 mm module pinion (pitch radius 10 mm) on a 25 mm shaft: a disc of the
    pitch diameter would have a negative mass; refused with the field named, unless the
    gear's mass and inertias are given."""
    from models import with_value
    from models.description.gearbox import DescriptionError

    gb = _pair(20, 40, 0.001, 20.0)
    with pytest.raises(DescriptionError, match=r"gears\[0\]\.teeth.*larger than its shaft"):
        gear_mass(gb, "gear1")
    for key, value in (("mass", 0.05), ("polar_inertia", 1e-5), ("diametral_inertia", 5e-6)):
        gb = with_value(gb, f"gears[0].{key}", value)
    assert gear_mass(gb, "gear1").mass == 0.05
