"""HTML report next to the Markdown one (figures embedded); one JSON converter."""

import base64
import json
import warnings

import numpy as np
import pytest

from models import testbed
from validation.common.jsonify import json_ready
from validation.suite.cases.base import CaseResult, Check
from validation.suite.report import write_report
from validation.suite.run import SuiteResult


def _png(path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 1.5))
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel("time (s)")
    ax.set_ylabel("x (m)")
    fig.savefig(path)
    plt.close(fig)
    return path.read_bytes()


def test_html_report_with_embedded_figures(tmp_path):
    png = _png(tmp_path / "v9_fig.png")
    check = Check("fit", False, "error <= 1e-3",
                  {"max_error": np.float64(2e-3), "undetermined": float("nan"),
                   "curve": np.array([1.0, np.inf])}, ("v9_fig.png",))
    case = CaseResult("V9", "V9: a made-up case", (check,), figures=("v9_fig.png",),
                      notes="A note with **bold** text.",
                      tables=(("A table", ["a", "b"], [[1, "x|y"]]),), wall_time_s=1.0)
    res = SuiteResult((case,), tmp_path, 1.0, quick=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        write_report(res, testbed())
    html = (tmp_path / "report.html").read_text()
    md = (tmp_path / "report.md").read_text()
    assert "![v9_fig.png](v9_fig.png)" in md
    assert html.startswith("<!DOCTYPE html>") and "<table>" in html
    assert "<strong>bold</strong>" in html and "V9: a made-up case" in html
    # the figure is inside the page, byte for byte
    data = html.split('src="data:image/png;base64,', 1)[1].split('"', 1)[0]
    assert base64.b64decode(data) == png
    # summary.json: NaN and inf as null, each place and the reason listed
    summary = json.loads((tmp_path / "summary.json").read_text())
    c = summary["checks"][0]
    assert c["values"]["undetermined"] is None and c["values"]["curve"] == [1.0, None]
    assert sorted(c["non_finite"]) == ["values.curve[1]", "values.undetermined"]
    assert "not determined" in c["non_finite_note"]


def test_json_ready_converts_and_lists_non_finite():
    d = json_ready({"a": np.arange(2), "z": np.complex128(1 + 2j), "n": np.float32(np.nan),
                    "t": (np.int64(3), np.bool_(True))})
    assert d["a"] == [0, 1] and d["z"] == [1.0, 2.0] and d["t"] == [3, True]
    assert d["n"] is None and d["non_finite"] == ["n"]
    with pytest.raises(TypeError, match="cannot store a object"):
        json_ready({"bad": object()})


def test_simulate_spectra_groups_marks_and_resolution_warning(tmp_path):
    """A 20 ms run: 10 ms analysed, 100 Hz bins cannot separate shaft orders (slowest
    shaft 8.55 Hz needs 2 / 8.55 = 0.234 s): the warning is raised and stored; every
    signal is in a group with a unit; mesh harmonics are teeth x shaft speed."""
    from models.gears.geometry import shaft_speeds_hz
    from validation.analyses import simulate_to_dir
    from validation.spectrum.marks import (
        SpectrumResolutionWarning,
        group_signals,
        predicted_lines,
        resolution_note,
    )

    gb = testbed()
    with pytest.warns(SpectrumResolutionWarning, match="cannot resolve lines one shaft"):
        simulate_to_dir(gb, duration=0.02, out=tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["warnings"] and "0.234 s" in summary["warnings"][0]
    assert (tmp_path / "spectra.png").stat().st_size > 50000
    groups, left = group_signals(summary["signals"])
    assert not left and sum(len(g[2]) for g in groups) == len(summary["signals"])
    assert {g[1] for g in groups} == {"rad/s", "m", "N"}
    slowest = min(shaft_speeds_hz(gb).values())
    assert resolution_note(gb, 2.0 / slowest * 1.001) is None
    assert resolution_note(gb, 2.0 / slowest * 0.999) is not None
    marks = predicted_lines(gb, 2000.0)
    f_in = shaft_speeds_hz(gb)["input"]
    assert any(abs(f - 32 * f_in) < 1e-9 and lab == "stage1 1x"
               for f, lab in marks["mesh harmonics"])
    assert all(0 < f <= 2000 for f in marks["basis frequencies"])
