"""Planetary models as the identify machinery reads a model
(:func:`validation.measure.identify.identify` builds them for planetary descriptions): the
mean matrices of the lumped stand-alone stage (:func:`models.core.planetary_ltp.planetary_ltp`)
or of the stage joined to parallel stages (:func:`models.core.planetary_chain.planetary_chain`,
the motor as ``motor.drive`` says or free)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from models.core.planetary_chain import planetary_chain
from models.core.planetary_ltp import planetary_ltp

__all__ = ["StageMatrices", "stage_fit_model", "planetary_fit_model"]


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


def planetary_fit_model(gb, free_drive: bool = False):
    """The mean model of a planetary description: :func:`stage_fit_model` for a stand-alone
    stage, the joined :class:`~models.core.planetary_chain.PlanetaryChain` (``M``, ``C``,
    ``K_mean``; default Ritz bases; ``free_drive``: the motor's rotation free) for a stage
    joined to parallel stages."""
    if not gb.meshes:
        return stage_fit_model(gb)
    if free_drive:
        gb = dataclasses.replace(gb, motor=dataclasses.replace(gb.motor, drive="torque"))
    return planetary_chain(gb)
