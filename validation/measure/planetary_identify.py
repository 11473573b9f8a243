"""``gearbox-floquet identify`` on a planetary description (a stand-alone stage, or a stage
joined to parallel stages): its parameters fitted to measured natural frequencies with the
identify machinery (:func:`validation.measure.identify.identify`: log-parameter trust-region
fit, analytic eigenvalue sensitivities, the joint pairing, the linearized uncertainty).

Model: the lumped Lin & Parker (1999) stage at mean mesh stiffness
(:func:`validation.measure.planetary_fit_model.stage_fit_model`: ``M``, ``K_mean`` and, for
``--quantity damped``, ``C`` with the stage's dampers), the matrices of ``modes`` on the stage
(the rigid-body mode of a free sun / carrier left out).  A stage joined to parallel stages: the
joined model of ``modes`` on it (:func:`models.core.planetary_chain.planetary_chain`, the
motor as ``motor.drive`` says; paths of the parallel stages too, e.g.
``bearings.ims-a.stiffness_y``).  Parameters are description paths such as
``planetary[0].planet.bearing_stiffness``, ``planetary[0].sun_mesh.mean``,
``planetary[0].ring.support_stiffness``.  A translational pair (two modes at one frequency) is
one measured frequency; a parameter that keeps the stage's cyclic symmetry keeps the pair
together, so its sensitivity is the pair's.

Verdict: identify's (converged, every parameter identifiable, the pairing settled, more pairs
than parameters) and three checks more, because the stage's model is the whole prediction:
every target paired with a mode (none left out as an outlier), no parameter at a bound (the
optimum is inside the stated range), and the relative residual RMS within
:data:`CONSISTENT` times ``max(precision, model_error)`` (the targets' stated precision; a
model that cannot reach the targets - another planet count, other teeth - fails).

Refused in one line: ``--quantity floquet`` (the stage's Floquet basis frequencies are not in
the fit's model), targets with mode-shape columns (no sensor rows on the lumped stage), a
measurement description as targets (its channels name the shafts' sensors; give the
frequencies as ``modes.csv`` / ``modes --json``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from validation.measure.identify import IdentifyError, identify

__all__ = ["planetary_identify", "CONSISTENT", "PRECISION"]

#: relative frequency precision of the targets assumed by the verdict (identify's default)
PRECISION = 1e-3
#: largest relative residual RMS over ``max(precision, model_error)`` of a consistent fit
CONSISTENT = 3.0
#: the model line of the message
MODEL_NOTE = ("model: the lumped planetary stage at mean mesh stiffness (Lin & Parker 1999), "
              "the description's shafts, motor and load not coupled to it")


def planetary_identify(gb, params, targets, *, quantity: str = "natural",
                       model_error: float = 0.0, precision: float = PRECISION, **options):
    """:func:`validation.measure.identify.identify` on the stage with the checks of the
    module docstring.

    Parameters
    ----------
    gb : Gearbox
        One planetary stage, alone or joined to parallel stages.
    params : sequence of Parameter
    targets : Targets
        Frequencies only (no mode shapes).
    quantity : {"natural", "damped"}
    model_error, precision : float
        As :func:`~validation.measure.identify.identify`.
    **options
        Passed to :func:`~validation.measure.identify.identify`.

    Returns
    -------
    IdentifyResult
        ``extra["checks"]``: name -> (passed, criterion); ``success`` also requires them.
    """
    if quantity not in ("natural", "damped"):
        raise IdentifyError(f"--quantity = {quantity!r}: expected 'natural' or 'damped' for a "
                            "planetary stage (its Floquet basis frequencies are not in the fit)")
    if targets.shapes is not None:
        raise IdentifyError(f"--targets {targets.source}: mode-shape columns "
                            f"{', '.join(targets.sensors)}: expected frequencies only for a "
                            "planetary stage (no sensor rows on the lumped stage)")
    res = identify(gb, params, targets, quantity=quantity, model_error=model_error,
                   precision=precision, **options)
    at_bound = list(res.extra.get("at_bound", []))
    unpaired = [res.targets.labels[k] for k in np.flatnonzero(np.asarray(res.pairs) < 0)]
    limit = CONSISTENT * max(precision, model_error)
    checks = {
        "converged": (bool(res.success), "identify's verdict: converged, identifiable, "
                      "settled, more pairs than parameters"),
        "all_targets_paired": (not unpaired, "every target paired with a mode of the model"
                               + (f" (left out: {', '.join(unpaired[:6])})" if unpaired
                                  else "")),
        "inside_bounds": (not at_bound, "no parameter at a bound"
                          + (f" (at a bound: {', '.join(at_bound)})" if at_bound else "")),
        "consistent_residual": (bool(res.residual_rms_rel <= limit),
                                f"relative residual RMS {res.residual_rms_rel:.3g} (limit "
                                f"{CONSISTENT:g} x {max(precision, model_error):g} = "
                                f"{limit:.3g})"),
    }
    ok = all(v[0] for v in checks.values())
    failed = [v[1] for k, v in checks.items() if not v[0] and k != "converged"]
    note = res.extra.get("motor_note")
    msg = res.message.replace(f"model: {note}", MODEL_NOTE) if note and not gb.meshes else \
        res.message
    msg = msg + ("; planetary model: FAILED: " + "; ".join(failed) if failed else
                 "; planetary model: every target paired, inside the bounds, residual "
                 "consistent")
    return dataclasses.replace(res, success=ok, message=msg,
                               extra=dict(res.extra, checks=checks))
