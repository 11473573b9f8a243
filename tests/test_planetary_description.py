"""Planetary stages in the description: reading, the checks' one-line refusals, kinematics
in ``info`` against hand-computed closed forms (Willis equation), the CLI's refusal."""

from __future__ import annotations

import copy
import subprocess
import sys
import warnings
from fractions import Fraction

import pytest

from models.description import DescriptionError, DescriptionWarning, gearbox_from_dict
from models.description.loading import loads_gearbox
from models.description.writing import dumps_gearbox
from models.gears.planetary_kinematics import stage_kinematics, train_speed_ratios
from validation.cli.info import info_data


def _shaft(name):
    return {"name": name, "length": 1.0, "diameter": 0.04}


def _bearings(name):
    return [{"shaft": name, "position": p, "stiffness_y": 1e9, "stiffness_z": 1e9}
            for p in (0.1, 0.9)]


def grc_dict():
    """GRC 750 kW tooth counts: ring 99, planet 39, sun 21 (3 planets), then 82/23, 88/22."""
    shafts = ["input", "ls", "ims", "hss"]
    return {
        "name": "grc-teeth",
        "operating": {"speed_rpm": 1800 * 161 / 13120},
        "motor": {"inertia": 1000.0, "shaft": "input"},
        "load": {"inertia": 10.0, "shaft": "hss", "position": 0.5},
        "shafts": [_shaft(s) for s in shafts],
        "bearings": [b for s in shafts for b in _bearings(s)],
        "gears": [
            {"name": "g82", "shaft": "ls", "position": 0.5, "teeth": 82, "face_width": 0.2,
             "module": 0.008, "pressure_angle_deg": 20},
            {"name": "p23", "shaft": "ims", "position": 0.5, "teeth": 23, "face_width": 0.2,
             "module": 0.008, "pressure_angle_deg": 20},
            {"name": "g88", "shaft": "ims", "position": 0.3, "teeth": 88, "face_width": 0.15,
             "module": 0.005, "pressure_angle_deg": 20},
            {"name": "p22", "shaft": "hss", "position": 0.3, "teeth": 22, "face_width": 0.15,
             "module": 0.005, "pressure_angle_deg": 20},
        ],
        "meshes": [{"name": "stage2", "driver": "g82", "driven": "p23"},
                   {"name": "stage3", "driver": "g88", "driven": "p22"}],
        "planetary": [{
            "name": "stage1", "held": "ring", "module": 0.01, "face_width": 0.23,
            "sun": {"teeth": 21, "shaft": "ls", "position": 0.8},
            "ring": {"teeth": 99},
            "carrier": {"shaft": "input", "position": 0.5},
            "planet": {"teeth": 39, "count": 3},
        }],
    }


def textbook_dict():
    """Sun input on the motor shaft, ring held, carrier output: Z_s 20, Z_p 30, Z_r 80."""
    return {
        "name": "textbook",
        "operating": {"speed_rpm": 1500.0},
        "motor": {"inertia": 1.0, "shaft": "in"},
        "load": {"inertia": 1.0, "shaft": "out", "position": 0.5},
        "shafts": [_shaft("in"), _shaft("out")],
        "bearings": _bearings("in") + _bearings("out"),
        "planetary": [{
            "name": "ps", "held": "ring", "module": 0.003, "face_width": 0.03,
            "sun": {"teeth": 20, "shaft": "in", "position": 0.5},
            "ring": {"teeth": 80},
            "carrier": {"shaft": "out", "position": 0.2},
            "planet": {"teeth": 30, "count": 4},
        }],
    }


def test_grc_kinematics_closed_forms():
    """Willis: f_s / f_c = 1 + Z_r / Z_s = 40/7; overall ratio 40/7 * 82/23 * 88/22 =
    13120/161 = 81.491; mesh Z_r f_c = 99 f_c; planet relative spin -Z_r/Z_p f_c;
    fundamental f_c / 161 (gcd of 99, 3280/7, 288640/161 and 1)."""
    gb = gearbox_from_dict(grc_dict())
    ratio, (kin,) = train_speed_ratios(gb)
    assert kin.sun == Fraction(40, 7) and kin.ring == 0 and kin.carrier == 1
    assert abs(ratio["hss"]) == Fraction(13120, 161)
    assert round(float(abs(ratio["hss"])), 3) == 81.491
    assert kin.mesh == 99 and kin.planet_relative == Fraction(-99, 39)
    assert kin.planet_pass == 3 and kin.ring_fault == 3  # N f_c for a held ring
    assert kin.sun_fault == 3 * (Fraction(40, 7) - 1)  # N (f_s - f_c)
    assert kin.planet_fault_both == 2 * Fraction(99, 39)
    d = info_data(gb)
    fc = d["planetary"][0]["speeds_hz"]["carrier"]
    assert d["fundamental_of_motor"] == "1/161"
    assert d["fundamental_hz"] == pytest.approx(fc / 161, rel=1e-12)
    assert d["period_s"] == pytest.approx(161 / fc, rel=1e-12)
    assert d["shaft_speeds_hz"][3] == pytest.approx(1800 / 60, rel=1e-12)  # generator
    assert d["planetary"][0]["mesh_frequency_hz"] == pytest.approx(99 * fc, rel=1e-12)
    # negative control: the ring-planet mesh taken as external (sign of Z_r flipped in
    # Willis) gives another ratio, which the check above would refuse
    wrong = 1 + Fraction(-99, 21)
    assert abs(wrong * Fraction(82, 23) * 4) != Fraction(13120, 161)


