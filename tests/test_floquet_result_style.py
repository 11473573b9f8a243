"""FloquetResult in the project's result style: one-line repr, table, NPZ round trip, plot."""

from __future__ import annotations

import numpy as np
import pytest

from floquet import PeriodicSystem, hill, monodromy
from floquet.result import FloquetResult


def _mathieu(a=1.2, q=0.3):
    K = {0: np.array([[a]]), 1: np.array([[-q + 0j]])}
    return PeriodicSystem.from_harmonics(np.eye(1), np.array([[0.02]]), K, np.pi)


def test_repr_is_one_line_and_states_stability():
    # a = 1.2, q = 0.3 lies inside the first Mathieu tongue (unstable); a = 2.5 outside
    text = repr(monodromy(_mathieu()))
    assert "\n" not in text and len(text) < 200
    assert text.startswith("<FloquetResult ok: monodromy, 2 exponents") and "UNSTABLE" in text
    assert "stable (max growth -" in repr(monodromy(_mathieu(a=2.5)))


def test_dataframe_save_load_round_trip(tmp_path):
    pd = pytest.importorskip("pandas")  # optional dependency (the 'frames' extra)
    r = hill(_mathieu(), harmonics=10)
    df = r.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == r.exponents.size
    assert df.attrs["units"]["frequency_hz"] == "Hz"
    assert df.attrs["units"]["growth_rate"] == "1/s"
    np.testing.assert_allclose(df["growth_rate"], r.exponents.real)
    back = FloquetResult.load(r.save(tmp_path / "fr"))
    np.testing.assert_array_equal(back.exponents, r.exponents)
    np.testing.assert_array_equal(back.eigenvalues, r.eigenvalues)
    assert back.method == "hill" and back.stable == r.stable and back.success == r.success


def test_plot_has_units_on_both_axes(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    fig = monodromy(_mathieu()).plot()
    ax = fig.axes[0]
    assert "(Hz)" in ax.get_xlabel() and "(1/s)" in ax.get_ylabel()
    fig.savefig(tmp_path / "exponents.png")


def test_campbell_and_stability_map_in_the_result_style(tmp_path):
    from floquet import campbell
    from floquet.stability import CampbellResult, stability_map

    system = _mathieu(a=2.5)
    c = campbell(system, [0.5, 0.6, 0.7], harmonics=8)
    text = repr(c)
    assert "\n" not in text and text.startswith("<CampbellResult") and "3 fundamentals" in text
    back = CampbellResult.load(c.save(tmp_path / "c"))
    np.testing.assert_array_equal(back.exponents, c.exponents)
    assert list(back.stable) == list(c.stable)
    m = stability_map(system, [0.5, 0.7], [0.5, 1.0, 4.0], method="monodromy")
    assert "stability map: 2 fundamentals" in repr(m)
    pd = pytest.importorskip("pandas")
    df = m.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == 6
    assert df.attrs["units"]["max_growth_rate"] == "1/s"


def test_spectrum_result_round_trip(tmp_path):
    from models import testbed
    from validation.spectrum.healthy import SpectrumResult, predict_spectrum

    r = predict_spectrum(testbed(), ["stage1.deflection"], excitation="load")
    assert repr(r).startswith("<SpectrumResult ok: load at 1710 rpm")
    back = SpectrumResult.load(r.save(tmp_path / "s"))
    assert back.to_dict() == r.to_dict()  # every line, unit and origin comes back
    pd = pytest.importorskip("pandas")
    df = r.to_dataframe()
    assert isinstance(df, pd.DataFrame) and set(df["unit"]) == {"m"}
