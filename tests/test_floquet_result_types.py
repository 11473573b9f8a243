"""The public result types of floquet (and the Exudyn frequencies) in the shared result style:
one-line repr with units, HTML repr, NPZ save / load round trip."""

import numpy as np
import pytest

from floquet.forced import PeriodicResponse, PSDResult
from floquet.longperiod.harmonic import LongPeriodFloquet
from floquet.modal import FloquetModes
from floquet.nonlinear.continuation import Branch
from floquet.nonlinear.hbm import HBMSolution
from floquet.nonlinear.shooting import ShootingResult
from floquet.resultstyle import ResultStyle
from floquet.selection import HillModes


def _response() -> PeriodicResponse:
    h = np.arange(-2, 3)
    state = (np.arange(20) + 1j * np.arange(20)[::-1]).reshape(5, 4) * 1e-6
    return PeriodicResponse(h, state, 314.0, "hbm", 1e-11, True, "converged", 0.5)


def _psd() -> PSDResult:
    f = np.linspace(0.0, 100.0, 11)
    return PSDResult(f, np.outer(f + 1.0, [1.0, 2.0]), ("x", "y"), ("m^2/Hz", "m^2/Hz"),
                     (-1, 0, 1))


def _modes() -> FloquetModes:
    q, n, nh = 4, 2, 3
    rng = np.random.default_rng(0)
    lam = np.array([-1 + 62.8j, -1 - 62.8j, -2 + 125.6j, -2 - 125.6j])
    right = rng.normal(size=(nh, 2 * n, q)) + 1j * rng.normal(size=(nh, 2 * n, q))
    left = rng.normal(size=(nh, q, 2 * n)) + 0j
    return FloquetModes(lam, np.arange(-1, 2), right, left, 0.1, 2 * np.pi / 0.1,
                        np.zeros((n, 0)), np.eye(n), "hill", 1e-6, True, "ok")


def _hill() -> HillModes:
    rng = np.random.default_rng(1)
    V = rng.normal(size=(3 * 2, 4)) + 1j * rng.normal(size=(3 * 2, 4))
    return HillModes.from_eig(np.array([1j, -1j, 2j, -2j]), V, 1, 50.0)


def _hbm() -> HBMSolution:
    return HBMSolution(100.0, 1.0, 1, 2, 16, np.ones((5, 1)) * 1e-6, np.ones((3, 2), complex),
                       True, 4, 1e-12, 1e-5, (0.0,), (), "converged")


def _all_results():
    hbm = _hbm()
    return [
        _response(), _psd(), _modes(), _hill(), hbm,
        Branch("omega", np.array([100.0, 110.0]), [hbm, hbm], None, None, [], True, "done",
               np.array([True, True]), harmonics=2),
        ShootingResult(np.zeros(4), 0.02, 314.0, 1, np.eye(4), np.array([0.9, 0.5, 0.1, 0.0]),
                       True, "closed", 3, 2),
        LongPeriodFloquet(None, None, 1e-10, 1e-8, True, "converged", 1.25),
    ]


@pytest.mark.parametrize("result", _all_results(), ids=lambda r: type(r).__name__)
def test_repr_is_one_line_and_html_lists_the_arrays(result):
    assert isinstance(result, ResultStyle)
    text = repr(result)
    assert "\n" not in text and text.startswith(f"<{type(result).__name__}")
    assert len(text) < 300
    assert type(result).__name__ in result._repr_html_()


def test_reprs_name_units():
    assert "rad/s" in repr(_response()) and "Hz" in repr(_psd())
    assert "Hz" in repr(_modes()) and "H=1" in repr(_hill())
    assert "omega=100 rad/s" in repr(_hbm())
    assert "wall_time_s=1.25 s" in repr(_all_results()[-1])
    assert _modes().to_dataframe().attrs["units"]["exponents"] == "rad/s"
    assert _psd().to_dataframe().index.name == "frequency_hz"


def test_periodic_response_save_load_round_trip(tmp_path):
    r = _response()
    p = r.save(tmp_path / "response")
    back = PeriodicResponse.load(p)
    np.testing.assert_array_equal(back.state, r.state)
    np.testing.assert_array_equal(back.harmonics, r.harmonics)
    assert (back.omega, back.method, back.success, back.message, back.seconds) == \
        (r.omega, r.method, r.success, r.message, r.seconds)
    np.testing.assert_allclose(back.at([0.0, 0.001]), r.at([0.0, 0.001]))
    assert ResultStyle.units_of(p)["state"] == ""
    assert ResultStyle.units_of(p)["harmonics"] == "-"


def test_floquet_modes_save_load_round_trip(tmp_path):
    m = _modes()
    back = FloquetModes.load(m.save(tmp_path / "modes.npz"))
    for k in ("exponents", "harmonics", "right", "left", "R", "M"):
        np.testing.assert_array_equal(getattr(back, k), getattr(m, k))
    assert (back.period, back.omega, back.method, back.tail, back.success) == \
        (m.period, m.omega, m.method, m.tail, m.success)
    np.testing.assert_allclose(back.frequencies_hz, m.frequencies_hz)


def test_psd_result_save_load_keeps_tuples(tmp_path):
    r = _psd()
    back = PSDResult.load(r.save(tmp_path / "psd"))
    np.testing.assert_array_equal(back.value, r.value)
    assert back.outputs == r.outputs and back.units == r.units and back.orders == r.orders
    np.testing.assert_allclose(back.band_average([0, 50, 101]), r.band_average([0, 50, 101]))


def test_hill_modes_save_load_round_trip(tmp_path):
    h = _hill()
    back = HillModes.load(h.save(tmp_path / "hill"))
    np.testing.assert_array_equal(back.vectors, h.vectors)
    np.testing.assert_array_equal(back.centroids, h.centroids)
    assert (back.H, back.omega) == (h.H, h.omega)


def test_results_holding_objects_refuse_to_load(tmp_path):
    branch = _all_results()[5]
    with pytest.raises(ValueError, match="solutions"):
        Branch.load(branch.save(tmp_path / "branch"))


def test_exudyn_frequencies_is_the_same_dict():
    analyses = pytest.importorskip("models.exudyn.analyses")
    r = analyses.ExudynFrequencies({"model": "exudyn-modal", "frequencies_hz": np.array([1.0]),
                                    "rigid_body_modes": 1, "n_dof": 5})
    assert isinstance(r, dict) and r["n_dof"] == 5 and r.frequencies_hz[0] == 1.0
    assert "\n" not in repr(r) and "rigid_body_modes=1" in repr(r)
