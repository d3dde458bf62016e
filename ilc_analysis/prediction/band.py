"""The band around a predicted contraction, derived from the model's one-step error.

Derivation
----------
Noise-free trials 0, 1, 2 of an ILC run with a linear law
``update(v, e) = Q (v - L e)`` and v^0 = 0.  Write the measured trial
differences d1 = e^1 - e^0, d2 = e^2 - e^1 and c_meas = |d2| / |d1| (RMS
over the trial, per joint).  The law is linear, so exactly

    v^2 - v^1 = Q (v^1 - L d1).

A model P^ predicts d1^ = P^ v^1, its residual r1 = d1 - P^ v^1 is measured,
eps = |r1| / |d1| is the model's one-step error, and the prediction is
c_pred = |P^ M^ v^1| / |P^ v^1| with M^ v = Q (v - L P^ v).  Then

    v^2 - v^1 = M^ v^1 - Q L r1,
    d2 = P (v^2 - v^1) = P^ M^ v^1 + (P - P^) M^ v^1 - P Q L r1          (P: the arm),

and, with |d1| - |P^ v^1| <= |r1| (triangle inequality),

    |c_meas - c_pred| <= |(P - P^) M^ v^1| / |d1| + |P Q L r1| / |d1| + eps c_pred.

Two of the terms are the one-step error acting again:

* the model's error on the second input, ``|(P - P^) M^ v^1| ~ eps |P M^ v^1|
  ~ eps c_pred |d1|`` -- ASSUMED: the model's relative error on the second
  trial's input (the same kind of signal, one learning step later) is the
  one it has on the first;
* the first step's residual, learned by the law and applied again:
  ``|P Q L r1| ~ g eps |d1|`` with the learning gain ``g = |P^ Q L r1| / |r1|``
  (first order: P^ for P), computed on the measured r1.  For a plant
  inversion L ~ P^-1 below Q's cutoff, g is the part of r1 that Q passes
  (about 1): the model error ADDS to the contraction, it does not scale it.

So, to first order in eps,

    |c_meas - c_pred| <= abs_tol + eps (2 c_pred + g),

where ``abs_tol`` is the residual a frictionless arm leaves (integrator and
encoder quantization, 0.001-0.011 measured; tests/test_runtime_experiment.py).
Nothing else widens it.  eps is capped at ``rel_tol / 2`` (the configured
``validation.contraction_rel_tol``, at most 0.3: the band never assumes an
error above 15 %); above :data:`ctilc_runtime.experiment.validation.MODEL_ERROR_LIMIT`
the linear model does not describe the trial and the verdict is
``inconclusive`` anyway.

Which eps and g
    The band bounds what the measurement can tell apart, so every prediction
    checked on a trial (the default model's, the other models', the
    alternatives') gets the band of the MOST faithful model's residual on that
    trial (the default model).  A wrong model is then rejected when its
    prediction is further from the measurement than the arm's own
    unmodelled behaviour can explain (tests/test_prediction_band.py);
    whether a model describes the trial at all is its OWN one-step error
    (``inconclusive``).

The old band 0.01 + 0.3 c_pred is the eps c_pred part alone (with eps ~ 0.15
twice): it ignored g eps, which is what refuted joint 2 (c_pred 0.01-0.1,
eps 0.06-0.15) at most campaign points.
"""

from __future__ import annotations

import math

__all__ = ["contraction_band", "BAND_FORMULA", "VERDICTS", "MODEL_ERROR_LIMIT", "verdict_of"]

#: The three verdicts of a joint.
VERDICTS = ("validated", "refuted", "inconclusive")
#: Largest one-step model error for which the contraction band is derived (beyond it: ``inconclusive``).
MODEL_ERROR_LIMIT = 0.13

#: The band as printed in reports.
BAND_FORMULA = "abs_tol + eps (2 c_pred + g)"


def contraction_band(c_pred: float, *, one_step_error: float, learning_gain: float, abs_tol: float,
                     rel_tol: float) -> float:
    """Half-width of the band around ``c_pred`` (module docstring); NaN inputs give NaN (a failed check).

    Parameters
    ----------
    c_pred : float
        Predicted contraction (dimensionless).
    one_step_error : float, keyword-only
        eps of the reference model on this trial (dimensionless).
    learning_gain : float, keyword-only
        g of the reference model on this trial (dimensionless).
    abs_tol : float, keyword-only
        Absolute floor (dimensionless).
    rel_tol : float, keyword-only
        eps is taken as at most ``rel_tol / 2``.

    Examples
    --------
    >>> round(contraction_band(0.1, one_step_error=0.02, learning_gain=0.8, abs_tol=0.01, rel_tol=0.3), 6)
    0.03
    """
    eps = min(float(one_step_error), 0.5 * float(rel_tol)) if math.isfinite(one_step_error) else float("nan")
    return float(abs_tol + eps * (2.0 * abs(float(c_pred)) + abs(float(learning_gain))))


def verdict_of(*, contraction_ok: bool, converged_ok: bool, model_error: float) -> str:
    """``refuted`` when the converged RMS leaves its band; else ``inconclusive`` when the one-step model
    error exceeds :data:`MODEL_ERROR_LIMIT` (or is not finite: the contraction band is derived only
    within it, :mod:`ilc_analysis.prediction.band`); else ``refuted`` when the contraction leaves its
    band; else ``validated``."""
    if not converged_ok:
        return "refuted"
    if not (math.isfinite(float(model_error)) and model_error <= MODEL_ERROR_LIMIT):
        return "inconclusive"
    return "validated" if contraction_ok else "refuted"
