"""The lumped planetary stage as the identify machinery reads a model
(:func:`validation.measure.identify.identify` builds it for a stand-alone stage): the mean
matrices of :func:`models.core.planetary_ltp.planetary_ltp`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.core.planetary_ltp import planetary_ltp

__all__ = ["StageMatrices", "stage_fit_model"]


@dataclass(frozen=True, eq=False)
class StageMatrices:
    """The lumped stage's mean matrices (what identify reads of a model): ``M``, ``K_mean``,
    ``C`` (n, n; kg, N/m, N s/m on the Lin & Parker coordinates)."""

    M: np.ndarray
    K_mean: np.ndarray
    C: np.ndarray

    @property
    def n(self) -> int:
        return int(self.M.shape[0])


def stage_fit_model(gb) -> StageMatrices:
    """The :class:`StageMatrices` of the description's stand-alone stage (the mean matrices do
    not depend on the mesh frequency: 1 Hz is passed)."""
    m = planetary_ltp(gb.planetary[0], 1.0)
    return StageMatrices(np.asarray(m.M), np.asarray(m.K_mean), np.asarray(m.C))
