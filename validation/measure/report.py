"""Reports of ``identify`` and ``compare``: Markdown text, its HTML (markdown-it-py), figures.

Computation lives in :mod:`.identify` and :mod:`.compare`; this module only formats.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from validation.figures import save

__all__ = ["markdown_table", "to_html", "identify_markdown", "identify_figure", "compare_markdown",
           "compare_figure"]


def _fmt(v, digits: int = 6) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    if isinstance(v, int | np.integer):
        return str(int(v))
    if isinstance(v, float | np.floating):
        if not math.isfinite(v):
            return "n/a"
        return f"{v:.{digits}g}"
    return str(v)


def markdown_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(v) for v in r) + " |")
    return "\n".join(lines)


def to_html(markdown: str, title: str) -> str:
    """A standalone HTML page of a Markdown report (tables enabled)."""
    from markdown_it import MarkdownIt

    body = MarkdownIt("commonmark").enable("table").render(markdown)
    style = ("body{font-family:sans-serif;max-width:70em;margin:2em auto}"
             "table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px}"
             "img{max-width:100%}")
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{title}</title>"
            f"<style>{style}</style></head><body>\n{body}</body></html>\n")


def identify_markdown(res, figure: str | None = None) -> str:
    """The identification report: parameters, targets before/after, identifiability."""
    out = [f"# Identification ({res.quantity} frequencies)", "",
           f"**{'success' if res.success else 'NOT successful'}**: {res.message}", "",
           f"Targets: {len(res.targets)} from `{res.targets.source}`; residual RMS "
           f"{_fmt(res.residual_rms_hz)} Hz ({_fmt(100 * res.residual_rms_rel, 3)} %); "
           f"{res.nfev} model evaluations in {res.outer_iterations} pairing round(s), "
           f"{res.seconds:.1f} s.", "", "## Parameters", "",
           "Uncertainty: one standard uncertainty, linearized, from the residual "
           "(covariance s^2 (J^T J)^-1 of the log-parameters).", ""]
    rows = []
    for p, v, u, ok in zip(res.parameters, res.identified, res.uncertainty, res.identifiable,
                           strict=True):
        rows.append([f"`{p.path}`", p.lower, p.upper, p.start, v, u,
                     100 * (v / p.start - 1), ok])
    out.append(markdown_table(["path", "lower", "upper", "start", "identified",
                               "uncertainty", "change %", "identifiable"], rows))
    out += ["", "## Targets before and after", ""]
    rows = []
    t = res.targets
    for k in range(len(t)):
        mb, ma = res.model_before_hz[k], res.model_after_hz[k]
        fm = t.frequency_hz[k]
        rows.append([t.labels[k], fm, int(res.pairs[k]) + 1 if res.pairs[k] >= 0 else None,
                     mb, 100 * (mb / fm - 1) if math.isfinite(mb) else float("nan"), ma,
                     100 * (ma / fm - 1) if math.isfinite(ma) else float("nan"),
                     None if res.mac is None else float(res.mac[k])])
    out.append(markdown_table(["target", "measured Hz", "model mode", "start Hz", "start err %",
                               "identified Hz", "err %", "MAC"], rows))
    out += ["", "## Identifiability", "",
            "Singular values of the scaled sensitivity matrix J = (df/f) / d ln p: "
            + ", ".join(_fmt(s) for s in res.singular_values) + ".", ""]
    names = [p.path.split(".", 1)[-1] for p in res.parameters]
    out.append(markdown_table(["", *names],
                              [[names[i], *[float(c) for c in res.correlation[i]]]
                               for i in range(len(names))]))
    out += ["", "(parameter correlations)", ""]
    if res.undetermined:
        out.append("Not determined by these targets: "
                   + ", ".join(f"`{p}`" for p in res.undetermined) + ".")
    else:
        out.append("Every parameter is determined by these targets.")
    if figure:
        out += ["", f"![targets and singular values]({figure})"]
    return "\n".join(out) + "\n"


def identify_figure(res, path: Path) -> str:
    """Relative frequency error per target before/after, and the singular values."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt


    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 1]})
    fm = res.targets.frequency_hz
    ok = res.pairs >= 0
    a1.plot(fm[ok], 100 * (res.model_before_hz[ok] / fm[ok] - 1), "o", mfc="none",
            label="start model")
    a1.plot(fm[ok], 100 * (res.model_after_hz[ok] / fm[ok] - 1), "s", label="identified")
    a1.axhline(0, color="k", lw=0.5)
    a1.set_xlabel("measured frequency (Hz)")
    a1.set_ylabel("model - measured (%)")
    a1.set_title("paired targets")
    a1.legend()
    a2.semilogy(np.arange(1, res.singular_values.size + 1), res.singular_values, "o-")
    a2.set_xlabel("index")
    a2.set_xticks(np.arange(1, res.singular_values.size + 1))
    a2.set_ylabel("singular value of J (1)")
    a2.set_title("identifiability")
    fig.tight_layout()
    return save(fig, path)


