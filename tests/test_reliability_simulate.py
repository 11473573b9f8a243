"""simulate flags a diverging response.

Reproduction: an unstable operating point integrated for 0.5 s exited 0 with mesh forces
570x nominal.  Here a single spur pair (no backlash, no damping, 40 % sinusoidal mesh
stiffness) at its principal parametric resonance (mesh frequency = twice the mesh mode's
frequency) is unstable by an independent method, the Floquet multipliers of the
monodromy matrix (growth rate ~3000 1/s); simulate must stop with SimulationError early,
and the same pair at 0.6 x that speed (stable by the same Floquet check) must run through.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from gearbox_cases import single_pair_dict

from floquet import monodromy
from models import gearbox_from_dict
from models.description.gearbox import dumps_gearbox, with_value
from validation.amm.model import build_amm
from validation.amm.simulate import SimulationError, simulate
from validation.cli.main import main


def _pair():
    d = single_pair_dict(load_torque=20.0)
    d["meshes"][0]["stiffness"] = {"model": "sinusoidal", "mean": 2e8, "variation": 0.4}
    gb = gearbox_from_dict(d)
    amm = build_amm(gb, 3, "modes", fix_motor=True)
    # the mode that strains the mesh most, at mean stiffness
    w2, v = scipy.linalg.eigh(amm.K_from_mesh(np.array([2e8])), amm.M)
    share = (2e8 * (amm.W @ v) ** 2).ravel() / np.maximum(w2, 1e-30)
    f_n = np.sqrt(w2[np.argmax(share)]) / (2 * np.pi)
    rpm = 60 * 2 * f_n / gb.gear("p").teeth  # mesh frequency = 2 f_n
    return gb, rpm


@pytest.fixture(scope="module")
def pair():
    return _pair()


def _model(gb, rpm):
    return build_amm(with_value(gb, "operating.speed_rpm", rpm), 3, "modes", fix_motor=True)


def test_unstable_operating_point_is_reported_as_diverged(pair):
    gb, rpm = pair
    amm = _model(gb, rpm)
    floq = monodromy(amm.to_periodic_system())
    assert not floq.stable and floq.max_growth_rate > 1000  # 1/s: independent verdict
    with pytest.raises(SimulationError, match=r"diverged at t = .* s: mesh 'm' force .* is "
                                              r"\d+x its static .* N \(limit 50x"):
        simulate(amm, 0.05)


def test_stable_control_runs_through(pair):
    gb, rpm = pair
    amm = _model(gb, 0.6 * rpm)
    assert monodromy(amm.to_periodic_system()).stable
    r = simulate(amm, 0.02)
    f_static = abs(r.f_mesh[0, 0])
    assert np.all(np.isfinite(r.f_mesh)) and np.max(np.abs(r.f_mesh)) < 50 * f_static


def test_divergence_at_the_cli_is_one_line_and_writes_nothing(pair, tmp_path, capsys):
    gb, rpm = pair
    cfg = tmp_path / "pair.toml"
    cfg.write_text(dumps_gearbox(with_value(gb, "operating.speed_rpm", rpm)))
    out = tmp_path / "sim"
    code = main(["simulate", "--config", str(cfg), "--basis", "modes", "--duration", "0.05",
                 "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "diverged" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pair.toml"]


def test_divergence_factor_is_checked():
    gb, _ = _pair()
    with pytest.raises(ValueError, match="divergence_factor = 0.5: expected a number > 1"):
        simulate(build_amm(gb, 3, "modes", fix_motor=True), 0.01, divergence_factor=0.5)
