"""The generic result forms of the shared style: the bunch (a dict with attribute access) and
the dataclass fields."""

import json
import pickle
from dataclasses import dataclass

import numpy as np
import pytest

from floquet.resultstyle import ResultBunch, ResultFields, ResultStyle
from validation.common.jsonify import json_ready, json_text


class DemoData(ResultBunch):
    """A result with arrays, a group of arrays, scalars and other entries."""

    UNITS = {"frequencies_hz": "Hz", "damping_ratio": "-", "signals": "m",
             "signals/gear1.angular_velocity": "rad/s", "wall_time_s": "s"}
    DESCRIPTIONS = {"frequencies_hz": "natural frequencies"}


def _demo() -> DemoData:
    return DemoData(
        model="amm", n_dof=4, success=True, message="converged\nin 3 steps",
        frequencies_hz=np.array([10.0, 20.0, 30.0]),
        damping_ratio=np.array([0.01, 0.02, np.nan]),
        labels=["torsion", "bending", "coupled"],
        exponents=np.array([[-1.0, 62.8], [-2.0, 125.6]]),
        signals={"gear1.y": np.linspace(0, 1, 5), "gear1.angular_velocity": np.ones(5)},
        reduction=None, options={"tol": 1e-8, "harmonics": [3, 5]},
        wall_time_s=np.float64(0.25), multiplier=complex(0.5, -0.25), flags=(True, False))


def test_item_and_attribute_access():
    r = _demo()
    assert isinstance(r, dict) and isinstance(r, ResultStyle)
    assert r["n_dof"] == 4 and r.n_dof == 4 and r.model == "amm"
    assert r.frequencies_hz is r["frequencies_hz"]
    r.extra = 1.5
    assert r["extra"] == 1.5
    r.update(n_dof=5)
    assert r.n_dof == 5
    with pytest.raises(AttributeError):
        r.missing  # noqa: B018
    assert "frequencies_hz" in dir(r)
    assert pickle.loads(pickle.dumps(r)).keys() == r.keys()
    assert type(pickle.loads(pickle.dumps(r))) is DemoData


def test_repr_is_one_line_with_status_message_and_scalars():
    r = _demo()
    text = repr(r)
    assert "\n" not in text
    assert text.startswith("<DemoData ok: converged in 3 steps, model=amm, n_dof=4")
    assert "wall_time_s=0.25 s" in text
    assert "5 arrays" in text  # 3 arrays and a group of 2
    assert "10.0" not in text  # no array values
    failed = DemoData(success=False, message="diverged", t=np.zeros(3))
    assert repr(failed) == "<DemoData FAILED: diverged, 1 array>"
    assert repr(DemoData()) == "<DemoData: empty>"


def test_html_lists_arrays_with_units_and_descriptions():
    h = _demo()._repr_html_()
    assert "<b>DemoData</b>" in h and "<table>" in h
    assert "<code>frequencies_hz</code></td><td>3</td><td>Hz</td><td>natural frequencies" in h
    assert "<code>exponents</code></td><td>2 x 2</td>" in h
    assert "<code>signals/gear1.angular_velocity</code></td><td>5</td><td>rad/s" in h
    assert "<code>signals/gear1.y</code></td><td>5</td><td>m" in h
    assert "converged" in h


def test_to_dataframe_of_the_one_d_entries():
    pd = pytest.importorskip("pandas")
    df = _demo().to_dataframe()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["frequencies_hz", "damping_ratio", "labels"]
    assert df.index.name == "row" and len(df) == 3
    assert df.attrs["units"]["frequencies_hz"] == "Hz"
    assert df["labels"].tolist() == ["torsion", "bending", "coupled"]

    class Indexed(DemoData):
        INDEX = "frequencies_hz"

    di = Indexed(_demo()).to_dataframe()
    assert di.index.name == "frequencies_hz" and di.index.tolist() == [10.0, 20.0, 30.0]
    with pytest.raises(ValueError, match="no 1-D entries"):
        DemoData(n=1).to_dataframe()


def test_save_load_round_trip(tmp_path):
    r = _demo()
    r["note"] = object()  # JSON cannot hold it: left out, named in the file
    p = r.save(tmp_path / "demo")
    assert p.suffix == ".npz"
    back = DemoData.load(p)
    assert type(back) is DemoData
    assert list(back) == [k for k in r if k != "note"]
    for k in ("frequencies_hz", "damping_ratio", "exponents"):
        np.testing.assert_array_equal(back[k], r[k])
    assert set(back.signals) == set(r.signals)
    for k, v in r.signals.items():
        np.testing.assert_array_equal(back.signals[k], v)
    assert back.model == "amm" and back.n_dof == 4 and back.success is True
    assert back.message == r.message and back.reduction is None
    assert back.options == {"tol": 1e-8, "harmonics": [3, 5]}
    assert back.labels == r.labels and back.flags == [True, False]
    assert back.wall_time_s == 0.25 and back.multiplier == complex(0.5, -0.25)
    assert ResultStyle.units_of(p)["signals/gear1.angular_velocity"] == "rad/s"
    meta = json.loads(str(np.load(p)["__meta__"]))
    assert meta["metadata"]["not_saved"] == ["note"]
    with pytest.raises(ValueError, match="expected a saved Other"):
        type("Other", (ResultBunch,), {}).load(p)


def test_json_of_a_bunch_is_that_of_the_plain_dict():
    """The command line's JSON edge: the same text for the bunch and the dict it replaces."""
    r = _demo()
    plain = dict(r)
    assert json_ready(r) == json_ready(plain)
    assert type(json_ready(r)) is dict
    assert json_text(r) == json_text(plain)
    small = DemoData(a=1, b=[1.0, 2.0], c={"x": "y"})
    assert json.dumps(small) == json.dumps({"a": 1, "b": [1.0, 2.0], "c": {"x": "y"}})


@dataclass(frozen=True, repr=False)
class DemoFields(ResultFields):
    """A frozen dataclass result in the shared style."""

    UNITS = {"f": "Hz", "amplitude": "m"}

    f: np.ndarray
    amplitude: np.ndarray
    resolution_hz: float
    label: str = "x"


def test_dataclass_result_fields(tmp_path):
    r = DemoFields(np.array([1.0, 2.0]), np.array([0.1, 0.2]), 1.0)
    assert repr(r) == "<DemoFields: resolution_hz=1, label=x, 2 arrays>"
    assert "<code>f</code></td><td>2</td><td>Hz" in r._repr_html_()
    back = DemoFields.load(r.save(tmp_path / "f.npz"))
    assert type(back) is DemoFields and back.resolution_hz == 1.0 and back.label == "x"
    np.testing.assert_array_equal(back.amplitude, r.amplitude)
    with pytest.raises(ValueError, match="lacks the field.*label"):
        DemoFields.load(DemoFields(r.f, r.amplitude, 1.0, object()).save(tmp_path / "g"))


def test_dataclass_result_table():
    pytest.importorskip("pandas")
    df = DemoFields(np.array([1.0, 2.0]), np.array([0.1, 0.2]), 1.0).to_dataframe()
    assert list(df.columns) == ["f", "amplitude"] and df.attrs["units"]["amplitude"] == "m"
