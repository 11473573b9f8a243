"""Units in the dumped TOML (one table: the loader's checks) and ``--set PATH=VALUE``."""

import re
import tomllib

import pytest

from models import dumps_gearbox, loads_gearbox, testbed
from models.description.gearbox import (
    DescriptionError,
    field_units,
    gearbox_from_dict,
    gearbox_to_dict,
    with_value,
)
from validation.cli.main import main

_KEY = re.compile(r"^(\w+) = (.*?)(?:\s+# \[(.+)\])?$")


def _numeric_lines(text):
    """(key, value, unit or None) of every key line whose value is a number or numbers."""
    out = []
    for line in text.splitlines():
        m = _KEY.match(line)
        if not m:
            continue
        value = tomllib.loads(f"v = {m.group(2)}")["v"]
        items = value if isinstance(value, list) else [value]
        if items and all(isinstance(x, int | float) and not isinstance(x, bool) for x in items):
            out.append((m.group(1), value, m.group(3)))
    return out


def _with_profile_and_tabulated():
    d = gearbox_to_dict(testbed())
    d["operating"]["profile"] = {"times_s": [0.0, 0.5, 2.0], "speeds_rpm": [0.0, 1710.0, 2100.0]}
    d["meshes"][0]["stiffness"] = {"model": "tabulated", "samples": [3e8, 4e8, 3.5e8]}
    d["gears"][0]["mass"] = 0.8
    return gearbox_from_dict(d)


@pytest.mark.parametrize("gb", [testbed(), _with_profile_and_tabulated()],
                         ids=["testbed", "profile+tabulated"])
def test_dump_round_trips_and_every_numeric_key_has_a_unit(gb):
    text = dumps_gearbox(gb, header="a header")
    assert loads_gearbox(text) == gb
    lines = _numeric_lines(text)
    assert len(lines) > 40
    missing = [k for k, _, unit in lines if unit is None]
    assert not missing, missing


def test_unit_comments_are_the_loaders_units():
    """The comment on a key is the unit the loader's error message names for that key
    (both come from the loader's checks), and a few are the physically right ones."""
    gb = testbed()
    units = field_units(gb)
    right = {"shafts[0].length": "m", "shafts[0].youngs_modulus": "Pa",
             "bearings[0].stiffness_y": "N/m", "motor.inertia": "kg m^2",
             "operating.speed_rpm": "rpm", "gears[0].pressure_angle_deg": "deg",
             "meshes[0].stiffness.variation": "-", "gears[0].teeth": "-",
             "load.torque": "N m", "bearings[0].damping_y": "N s/m"}
    for path, unit in right.items():
        assert units[path] == unit, path
    for path in ("shafts[1].diameter", "bearings[2].damping_z", "load.coupling_stiffness"):
        with pytest.raises(DescriptionError, match=re.escape(f"({units[path]})")):
            with_value(gb, path, "not a number")


def test_config_prints_units_and_loads_back(capsys):
    assert main(["config"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("# The embedded default")
    assert loads_gearbox(text) == testbed()
    assert "length = 0.25" in text and "# [m]" in text


def test_set_changes_the_description(capsys, tmp_path):
    out = tmp_path / "gb.toml"
    assert main(["config", "--out", str(out), "--set", "operating.speed_rpm=2000",
                 "--set", "meshes.stage1.stiffness.variation=0.1",
                 "--set", 'motor.drive="torque"', "--set", "shafts[1].diameter=3.2e-2"]) == 0
    gb = loads_gearbox(out.read_text())
    assert gb.operating.speed_rpm == 2000.0
    assert gb.meshes[0].stiffness.variation == 0.1
    assert gb.motor.drive == "torque"
    assert gb.shafts[1].diameter == 0.032
    assert main(["info", "--json", "--set", "operating.speed_rpm=2000"]) == 0
    assert '"speed_rpm": 2000.0' in capsys.readouterr().out


@pytest.mark.parametrize("item, says", [
    ("operating.speed_rpm", "expected PATH=VALUE"),
    ("=3", "expected PATH=VALUE"),
    ("operating.speed_rpm=[1,", "expected a TOML value"),
    ("operating.speed_rpm=-5", "operating.speed_rpm = -5: expected a number >= 0"),
    ("shafts.nope.diameter=0.03", "a known item name at 'nope'"),
])
def test_bad_set_is_one_line_exit_2(capsys, tmp_path, item, says):
    out = tmp_path / "gb.toml"
    assert main(["config", "--out", str(out), "--set", item]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err, err
    assert not out.exists()
