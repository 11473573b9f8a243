"""Gearbox description: TOML round trip, variants, and every kind of invalid field refused
with its field path and value named in a ValueError subclass."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from models import (
    DescriptionError,
    dumps_gearbox,
    gearbox_from_dict,
    gearbox_to_dict,
    load_gearbox,
    loads_gearbox,
    with_value,
)
from models.description.gearbox import SpeedProfile
from models.testbed import testbed as tb
from models.testbed import testbed_toml as tb_toml


def _base():
    return gearbox_to_dict(tb())


def _refused(d, path, value_text):
    with pytest.raises(DescriptionError) as info:
        gearbox_from_dict(d)
    exc = info.value
    assert isinstance(exc, ValueError)
    msg = str(exc)
    assert "\n" not in msg
    assert msg.startswith(f"{path} = "), msg
    assert value_text in msg, msg
    assert "expected" in msg
    assert exc.path == path
    return msg


# ------------------------------------------------------------------ round trips
def test_testbed_loads_and_matches_toml():
    gb = tb()
    assert loads_gearbox(tb_toml()) == gb
    assert [g.teeth for g in gb.gears] == [32, 80, 48, 64]
    assert all(g.pressure_angle_deg == 15.5 for g in gb.gears)


def test_toml_round_trip(tmp_path):
    gb = tb()
    text = dumps_gearbox(gb, header="written by a test\nsecond line")
    assert text.startswith("# written by a test\n# second line")
    assert loads_gearbox(text) == gb
    f = tmp_path / "gb.toml"
    f.write_text(text)
    assert load_gearbox(f) == gb
    assert gearbox_from_dict(gearbox_to_dict(gb)) == gb


def test_toml_round_trip_with_profile_and_other_models():
    d = _base()
    d["operating"]["profile"] = {"times_s": [0.0, 0.5, 2.0], "speeds_rpm": [0.0, 1710.0, 2100.0]}
    d["meshes"][0]["stiffness"] = {"model": "tabulated", "samples": [3e8, 4e8, 3.5e8]}
    d["meshes"][1]["stiffness"] = {"model": "rectangular", "low": 2e8, "high": 3e8}
    d["gears"][0]["mass"] = 0.8
    d["shafts"][0]["torsional_stiffness"] = 2.0e4
    gb = gearbox_from_dict(d)
    back = loads_gearbox(dumps_gearbox(gb))
    assert back == gb
    assert back.operating.profile == SpeedProfile((0.0, 0.5, 2.0), (0.0, 1710.0, 2100.0))
    assert back.meshes[0].stiffness.samples == (3e8, 4e8, 3.5e8)


def test_speed_profile_angle_is_exact_integral():
    prof = SpeedProfile((0.0, 1.0, 3.0), (0.0, 600.0, 1200.0))
    w1, w2 = 600.0 * 2 * np.pi / 60, 1200.0 * 2 * np.pi / 60
    # 0..1 s: linear ramp from 0 -> angle w1 t^2 / 2
    assert prof.angle(0.5) == pytest.approx(0.5 * w1 * 0.25)
    a1 = 0.5 * w1
    # 1..3 s: from w1 to w2
    t = 2.0
    assert prof.angle(t) == pytest.approx(a1 + w1 * 1.0 + 0.5 * (w2 - w1) / 2 * 1.0)
    a3 = a1 + 0.5 * (w1 + w2) * 2.0
    assert prof.angle(3.0) == pytest.approx(a3)
    # constant after the last point
    assert prof.angle(4.5) == pytest.approx(a3 + w2 * 1.5)
    # derivative = speed (numerical)
    ts = np.linspace(0.1, 4.0, 40)
    h = 1e-6
    num = (prof.angle(ts + h) - prof.angle(ts - h)) / (2 * h)
    assert np.allclose(num, prof.speed_rpm(ts) * 2 * np.pi / 60, rtol=1e-6, atol=1e-6)


# ------------------------------------------------------------------ variants
def test_with_value_dotted_paths():
    gb = tb()
    g1 = with_value(gb, "meshes[0].stiffness.variation", 0.3)
    assert g1.meshes[0].stiffness.variation == 0.3
    assert g1.meshes[1] == gb.meshes[1]
    g2 = with_value(gb, "operating.speed_rpm", 2100.0)
    assert g2.operating.speed_rpm == 2100.0
    assert g2 == dataclasses.replace(gb, operating=dataclasses.replace(gb.operating,
                                                                       speed_rpm=2100.0))
    g3 = with_value(gb, "shafts.input.diameter", 0.03)
    assert g3.shaft("input").diameter == 0.03
    g4 = with_value(gb, "meshes.stage2.backlash", 2e-4)
    assert g4.meshes[1].backlash == 2e-4
    g5 = with_value(gb, "bearings[2].stiffness_y", 5e7)
    assert g5.bearings[2].stiffness_y == 5e7
    # an optional field not present in the dumped dict
    g6 = with_value(gb, "meshes[0].stiffness.mean", 4e8)
    assert g6.meshes[0].stiffness.mean == 4e8
    assert gb.meshes[0].stiffness.mean is None  # the original is untouched (frozen)


def test_with_value_checks_value_and_path():
    gb = tb()
    with pytest.raises(DescriptionError, match=r"^meshes\[0\]\.stiffness_ratio = 1\.5"):
        with_value(gb, "meshes[0].stiffness_ratio", 1.5)
    with pytest.raises(DescriptionError, match=r"shafts\.nosuch\.diameter"):
        with_value(gb, "shafts.nosuch.diameter", 0.03)
    with pytest.raises(DescriptionError, match="lenght"):
        with_value(gb, "shafts[0].lenght", 0.3)
    with pytest.raises(DescriptionError, match=r"gears\[9\]"):
        with_value(gb, "gears[9].teeth", 30)


# ------------------------------------------------------------------ invalid fields
def _set(d, path, value):
    d = copy.deepcopy(d)
    node = d
    keys = path
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    return d


@pytest.mark.parametrize(
    "keys,value,path,shown",
    [
        (("shafts", 1, "length"), -0.3, "shafts[1].length", "-0.3"),
        (("shafts", 0, "diameter"), 0.0, "shafts[0].diameter", "0.0"),
        (("gears", 2, "teeth"), 0, "gears[2].teeth", "0"),
        (("gears", 2, "teeth"), 2.5, "gears[2].teeth", "2.5"),
        (("gears", 0, "position"), 0.4, "gears[0].position", "0.4"),
        (("bearings", 3, "position"), 0.31, "bearings[3].position", "0.31"),
        (("bearings", 0, "stiffness_y"), -1e8, "bearings[0].stiffness_y", "-100000000.0"),
        (("meshes", 0, "stiffness_ratio"), 1.5, "meshes[0].stiffness_ratio", "1.5"),
        (("meshes", 1, "backlash"), -1e-5, "meshes[1].backlash", "-1e-05"),
        (("meshes", 0, "stiffness", "model"), "parabolic", "meshes[0].stiffness.model",
         "'parabolic'"),
        (("meshes", 0, "stiffness", "variation"), 1.2, "meshes[0].stiffness.variation", "1.2"),
        (("meshes", 1, "driven"), "gear9", "meshes[1].driven", "'gear9'"),
        (("meshes", 0, "driven"), "gear1", "meshes[0].driven", "'gear1'"),
        (("motor", "inertia"), -0.006, "motor.inertia", "-0.006"),
        (("motor", "drive"), "voltage", "motor.drive", "'voltage'"),
        (("load", "shaft"), "nosuch", "load.shaft", "'nosuch'"),
        (("operating", "speed_rpm"), -10.0, "operating.speed_rpm", "-10.0"),
        (("shafts", 0, "density"), float("nan"), "shafts[0].density", "nan"),
        (("shafts", 0, "length"), "long", "shafts[0].length", "'long'"),
        (("gears", 1, "shaft"), "nosuch", "gears[1].shaft", "'nosuch'"),
    ],
)
def test_invalid_field_refused(keys, value, path, shown):
    _refused(_set(_base(), keys, value), path, shown)


def test_unknown_key_typo_refused_by_name():
    d = _base()
    d["shafts"][1]["lenght"] = 0.3
    msg = _refused(d, "shafts[1].lenght", "0.3")
    assert "length" in msg  # the known keys are listed
    d = _base()
    d["meshes"][0]["stiffness"]["varation"] = 0.1
    _refused(d, "meshes[0].stiffness.varation", "0.1")
    d = _base()
    d["colour"] = "red"
    _refused(d, "colour", "'red'")


def test_mesh_between_gears_on_same_shaft():
    d = _base()
    d["meshes"][1]["driven"] = "gear2"  # gear3 -> gear2, both on the intermediate shaft
    _refused(d, "meshes[1].driven", "'gear2'")


def test_module_mismatch():
    d = _base()
    d["gears"][1]["module"] = 0.0025
    msg = _refused(d, "meshes[0].driven", "'gear2'")
    assert "module" in msg


def test_gear_needs_module_or_base_radius():
    d = _base()
    del d["gears"][0]["module"]
    _refused(d, "gears[0].module", "None")
    d = _base()
    d["gears"][0]["base_radius"] = 0.03
    _refused(d, "gears[0].base_radius", "0.03")


def test_profile_times_must_increase():
    d = _base()
    d["operating"]["profile"] = {"times_s": [0.0, 1.0, 1.0], "speeds_rpm": [0.0, 1.0, 2.0]}
    _refused(d, "operating.profile.times_s[2]", "1.0")
    d["operating"]["profile"] = {"times_s": [0.0, 2.0, 1.0], "speeds_rpm": [0.0, 1.0, 2.0]}
    _refused(d, "operating.profile.times_s[2]", "1.0")
    d["operating"]["profile"] = {"times_s": [0.0, 2.0], "speeds_rpm": [0.0, 1.0, 2.0]}
    _refused(d, "operating.profile.speeds_rpm", "[0.0, 1.0, 2.0]")


def test_missing_required_key():
    d = _base()
    del d["shafts"][0]["diameter"]
    _refused(d, "shafts[0].diameter", "None")
    d = _base()
    del d["motor"]
    _refused(d, "motor", "None")
    d = _base()
    del d["meshes"][0]["driver"]
    _refused(d, "meshes[0].driver", "None")
    d = _base()
    d["meshes"] = []
    _refused(d, "meshes", "[]")


def test_invalid_toml_and_missing_file(tmp_path):
    with pytest.raises(DescriptionError) as info:
        loads_gearbox("name = 'x'\n[motor\ninertia = 1")
    assert isinstance(info.value, ValueError)
    assert str(info.value).startswith("config = ")
    assert "TOML" in str(info.value)
    with pytest.raises(ValueError, match="config = .*nofile.toml"):
        load_gearbox(tmp_path / "nofile.toml")


def test_invalid_in_toml_text_names_path():
    text = tb_toml().replace("teeth = 48", "teeth = 0")
    with pytest.raises(ValueError,
                       match=r"^gears\[2\]\.teeth = 0: expected an integer from 5 to 10000"):
        loads_gearbox(text)