def test_textbook_willis_example():
    """Ring held, sun input: f_c = f_s Z_s / (Z_s + Z_r) = f_s / 5; planet absolute spin
    f_c - (Z_s/Z_p)(f_s - f_c) = -f_s / 3 (hand-computed)."""
    gb = gearbox_from_dict(textbook_dict())
    ratio, (kin,) = train_speed_ratios(gb)
    assert ratio["out"] == Fraction(1, 5) and kin.planet == Fraction(-1, 3)
    assert kin.input_member == "sun"
    info = info_data(gb)["planetary"][0]
    # Z_s / N = 5 and Z_r / N = 20: all four planets mesh in phase (Parker 2000: in-phase)
    assert info["sun_planet_phases"] == [0.0] * 4 == info["ring_planet_phases"]
    assert info["mesh_frequency_hz"] == pytest.approx(20 * (25 - 5), rel=1e-12)
    # star: carrier held, sun input: the ring turns at -Z_s/Z_r = -1/4
    star = stage_kinematics(gb.planetary[0], {"sun": Fraction(1), "carrier": Fraction(0)})
    assert star.ring == Fraction(-1, 4) and star.mesh == 20


def _refused(mutate, path_start):
    d = copy.deepcopy(textbook_dict())
    mutate(d)
    with pytest.raises(DescriptionError) as exc:
        gearbox_from_dict(d)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(path_start), msg
    return msg


def _set(*keys, value):
    def f(d):
        node = d["planetary"][0]
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return f


@pytest.mark.parametrize("mutate, path", [
    (_set("ring", "teeth", value=81), "planetary[0].ring.teeth = 81"),
    (_set("planet", "count", value=1), "planetary[0].planet.count = 1"),
    (_set("planet", "count", value=5), "planetary[0].planet.count = 5"),  # overlap
    (_set("planet", "positions_deg", value=[0, 90, 180, 360]),
     "planetary[0].planet.positions_deg[3] = 360"),
    (_set("planet", "positions_deg", value=[0, 90, 90, 270]),
     "planetary[0].planet.positions_deg[2] = 90"),
    (_set("planet", "positions_deg", value=[0, 91, 180, 270]),
     "planetary[0].planet.positions_deg[1] = 91"),  # does not assemble
    (lambda d: (_set("held", value="carrier")(d), _set("carrier", "shaft", value="in")(d)),
     "planetary[0].held = 'carrier'"),  # the held carrier on the motor shaft
    (_set("sun", "shaft", value="out"), "planetary[0].name = 'ps'"),  # no path to motor
])
def test_bad_input_one_line(mutate, path):
    _refused(mutate, path)


def test_equal_spacing_that_does_not_assemble_warns_with_the_angles():
    d = textbook_dict()
    d["planetary"][0]["planet"]["count"] = 3  # (20 + 80) / 3 is not an integer
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        gb = gearbox_from_dict(d)
    msgs = [str(x.message) for x in w if issubclass(x.category, DescriptionWarning)]
    assert any("planetary[0].planet.count = 3" in m and "3.6 deg" in m for m in msgs), msgs
    pos = gb.planetary[0].positions_deg()
    assert all(abs(p / 3.6 - round(p / 3.6)) < 1e-9 for p in pos)  # achievable angles
    assert pos == pytest.approx((0.0, 118.8, 241.2))


def test_config_round_trip():
    gb = gearbox_from_dict(grc_dict())
    assert loads_gearbox(dumps_gearbox(gb)) == gb


def test_cli_refuses_other_analyses(tmp_path):
    path = tmp_path / "grc.toml"
    path.write_text(dumps_gearbox(gearbox_from_dict(grc_dict())))
    run = [sys.executable, "-m", "validation.cli"]
    ok = subprocess.run(run + ["info", "--config", str(path)], capture_output=True, text=True)
    assert ok.returncode == 0 and "planet-pass" in ok.stdout and "1/161" in ok.stdout
    bad = subprocess.run(run + ["modes", "--config", str(path)], capture_output=True,
                         text=True)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.strip().count("\n") == 0
    # modes takes a planetary stage joined to parallel stages (models.core.planetary_chain):
    # this description gives no member masses, refused naming the first missing one
    assert "planetary[0].carrier.mass: None; expected a value (kg or kg m^2)" in bad.stderr


