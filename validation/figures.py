"""Figures (matplotlib, Agg backend): computation lives elsewhere, these only draw."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["save", "spectra_figure"]


def save(fig, path: Path) -> str:
    """Save a figure atomically as PNG (150 dpi) and close it; returns the file name."""
    import io

    from .io import write_bytes_atomic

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
