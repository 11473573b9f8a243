"""Reliability: bad input is one line and exit 2 with nothing written,
implausible input warns with the likely fix, requests too large are refused with their
estimate before anything is allocated, and the CLI's output is valid and never mixed.

Every test here reproduces a defect found by trying bad inputs as a user would; each was
failing (traceback, silent garbage, exit 0) before the fix.  In-process through
``validation.cli.main.main`` (fast); only the closed-pipe test needs a subprocess.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import stat
import subprocess
import sys
import warnings

import pytest

from models import gearbox_from_dict, gearbox_to_dict, testbed
from models.description.gearbox import DescriptionError, DescriptionWarning
from validation.cli.main import main


def _base() -> dict:
    return gearbox_to_dict(testbed())


def _toml(tmp_path, d, name="g.toml"):
    p = tmp_path / name
    p.write_text(_dump(d))
    return p


def _dump(d: dict) -> str:
    """TOML text of a plain description dict, any values (also invalid ones)."""
    from models.description.writing import toml_value as _fmt

    def is_tables(v):
        return isinstance(v, list) and v and all(isinstance(x, dict) for x in v)

    lines = [f"{k} = {_fmt(v)}" for k, v in d.items()
             if not isinstance(v, dict) and not is_tables(v)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {_fmt(vv)}" for kk, vv in v.items()]
    for k, v in d.items():
        if is_tables(v):
            for item in v:
                lines.append(f"[[{k}]]")
                lines += [f"{kk} = {_fmt(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


def _run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("gearbox-floquet: error: "), err
    assert "Traceback" not in err
    return lines[0]


# ------------------------------------------------------------------------ defect 2: names
def test_duplicate_mesh_names_refused():
    d = _base()
    d["meshes"][1]["name"] = d["meshes"][0]["name"]
    with pytest.raises(DescriptionError, match=r"^meshes\[1\]\.name = 'stage1': expected a "
                                               r"unique mesh name \(meshes\[0\] has it\)$"):
        gearbox_from_dict(d)


def test_duplicate_bearing_names_and_default_labels_refused():
    d = _base()
    d["bearings"][3]["name"] = d["bearings"][2]["name"]
    with pytest.raises(DescriptionError, match=r"^bearings\[3\]\.name = .*unique bearing name"):
        gearbox_from_dict(d)
    d = _base()  # an explicit name equal to another bearing's default column label
    d["bearings"][0]["name"] = "bearing1"
    del d["bearings"][1]["name"]
    with pytest.raises(DescriptionError, match=r"^bearings\[1\]\.name = '': expected a unique"):
        gearbox_from_dict(d)


@pytest.mark.parametrize("where", ["shafts", "gears", "meshes", "bearings"])
@pytest.mark.parametrize("bad", ["a,b", "two\nlines", "with space", "dot.ted", "", "x" * 65])
def test_names_restricted_to_a_safe_character_set(where, bad):
    if where == "bearings" and bad == "":
        pytest.skip("an empty bearing name is the default (columns bearing<i>)")
    d = _base()
    d[where][0]["name"] = bad
    with pytest.raises(DescriptionError) as exc:
        gearbox_from_dict(d)
    msg = str(exc.value)
    assert "\n" not in msg and (msg.startswith(f"{where}[0].name = ") or where == "bearings")


def test_gear_names_motor_and_load_reserved():
    d = _base()
    old = d["gears"][0]["name"]
    d["gears"][0]["name"] = "motor"
    for m in d["meshes"]:
        for role in ("driver", "driven"):
            if m[role] == old:
                m[role] = "motor"
    with pytest.raises(DescriptionError, match=r"^gears\[0\]\.name = 'motor': .*reserved"):
        gearbox_from_dict(d)


# ------------------------------------------------------------ defect 6: meaningless input
def _with(path_fn):
    d = _base()
    path_fn(d)
    return d


@pytest.mark.parametrize("edit, match", [
    # a shaft with one bearing: its tilt is free (was: "rigid-body modes left out", stable)
    (lambda d: d["bearings"].pop(1), r"^shafts\[0\] = 'input': expected a shaft held "
                                     r"radially by at least two bearings"),
    (lambda d: d["bearings"][1].update(position=d["bearings"][0]["position"]),
     r"^bearings\[1\]\.position = .*coincident bearings"),
    (lambda d: d["gears"][0].update(teeth=1), r"^gears\[0\]\.teeth = 1: expected an integer "
                                              r"from 5 to 10000"),
    (lambda d: d["gears"][0].update(teeth=10**9), r"^gears\[0\]\.teeth = 1000000000: "),
    (lambda d: d["shafts"][0].update(youngs_modulus=1e-30),
     r"^shafts\[0\]\.youngs_modulus = 1e-30: expected a number >= 100000 and <= 1e\+20 "
     r"\(Pa\)$"),
    (lambda d: d["shafts"][0].update(density=1e30), r"^shafts\[0\]\.density = 1e\+30: "),
    (lambda d: d["meshes"][0].update(stiffness={"model": "constant", "mean": 1e20}),
     r"^meshes\[0\]\.stiffness\.mean = 1e\+20: expected a number >= 1e-09 and <= 1e\+12"),
    (lambda d: d["meshes"][0].update(backlash=1.0),
     r"^meshes\[0\]\.backlash = 1\.0: expected a backlash below the tooth thickness"),
    (lambda d: d["load"].update(torque=-1e9), r"^load\.torque = -1000000000\.0: expected a torque "
                                              r"the teeth can carry"),
    # contact ratio below 1: large pressure angle, short teeth
    (lambda d: [g.update(pressure_angle_deg=40.0, addendum_coefficient=0.3)
                for g in d["gears"]], r"^meshes\[0\]\.driven = .*contact ratio >= 1 \(got 0\."),
])
def test_meaningless_descriptions_refused(edit, match):
    with pytest.raises(DescriptionError, match=match):
        gearbox_from_dict(_with(edit))


def test_tip_inside_base_circle_refused_was_math_domain_error():
    d = _with(lambda d: [g.update(profile_shift=-1.0, addendum_coefficient=0.25)
                         for g in d["gears"]])
    with pytest.raises(DescriptionError, match=r"^gears\[0\]\.profile_shift = -1\.0: expected "
                                               r"a tip circle outside the base circle"):
        gearbox_from_dict(d)


def test_gear_inside_its_shaft_warned_and_refused_for_dynamics(tmp_path, capsys):
    # was: "math domain error" (square root of the negative disc mass)
    d = _with(lambda d: d["shafts"][0].update(diameter=0.1))
    cfg = _toml(tmp_path, d)
    code, out, err = _run(capsys, "info", "--config", cfg)  # kinematics need no mass
    assert code == 0 and "inside the shaft" in err
    code, out, err = _run(capsys, "modes", "--config", cfg)
    lines = err.strip().splitlines()
    assert code == 2 and "math domain" not in err and len(lines) == 2
    assert lines[0].startswith("gearbox-floquet: warning: gears[0].teeth = 32")
    assert lines[1].startswith("gearbox-floquet: error: gears[0].teeth = 32: expected a gear "
                               "larger than its shaft")


@pytest.mark.parametrize("edit, match", [
    (lambda d: [g.update(module=2.0) for g in d["gears"]],
     r"gears\[0\]\.module = 2\.0: a module far outside .*did you mean 0\.002 \(mm given as m\)"),
    (lambda d: [g.update(teeth=g["teeth"] // 2) if g["name"] == "gear1" else None
                for g in d["gears"]],
     r"gears\[0\]\.teeth = 16: below the undercut limit 29 at 15\.5 deg"),
    (lambda d: d["meshes"][0].update(backlash=1e-3),
     r"meshes\[0\]\.backlash = 0\.001: far above the usual .*did you mean 1e-06"),
    (lambda d: d["meshes"][0].update(stiffness={"model": "constant", "mean": 1e6}),
     r"meshes\[0\]\.stiffness\.mean = 1000000\.0: more than 10x away from the ISO 6336-1"),
])
def test_implausible_values_warn_with_the_likely_fix(edit, match):
    d = _with(edit)
    with pytest.warns(DescriptionWarning, match=match):
        gearbox_from_dict(d)


def test_undercut_limit_is_the_textbook_one():
    # z_min = 2 ha / sin^2(alpha): 17.1 at 20 deg (textbook 17), 28.1 at 15.5 deg
    assert math.ceil(2 / math.sin(math.radians(20)) ** 2) == 18
    d = _with(lambda d: [g.update(pressure_angle_deg=20.0) for g in d["gears"]])
    d["gears"][0]["teeth"], d["gears"][1]["teeth"] = 17, 95  # 17 < 17.1: warned
    with pytest.warns(DescriptionWarning, match=r"gears\[0\]\.teeth = 17: below the undercut"):
        gearbox_from_dict(d)
    d["gears"][0]["profile_shift"] = 0.01  # x_min = 1 - 17 sin^2 / 2 = 0.0056: no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error", DescriptionWarning)
        gearbox_from_dict(d)


def test_testbed_gives_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DescriptionWarning)
        gearbox_from_dict(_base())


def test_refused_description_prints_no_warning_first(tmp_path, capsys):
    # module 2 m (warned) with a backlash wider than a 2 mm module's tooth (refused) is
    # refused: one line, the warning is not printed
    d = _with(lambda d: [g.update(module=2.0) for g in d["gears"]])
    d["meshes"][0]["backlash"] = 5.0
    code, out, err = _run(capsys, "info", "--config", _toml(tmp_path, d))
    assert code == 2 and "backlash" in _one_error_line(err)


def test_warning_is_one_line_and_the_command_goes_on(tmp_path, capsys):
    d = _with(lambda d: d["meshes"][0].update(backlash=1e-3))
    code, out, err = _run(capsys, "info", "--config", _toml(tmp_path, d))
    assert code == 0 and "stage1" in out
    assert err.strip().splitlines() == [
        "gearbox-floquet: warning: meshes[0].backlash = 0.001: far above the usual 0.02-0.1 "
        "x module (0.002 m): did you mean 1e-06 (mm given as m)?"]


# ------------------------------------------------------ defect 8: clearer messages
def test_unknown_key_message_suggests_the_known_one():
    d = _base()
    d["shafts"][0]["lenght"] = d["shafts"][0].pop("length")
    with pytest.raises(DescriptionError, match=r"^shafts\[0\]\.lenght = 0\.25: expected a known "
                                               r"key \(did you mean 'length'\? known: "):
        gearbox_from_dict(d)


def test_binary_file_and_toml_error_name_the_file(tmp_path, capsys):
    p = tmp_path / "picture.toml"
    p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    code, _, err = _run(capsys, "info", "--config", p)
    line = _one_error_line(err)
    assert code == 2 and str(p) in line and "not UTF-8 text" in line
    p.write_text("name = \n")
    code, _, err = _run(capsys, "info", "--config", p)
    line = _one_error_line(err)
    assert code == 2 and str(p) in line and "<toml>" not in line and "valid TOML" in line


def test_binary_sweep_file_names_the_file(tmp_path, capsys):
    p = tmp_path / "sweep.toml"
    p.write_bytes(b"\xff\xfe[sweep]")
    code, _, err = _run(capsys, "sweep", p, "--out", tmp_path / "out")
    line = _one_error_line(err)
    assert code == 2 and str(p) in line and "not UTF-8 text" in line
    assert not (tmp_path / "out").exists()


def test_config_out_empty_or_existing_refused_force_overwrites(tmp_path, capsys):
    code, out, err = _run(capsys, "config", "--out", "")
    assert code == 2 and "--out = ''" in _one_error_line(err) and out == ""
    target = tmp_path / "x.toml"
    target.write_text("mine\n")
    code, _, err = _run(capsys, "config", "--out", target)
    assert code == 2 and "--force" in _one_error_line(err)
    assert target.read_text() == "mine\n"
    code, _, err = _run(capsys, "config", "--out", target, "--force")
    assert code == 0 and "[[shafts]]" in target.read_text()


def test_write_errors_name_the_target_not_a_temporary_file(tmp_path, capsys, monkeypatch):
    import validation.common.io as vio

    def refuse(src, dst):  # as a read-only target folder or a full disk would
        raise PermissionError(13, "Permission denied", src)

    monkeypatch.setattr(vio.os, "replace", refuse)
    target = tmp_path / "g.toml"
    code, _, err = _run(capsys, "config", "--out", target)
    line = _one_error_line(err)
    assert code == 2 and line == f"gearbox-floquet: error: {target}: Permission denied"
    assert list(tmp_path.iterdir()) == []  # the temporary file is removed


def test_enospc_names_the_file():
    import errno

    from validation.cli.main import _error_line
    from validation.common.io import _target_error

    exc = _target_error(OSError(errno.ENOSPC, "No space left on device"), "out/x.csv")
    assert _error_line(exc) == ("out/x.csv: no space left on the device (nothing "
                                "half-written is kept)")
    exists = FileExistsError(errno.EEXIST, "File exists", "out")
    assert _error_line(exists) == "out: exists"


# --------------------------------------------------- defect 5: requests, tracebacks
@pytest.mark.parametrize("argv, expected", [
    (["floquet", "--harmonics", "10000"], "harmonics = 10000: expected at most"),
    (["modes", "--modes-per-plane", "1000"], "modes_per_plane = 1000: expected at most 100"),
    (["simulate", "--duration", "1e9"], "duration = 1e+09: expected at most"),
])
def test_huge_requests_refused_with_their_estimate(tmp_path, capsys, argv, expected):
    out = tmp_path / "sim"
    extra = ["--out", str(out)] if argv[0] == "simulate" else []
    code, _, err = _run(capsys, *argv, *extra)
    line = _one_error_line(err)
    assert code == 2 and expected in line and not out.exists()
    assert "iB" in line or argv[0] == "modes"  # the estimate is given


@pytest.mark.parametrize("speed, expected", [
    (0.0, "operating.speed_rpm = 0.0: expected a speed > 0 for a Floquet analysis"),
    (1e-9, "operating.speed_rpm = 1e-09: expected a speed >= "),
])
def test_floquet_at_standstill_refused(tmp_path, capsys, speed, expected):
    d = _with(lambda d: d["operating"].update(speed_rpm=speed))
    code, _, err = _run(capsys, "floquet", "--config", _toml(tmp_path, d))
    assert code == 2 and expected in _one_error_line(err)


def test_simulation_error_is_one_line(tmp_path, capsys, monkeypatch):
    from validation import analyses
    from validation.amm.simulate import SimulationError

    def diverge(*a, **k):
        raise SimulationError("simulate: diverged at t = 0.01 s: mesh 'stage1' force ...")

    monkeypatch.setattr(analyses, "simulate_data", diverge)
    out = tmp_path / "sim"
    code, _, err = _run(capsys, "simulate", "--out", out, "--duration", "0.01")
    assert code == 2 and "diverged at t = 0.01 s" in _one_error_line(err)
    assert not out.exists() and not list(tmp_path.iterdir())  # no temporary folder left


@pytest.mark.parametrize("argv", [["modes", "--modes-per-plane", "0"], ["modes", "--model",
                                                                          "fem"], ["nosuch"]])
def test_bad_argument_is_one_line(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert "--help" in _one_error_line(capsys.readouterr().err)


def test_lapack_failure_is_explained(capsys, monkeypatch):
    import numpy as np

    import validation.analyses as analyses

    def fail(*a, **k):
        raise np.linalg.LinAlgError("The leading minor of order 7 of B is not positive "
                                    "definite.\nThe factorization of B could not be completed")

    monkeypatch.setattr(analyses, "modes_data", fail)
    code, _, err = _run(capsys, "modes")
    line = _one_error_line(err)
    assert code == 2 and line.startswith("gearbox-floquet: error: linear algebra failed (The "
                                         "leading minor of order 7 of B is not positive "
                                         "definite.): the model is singular or badly")


def test_unexpected_exception_is_one_line_marked_as_a_bug(capsys, monkeypatch):
    import validation.cli.main as cli

    def boom(args):
        raise KeyError("x")

    monkeypatch.setattr(cli, "cmd_info", boom)
    code, _, err = _run(capsys, "info")
    assert code == 1 and err.count("\n") == 1 and "internal error (a bug" in err


# --------------------------------------------------------------- defect 8: JSON, pipes
def test_json_has_null_not_nan_and_says_why(capsys, monkeypatch):
    import validation.analyses as analyses

    def fake(gb, **kw):
        return {"model": "amm", "fundamental_hz": 1.0, "harmonics": 0, "hill_size": 0,
                "frequencies_hz": [1.0, float("nan")], "stable": True, "message": "",
                "error_estimate": float("nan")}

    monkeypatch.setattr(analyses, "floquet_data", fake)
    code, out, _ = _run(capsys, "floquet", "--json", "--method", "monodromy")
    assert code == 0
    d = json.loads(out, parse_constant=lambda c: pytest.fail(f"invalid JSON constant {c}"))
    assert d["error_estimate"] is None and d["frequencies_hz"] == [1.0, None]
    assert sorted(d["non_finite"]) == ["error_estimate", "frequencies_hz[1]"]
    assert "not determined" in d["non_finite_note"]


def test_closed_pipe_ends_quietly():
    # the reader has gone before anything is written (as `| head -0`)
    p = subprocess.Popen([sys.executable, "-m", "validation.cli", "config"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 0, err
    assert err == ""


# -------------------------------------------- defect 8: simulate folder, old or new
def test_simulate_folder_is_replaced_whole_or_not_at_all(tmp_path, capsys, monkeypatch):
    import numpy as np

    import validation.analyses as analyses
    from validation.amm.simulate import SimulationError

    calls = {"n": 0}

    def fake(gb, model="amm", duration=0.5, **kw):
        calls["n"] += 1
        t = np.linspace(0, duration, 64)
        return {"model": model, "t": t, "signals": {"a.y": np.sin(200 * t) * calls["n"]},
                "wall_time_s": 0.1, "realtime_factor": 1.0, "method": "fake"}

    monkeypatch.setattr(analyses, "simulate_data", fake)
    out = tmp_path / "sim"
    assert _run(capsys, "simulate", "--out", out, "--duration", "0.01")[0] == 0
    first = {p.name: p.read_bytes() for p in out.iterdir()}
    assert {"timeseries.csv", "spectra.csv", "summary.json", "spectra.png"} <= set(first)
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~_umask()

    def half_then_fail(gb, out, **kw):  # dies after writing part of the new files
        (out / "timeseries.csv").write_text("new\n")
        raise SimulationError("simulate: diverged")

    monkeypatch.setattr(analyses, "simulate_to_dir", half_then_fail)
    code, _, err = _run(capsys, "simulate", "--out", out, "--duration", "0.01")
    assert code == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == first  # old, not mixed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim"]

    # a file of the user's added to the output folder: refused, nothing deleted
    (out / "my-notes.txt").write_text("keep\n")
    code, _, err = _run(capsys, "simulate", "--out", out, "--duration", "0.01")
    assert code == 2 and "my-notes.txt" in _one_error_line(err)
    assert (out / "my-notes.txt").read_text() == "keep\n"
    (out / "my-notes.txt").unlink()

    # a folder with files of the user's is never replaced
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep\n")
    monkeypatch.undo()
    monkeypatch.setattr(analyses, "simulate_data", fake)
    code, _, err = _run(capsys, "simulate", "--out", mine, "--duration", "0.01")
    assert code == 2 and "notes.txt" in _one_error_line(err)
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]


def _umask() -> int:
    m = os.umask(0o022)
    os.umask(m)
    return m


# --------------------------------------------------------------------- permissions
@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o027, 0o640), (0o077, 0o600)])
def test_written_files_get_the_umask_permissions(tmp_path, mask, mode):
    from validation.common.io import write_text_atomic

    old = os.umask(mask)
    try:
        write_text_atomic(tmp_path / "a.txt", "x")
        assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == mode
        assert main(["config", "--out", str(tmp_path / "g.toml")]) == 0
        assert stat.S_IMODE((tmp_path / "g.toml").stat().st_mode) == mode
    finally:
        os.umask(old)
    # replacing a file keeps its mode (as writing it in place would), still atomically
    (tmp_path / "a.txt").chmod(0o604)
    write_text_atomic(tmp_path / "a.txt", "y")
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o604
    assert (tmp_path / "a.txt").read_text() == "y"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "g.toml"]


# -------------------------------------------------------------------------- fuzz
BAD_NUMBERS = {"str": "x", "list": [1.0], "table": {"a": 1.0}, "bool": True,
               "nan": float("nan"), "inf": float("inf"), "-inf": float("-inf"),
               "zero": 0.0, "negative": -1.0, "huge": 1e300, "tiny": 1e-300}
# (field name -> kinds of the values above that are legal there)
LEGAL = {
    "position": {"zero"}, "damping_y": {"zero"}, "damping_z": {"zero"},
    "torsional_damping": {"zero"}, "coupling_damping": {"zero"}, "backlash": {"zero"},
    "stiffness_ratio": {"zero"}, "variation": {"zero"}, "damping_ratio": {"zero"},
    "damping": {"zero"}, "diametral_inertia": {"zero"}, "speed_rpm": {"zero"},
    "center_angle_deg": {"zero", "negative"}, "profile_shift": {"zero", "negative"},
    "torque": {"zero", "negative"}, "times_s": {"zero"}, "speeds_rpm": {"zero"},
    "poissons_ratio": {"zero"},
}
OPTIONAL = {  # fields the testbed leaves out, with a valid value to start from
    "shafts[0].shear_modulus": 8.1e10, "shafts[0].torsional_stiffness": 1e5,
    "gears[0].density": 7850.0, "gears[0].mass": 1.0, "gears[0].polar_inertia": 1e-3,
    "gears[0].diametral_inertia": 5e-4, "meshes[0].stiffness.mean": 4e8,
    "meshes[0].stiffness.contact_ratio": 1.5, "meshes[0].damping": 100.0,
    "meshes[1].stiffness.samples": [3e8, 5e8, 4e8],
    "operating.profile.times_s": [0.0, 1.0], "operating.profile.speeds_rpm": [0.0, 1710.0],
}
PROFILE = {"times_s": [0.0, 1.0], "speeds_rpm": [0.0, 1710.0]}


def _leaves(d, prefix=""):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(d, list) and d and isinstance(d[0], dict):
        for i, v in enumerate(d):
            yield from _leaves(v, f"{prefix}[{i}]")
    else:
        yield prefix, d


def _set(d, path, value):
    node = d
    parts = [int(p) if p.isdigit() else p for p in re.split(r"\.|\[|\]\.?", path) if p != ""]
    for p in parts[:-1]:
        node = node[p]
    node[parts[-1]] = value


def _fuzz_cases():
    base = _base()
    paths = dict(_leaves(base))
    paths.update(OPTIONAL)
    for path, good in paths.items():
        field = path.rsplit(".", 1)[-1].split("[")[0]
        if isinstance(good, str):
            if field == "name" and path != "name":
                values = {"empty": "", "comma": "a,b", "newline": "a\nb", "number": 1.0,
                          "list": ["a"]}
                if path.startswith("bearings"):
                    del values["empty"]  # the default: columns named bearing<i>
            else:
                values = {"empty": "", "number": 1.0, "list": ["a"], "bool": True}
                if field not in ("name",):
                    values["unknown"] = "no-such-thing"
        elif isinstance(good, list) and not good:  # an empty list of tables (faults)
            values = {"str": "x", "number": 1.0, "numbers": [1.0]}
        elif isinstance(good, list):
            values = {"empty": [], "nan": [float("nan")] * len(good), "str": "x"}
        else:
            legal = LEGAL.get(field, set())
            legal = legal | {"tiny"} if "zero" in legal else legal  # 1e-300 is 0 there
            values = {k: v for k, v in BAD_NUMBERS.items() if k not in legal}
            if field == "teeth":
                values.update(one=1, huge_int=10**9)
        if re.search(r"\[[1-9]\d*\]", path):  # other items of a list: the same checks
            values = dict(list(values.items())[:2])  # (all kinds on item 0), two kinds here
        for kind, value in values.items():
            yield path, kind, value


FUZZ = list(_fuzz_cases())


def test_fuzz_covers_every_field():
    fields = {p for p, _, _ in FUZZ}
    assert set(dict(_leaves(_base()))) <= fields and len(FUZZ) > 300


def test_fuzz_every_field_bad_values_one_line_exit_2_nothing_written(tmp_path, capsys):
    """Every field of the description with wrong types, NaN, inf, zero, negative, huge:
    one line naming the field, exit 2, the output file not created."""
    failures = []
    out = tmp_path / "out.toml"
    for i, (path, kind, value) in enumerate(FUZZ):
        d = _base()
        if path.startswith("operating.profile"):
            d["operating"]["profile"] = copy.deepcopy(PROFILE)
        for opt, good in OPTIONAL.items():  # start from the valid optional values
            if opt == path:
                _set(d, opt, copy.deepcopy(good))
        if path == "meshes[0].damping":
            d["meshes"][0].pop("damping_ratio", None)
        _set(d, path, copy.deepcopy(value))
        cfg = tmp_path / f"bad{i}.toml"
        cfg.write_text(_dump(d))
        code = main(["config", "--config", str(cfg), "--out", str(out)])
        _, err = capsys.readouterr()
        lines = err.strip().splitlines()
        ok = (code == 2 and len(lines) == 1 and lines[0].startswith("gearbox-floquet: error: ")
              and not out.exists())
        # the line names the field (a renamed item may break a reference to it instead)
        if ok and not path.endswith(".name") and not path.endswith(("driver", "driven",
                                                                     ".shaft")):
            ok = path in lines[0] or path.rsplit(".", 1)[0] in lines[0]
        if out.exists():
            out.unlink()
        if not ok:
            failures.append(f"{path} = {value!r} ({kind}): exit {code}, {err.strip()!r}")
    assert not failures, f"{len(failures)} of {len(FUZZ)}:\n" + "\n".join(failures[:20])