def test_two_planetary_stages_and_a_star():
    """A chain of stages: planetary (carrier in, sun out) then star (sun in, ring out).
    Closed forms: f_s1 = (1 + Z_r/Z_s) f_c = 5 f_in; star ring = -Z_s/Z_r f_s = -5/4 f_in."""
    d = textbook_dict()
    d["shafts"].append(_shaft("mid"))
    d["bearings"] += _bearings("mid")
    d["planetary"][0]["carrier"]["shaft"] = "in"
    d["planetary"][0]["sun"]["shaft"] = "mid"
    d["planetary"].append({
        "name": "star", "held": "carrier", "module": 0.003, "face_width": 0.03,
        "sun": {"teeth": 20, "shaft": "mid", "position": 0.8},
        "ring": {"teeth": 80, "shaft": "out", "position": 0.5},
        "carrier": {}, "planet": {"teeth": 30, "count": 4}})
    gb = gearbox_from_dict(d)
    ratio, (k1, k2) = train_speed_ratios(gb)
    assert ratio["mid"] == 5 and ratio["out"] == Fraction(-5, 4)
    assert k1.input_member == "carrier" and k2.input_member == "sun"
    # carrier held: the ring's points pass the 4 fixed planets at N |f_r|
    assert k2.planet_pass == k2.ring_fault == 4 * Fraction(5, 4)
    info = info_data(gb)
    assert info["overall_ratio_exact"] == "5/4"
    assert [s["input_member"] for s in info["planetary"]] == ["carrier", "sun"]


def test_cli_bad_planetary_description_exit_2_nothing_written(tmp_path):
    text = dumps_gearbox(gearbox_from_dict(textbook_dict())).replace(
        "teeth = 80", "teeth = 81")
    src = tmp_path / "bad.toml"
    src.write_text(text)
    out = tmp_path / "out.toml"
    run = [sys.executable, "-m", "validation.cli"]
    for cmd in (["info"], ["config", "--out", str(out)]):
        r = subprocess.run(run + cmd + ["--config", str(src)], capture_output=True,
                           text=True)
        assert r.returncode == 2 and r.stdout == "", r.stderr
        assert r.stderr.strip().count("\n") == 0
        assert "planetary[0].ring.teeth = 81: expected Z_s + 2 Z_p = 80" in r.stderr
    assert not out.exists()


@pytest.mark.parametrize("command", ["modes", "floquet", "simulate", "spectrum", "campbell"])
def test_analyses_refuse_planetary_in_one_line(command, tmp_path, capsys):
    from validation.cli.main import main

    path = tmp_path / "p.toml"
    path.write_text(dumps_gearbox(gearbox_from_dict(textbook_dict())))
    assert main([command, "--config", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    if command in ("modes", "floquet", "spectrum", "simulate", "campbell"):
        # these take a stand-alone stage (the lumped model): this description gives no
        # member masses, refused naming the first missing one
        assert "planetary[0].carrier.mass: None; expected a value (kg or kg m^2)" in err
        return
    assert f"planetary stages: {command} is not built for them in this version (" in err


def _inv(a):
    import math

    return math.tan(a) - a


def test_profile_shifted_stage_with_an_explicit_centre_distance():
    """Z_r = Z_s + 2 Z_p + 1 assembles at one centre distance with shifts from ISO 21771:
    inv a_w = inv a + 2 tan a (x_1 + x_2) / (z_1 + z_2), z_2 < 0 for the internal pair
    (written x_r - x_p over Z_r - Z_p).  Negative control: a ring shift 0.05 off is refused."""
    import math

    m, alpha = 0.003, math.radians(20)
    zs, zp, zr = 20, 30, 81
    a = m * (zs + zp) / 2 + m / 4  # between the two standard distances (25 m and 25.5 m)
    aw_s = math.acos(m * (zs + zp) / 2 * math.cos(alpha) / a)
    aw_r = math.acos(m * (zr - zp) / 2 * math.cos(alpha) / a)
    xp = 0.2
    xs = (_inv(aw_s) - _inv(alpha)) * (zs + zp) / (2 * math.tan(alpha)) - xp
    xr = (_inv(aw_r) - _inv(alpha)) * (zr - zp) / (2 * math.tan(alpha)) + xp
    d = textbook_dict()
    st = d["planetary"][0]
    st["ring"]["teeth"], st["centre_distance"] = zr, a
    st["planet"]["count"] = 3  # (20 + 81) / 3 is not an integer: warned, nearest angles
    st["sun"]["profile_shift"], st["planet"]["profile_shift"] = xs, xp
    st["ring"]["profile_shift"] = xr
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DescriptionWarning)
        gb = gearbox_from_dict(d)
    from models.gears.planetary_phasing import planetary_mesh_geometry

    geo = planetary_mesh_geometry(gb.planetary[0])
    assert geo.centre_distance == a
    assert geo.alpha_sun == pytest.approx(aw_s, rel=1e-12)
    st["ring"]["profile_shift"] = xr + 0.05
    with pytest.raises(DescriptionError, match=r"^planetary\[0\]\.ring\.profile_shift = "):
        gearbox_from_dict(d)
    st["ring"]["profile_shift"] = xr
    st["sun"]["profile_shift"] = xs + 0.05
    with pytest.raises(DescriptionError, match=r"^planetary\[0\]\.centre_distance = "):
        gearbox_from_dict(d)
