"""Figures (matplotlib, Agg backend): computation lives elsewhere, these only draw.

matplotlib is imported when the first figure is drawn (:func:`pyplot`), not with this
module: the command line's start-up does not pay for it.
"""

from __future__ import annotations

import io
import sys
import textwrap
from pathlib import Path

import numpy as np

from validation.common.io import write_bytes_atomic

__all__ = ["pyplot", "save", "spectra_figure", "grouped_spectra_figure"]


def pyplot():
    """``matplotlib.pyplot`` with the non-interactive Agg backend (imported on first use).

    The backend is chosen only before pyplot's first import: a backend already in use is
    kept (switching would close its open figures).

    Returns
    -------
    module
        ``matplotlib.pyplot``.
    """
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: Path) -> str:
    """Save a figure atomically as PNG (150 dpi) and close it; returns the file name."""
    plt = pyplot()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150, bbox_inches="tight")
    plt.close(fig)
    write_bytes_atomic(Path(path), buf.getvalue())
    return Path(path).name


def spectra_figure(specs: dict, path: Path, title: str = "", max_panels: int = 6,
                   fmax: float | None = None, marks=None) -> str:
    """Amplitude spectra (log scale) of up to ``max_panels`` signals.

    ``marks``: optional dict label -> frequencies (Hz) drawn as vertical lines.
    """
    plt = pyplot()
    keys = list(specs)[:max_panels]
    fig, axes = plt.subplots(len(keys), 1, figsize=(8, 1.9 * len(keys) + 0.6), sharex=True,
                             squeeze=False)
    for ax, k in zip(axes[:, 0], keys, strict=True):
        s = specs[k]
        ax.semilogy(s.f, np.maximum(s.amplitude, 1e-30), lw=0.7, color="k")
        ax.set_ylabel(k, fontsize=7)
        for j, (label, freqs) in enumerate((marks or {}).items()):
            for f in freqs:
                ax.axvline(f, color=f"C{j}", lw=0.6, alpha=0.6,
                           label=label if f == freqs[0] else None)
        top = s.amplitude.max()
        ax.set_ylim(top * 1e-6, top * 3)
    axes[-1, 0].set_xlabel("frequency (Hz)")
    axes[-1, 0].set_xlim(0, fmax if fmax else keys and specs[keys[0]].f[-1])
    if marks:
        axes[0, 0].legend(fontsize=7, loc="upper right")
    if title:
        fig.suptitle(title, fontsize=9)
    return save(fig, path)


def grouped_spectra_figure(specs: dict, path: Path, groups, left_out=(), marks=None,
                           notes=(), title: str = "", fmax: float | None = None) -> str:
    """Amplitude spectra, one panel per signal group (all its signals overlaid).

    ``groups``: ``[(title, unit, names)]`` (:func:`validation.spectrum.marks.group_signals`);
    ``left_out``: signal names not drawn (listed under the figure); ``marks``: as returned
    by :func:`validation.spectrum.marks.predicted_lines`; ``notes``: warnings printed in
    red under the title.
    """
    plt = pyplot()
    import matplotlib.lines as mlines

    marks = marks or {}
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 2.0 * len(groups) + 1.6),
                             sharex=True, squeeze=False, layout="constrained")
    f_all = next(iter(specs.values())).f
    fmax = fmax or float(f_all[-1])
    mesh_marks = marks.get("mesh harmonics", [])
    mesh_names = list(dict.fromkeys(label.rsplit(" ", 1)[0] for _, label in mesh_marks))
    styles = {"1x": "-", "2x": "--", "3x": ":"}

    def mesh_style(label):
        name, h = label.rsplit(" ", 1)
        return f"C{3 + mesh_names.index(name)}", styles.get(h, "-.")

    side = marks.get("sidebands |f_k +- f_mesh|", [])
    for ax, (gtitle, unit, names) in zip(axes[:, 0], groups, strict=True):
        top = 0.0
        for i, k in enumerate(names):
            s = specs[k]
            ax.semilogy(s.f, np.maximum(s.amplitude, 1e-30), lw=0.6, color=f"C{i % 10}"
                        if i < 3 else f"C{(i + 3) % 10}", label=k)
            band = (s.f >= 2 * s.resolution_hz) & (s.f <= fmax)
            top = max(top, float(s.amplitude[band].max()) if band.any() else 0.0)
        if top > 0:
            ax.set_ylim(top * 1e-5, top * 5)
        ax.set_ylabel(f"amplitude ({unit})", fontsize=8)
        ax.set_title(gtitle, fontsize=8, loc="left", pad=2)
        ax.legend(fontsize=5.5, loc="upper right", ncol=2 if len(names) <= 6 else 4,
                  framealpha=0.7)
        for f, label in mesh_marks:
            color, ls = mesh_style(label)
            ax.axvline(f, color=color, lw=0.9, ls=ls, alpha=0.85)
        for f in marks.get("basis frequencies", []):
            ax.axvline(f, color="0.45", lw=0.6, ls=":")
        if side and top > 0:
            ax.plot(side, np.full(len(side), top * 3), "v", ms=3, color="C2", ls="none")
        ax.grid(True, which="major", alpha=0.25)
    handles = [mlines.Line2D([], [], color=mesh_style(label)[0], ls=mesh_style(label)[1],
                             label=f"{label} = {f:.1f} Hz") for f, label in mesh_marks]
    if marks.get("basis frequencies"):
        handles.append(mlines.Line2D([], [], color="0.45", ls=":", label="basis frequencies "
                                     "f_k (AMM, mean stiffness)"))
    if side:
        handles.append(mlines.Line2D([], [], color="C2", marker="v", ls="none",
                                     label="sidebands |f_k +- f_mesh|"))
    if handles:
        fig.legend(handles=handles, fontsize=6.5, loc="outside lower center", ncol=4,
                   frameon=False, title="marked: predicted lines", title_fontsize=7)
    foot = ("all signals shown" if not left_out else
            f"not shown ({len(left_out)}): {', '.join(left_out)}")
    axes[-1, 0].set_xlabel("frequency (Hz)\n" + textwrap.fill(foot, 160), fontsize=8)
    axes[-1, 0].set_xlim(0, fmax)
    head = [title] if title else []
    head += [textwrap.fill(f"WARNING: {n}", 130) for n in notes]
    if head:
        fig.suptitle("\n".join(head), fontsize=8, color="C3" if notes else "k")
    return save(fig, path)