def compare_markdown(res, figures: dict | None = None) -> str:
    """The comparison report: per channel the peak table and the missed lines."""
    out = ["# Measurement against prediction", "", f"{res.message}.", "",
           f"Prediction: {res.prediction}.", "",
           "A peak is explained by the nearest predicted line within two bins (+1e-4 f) for "
           "mesh and forced lines, within max(2 bins, 1 %) for basis and sideband lines. "
           "Amplitude ratios (measured / predicted, dB) are given for mesh and forced lines "
           "only: free lines have no stationary amplitude.", ""]
    for name, c in res.channels.items():
        out += [f"## {name} ({c.sensor}, {c.unit})", "", c.psd.describe() + "."
                + (" **Clipped channel.**" if c.clipped else ""), ""]
        rows = [[p["frequency_hz"], p["amplitude"], p["shape"],
                 "yes" if p["explained"] else "**NO**", p["origin"],
                 p["frequency_error_hz"], p["amplitude_ratio_db"]] for p in c.peaks]
        out.append(markdown_table(["f (Hz)", f"amplitude ({c.unit})", "peak", "explained",
                                   "origin", "f error (Hz)", "ratio (dB)"], rows))
        out += ["", "Strong predicted lines not seen:", ""]
        if c.missed_lines:
            out.append(markdown_table(
                ["f (Hz)", f"predicted ({c.unit})", f"measured there ({c.unit})", "origin"],
                [[m["frequency_hz"], m["amplitude"], m["measured_amplitude"], m["origin"]]
                 for m in c.missed_lines]))
        else:
            out.append("none.")
        if figures and name in figures:
            out += ["", f"![{name}]({figures[name]})"]
        out.append("")
    return "\n".join(out)


def compare_figure(c, path: Path, prediction: str = "") -> str:
    """Measured amplitude spectrum with predicted lines and explained/unexplained peaks."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt


    fig, ax = plt.subplots(figsize=(11, 4.5))
    p = c.psd
    fmax = max([ln.frequency_hz for ln in c.lines] + [pk["frequency_hz"] for pk in c.peaks]
               + [p.f[-1] * 0.05])
    sel = p.f <= 1.05 * fmax
    ax.semilogy(p.f[sel], p.amplitude[sel], color="0.5", lw=0.8,
                label=f"measured, {p.resolution_hz:g} Hz resolution")
    amp = p.amplitude[sel][1:]
    top = float(np.max(amp)) if amp.size else 1.0
    floor = float(np.percentile(amp, 5)) if amp.size else 1e-12
    styles = {"mesh": ("C0", "mesh line"), "forced": ("C2", "forced line"),
              "basis": ("C1", "basis mode"), "sideband": ("C4", "sideband")}
    done = set()
    for ln in c.lines:
        col, lab = styles.get(ln.kind, ("C7", ln.kind))
        has = math.isfinite(ln.amplitude) and ln.amplitude > 0 and ln.kind in ("mesh",
                                                                                "forced")
        y = ln.amplitude if has else top * 2
        ax.vlines(ln.frequency_hz, floor, y, color=col, lw=0.8, alpha=0.7,
                  label=None if lab in done else f"predicted {lab}"
                  + ("" if has else " (frequency only)"))
        done.add(lab)
    ex = [pk for pk in c.peaks if pk["explained"]]
    un = [pk for pk in c.peaks if not pk["explained"]]
    if ex:
        ax.plot([q["frequency_hz"] for q in ex], [q["amplitude"] for q in ex], "o", mfc="none",
                color="g", label="measured peak, explained")
    if un:
        ax.plot([q["frequency_hz"] for q in un], [q["amplitude"] for q in un], "x", color="r",
                ms=9, mew=2, label="measured peak, UNEXPLAINED")
    ax.set_xlim(0, 1.05 * fmax)
    ax.set_ylim(floor / 3, top * 6)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"amplitude ({c.unit})")
    ax.set_title(f"{c.name}: {c.sensor}")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    return save(fig, path)
