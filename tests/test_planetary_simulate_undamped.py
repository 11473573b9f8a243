"""simulate on an undamped stage (the Lin & Parker example has no damping, as the paper): its
start transient never decays, so the command refuses in one line naming the damping to give
(it had raised scipy's "Values in t_eval are not within t_span" from an infinite settle time),
exit 2, nothing written; control: with 5 % mesh damping every mode of the stage decays (the
condition the refusal tests)."""

from __future__ import annotations

from importlib.resources import files

from models.description.loading import gearbox_from_dict, load_gearbox
from models.description.schema import gearbox_to_dict
from validation.amm.planetary_simulate import planetary_load_case, slowest_decay
from validation.cli.main import main

UNDAMPED = str(files("models") / "examples" / "lin_parker_1999.toml")


def test_undamped_stage_refused_in_one_line(tmp_path, capsys):
    out = tmp_path / "sim"
    code = main(["simulate", "--config", UNDAMPED, "--duration", "0.05", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "mesh_damping_ratio" in err[0] and "never settles" in err[0]
    assert not out.exists()


def test_control_damped_stage_decays():
    gb = load_gearbox(UNDAMPED)
    d = gearbox_to_dict(gb)
    d["planetary"][0]["mesh_damping_ratio"] = 0.05
    damped = gearbox_from_dict(d)
    assert abs(slowest_decay(planetary_load_case(gb))) < 1e-6  # undamped: no decay
    assert slowest_decay(planetary_load_case(damped)) > 0.1  # 1/s (measured 0.45)
