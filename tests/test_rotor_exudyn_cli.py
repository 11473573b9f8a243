"""``gearbox-floquet simulate --model exudyn-beam`` with an ``[[unbalance]]`` table, end to end.

Two short runs of the command (4 beam elements per shaft, 0.01 s), with and without the
unbalance on gear 1: the difference of gear 1's translation in ``timeseries.csv`` is the
unbalance's response started from rest, of the size of its x1 line (the AMM's, at mean
mesh stiffness, Timoshenko shafts): the force m r Omega^2 is applied suddenly at t = 0 and
turns slowly (a quarter turn in 0.01 s) against modes above 400 Hz, so the response
follows the quasi-static deflection with an overshoot below 2x.
"""

import csv

import numpy as np
import pytest

from models.description.loading import gearbox_from_dict
from models.description.schema import gearbox_to_dict
from models.testbed import testbed
from validation.amm.drive import motor_held
from validation.amm.model import build_amm
from validation.cli.main import main
from validation.spectrum.rotor_lines import amm_rotor_forces

pytest.importorskip("exudyn")

UNBALANCE = """
[[unbalance]]
gear = "gear1"
mass = 0.002
radius = 0.03
phase_deg = 25.0
"""


def _gear1(folder):
    with open(folder / "timeseries.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return np.array([[float(r["gear1.y"]), float(r["gear1.z"])] for r in rows])


def test_simulate_exudyn_beam_with_unbalance(tmp_path):
    main(["config", "--out", str(tmp_path / "base.toml")])
    base = (tmp_path / "base.toml").read_text()
    (tmp_path / "ub.toml").write_text(base + UNBALANCE)
    out = {}
    for name in ("base", "ub"):
        rc = main(["simulate", "--config", str(tmp_path / f"{name}.toml"),
                   "--model", "exudyn-beam", "--elements-per-shaft", "4",
                   "--duration", "0.01", "--out", str(tmp_path / name)])
        assert rc == 0
        out[name] = _gear1(tmp_path / name)
    d = np.hypot(*(out["ub"] - out["base"]).T)
    gb = gearbox_from_dict({**gearbox_to_dict(testbed()), "unbalance": [
        {"gear": "gear1", "mass": 2e-3, "radius": 0.03, "phase_deg": 25.0}]})
    amm = build_amm(gb, 3, fix_motor=motor_held(gb), gyroscopic=False,
                    shaft_theory="timoshenko")
    exc = amm_rotor_forces(amm)[0]
    static = amm.gear_translation_rows("gear1") @ np.linalg.solve(amm.K_mean, exc.force)
    size = float(np.max(np.abs(static)))
    print(f"gear 1: unbalance response up to {d.max():.2e} m; x1 line {size:.2e} m")
    assert 0.5 * size < d.max() < 2.5 * size
    assert np.max(np.hypot(*out["base"].T)) > 0  # the healthy run moves too (its meshes)
