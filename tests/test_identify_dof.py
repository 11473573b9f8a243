"""identify with as many paired targets as parameters: no residual degree of freedom.

The fit can meet the targets exactly, but the scatter ``s^2 = sum r^2 / (m - n)`` has no
degree of freedom: the uncertainty is undetermined (NaN) and the result is not a success,
with the message saying why, also with a stated model-form uncertainty (it does not stand
in for the measurement scatter).  Control: one target more gives a success with finite
uncertainties.  The CLI writes ``"uncertainty": null`` and ``"success": false`` and exits 1.
"""

import json

import numpy as np
import pytest
from test_identify import SPECS, _csv

from models import testbed
from validation.cli.main import main
from validation.measure.identify import Targets, apply, identify, make_parameters, model_frequencies

FAC = (0.8, 1.25)


@pytest.fixture(scope="module")
def case():
    gb = testbed()
    ps = make_parameters(gb, SPECS[:2])
    true = np.array([p.start for p in ps]) * np.array(FAC)
    f = model_frequencies(apply(gb, ps, true))
    return gb, ps, true, f


def _targets(f, idx):
    return Targets(f[idx], tuple(f"m{k}" for k in idx))


@pytest.mark.parametrize("model_error", [0.0, 5e-3])
def test_as_many_pairs_as_parameters_is_not_a_success(case, model_error):
    gb, ps, true, f = case
    # noise-free targets: modes 2 and 8 of the truth (moved by 3.7 % and 5.4 % per log unit
    # of one parameter each), so both parameters are identifiable: the only reason is the dof
    res = identify(gb, ps, _targets(f, [2, 8]), model_error=model_error)
    assert (res.pairs >= 0).sum() == 2
    assert all(res.identifiable) and res.undetermined == ()
    np.testing.assert_allclose(res.identified, true, rtol=1e-6)  # the fit itself is exact
    assert np.all(np.isnan(res.uncertainty))
    assert np.all(np.isnan(res.extra["uncertainty_statistical"]))
    assert not res.success
    assert "no residual degrees of freedom, uncertainty undetermined" in res.message
    d = res.to_dict()
    assert d["success"] is False
    assert all(p["uncertainty"] is None for p in d["parameters"])


def test_one_more_target_is_a_success_with_finite_uncertainty(case):
    gb, ps, true, f = case
    rng = np.random.default_rng(1)
    idx = [2, 4, 8]
    noisy = Targets(f[idx] * (1 + 1e-3 * rng.standard_normal(3)), tuple(f"m{k}" for k in idx))
    res = identify(gb, ps, noisy)
    assert res.success, res.message
    assert np.all(np.isfinite(res.uncertainty)) and np.all(res.uncertainty > 0)
    assert "no residual" not in res.message


def test_cli_exits_1_with_null_uncertainty(case, tmp_path, capsys):
    gb, ps, true, f = case
    _csv(tmp_path / "modes.csv", f[[2, 8]])
    capsys.readouterr()
    rc = main(["identify", "--param", f"{SPECS[0][0]}={SPECS[0][1]}:{SPECS[0][2]}",
               "--param", f"{SPECS[1][0]}={SPECS[1][1]}:{SPECS[1][2]}",
               "--targets", str(tmp_path / "modes.csv"), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 1
    assert d["success"] is False and "uncertainty undetermined" in d["message"]
    assert [p["uncertainty"] for p in d["parameters"]] == [None, None]
