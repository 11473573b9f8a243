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
