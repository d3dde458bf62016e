"""What one prediction model says about a run: contraction, one-step error, learning gain, trials.

Every model is an object with ``apply(v, n_out)`` (the lifted trial-to-trial
operator P, v -> q~, zero initial state): the LTI coupled loops
(:class:`ctilc_runtime.experiment.validation.CoupledLoop`) and the LTV loop
(:class:`ilc_analysis.prediction.ltv.LtvLoop`) alike.  The law enters as
``update(v, e)`` (``LearningLaw.update`` per joint), exactly as between the
arm's trials.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter

__all__ = ["MODELS", "ModelFigures", "model_figures"]

FloatArray = NDArray[np.float64]
Update = Callable[[FloatArray, FloatArray], FloatArray]

#: The prediction models, least to most faithful.
MODELS = ("lti", "lti_friction", "ltv")


def _rms(x: FloatArray) -> FloatArray:
    return np.sqrt(np.mean(np.asarray(x) ** 2, axis=0))


@dataclass(frozen=True, eq=False)
class ModelFigures:
    """One model's figures on one run (per joint; contractions and errors dimensionless).

    Attributes
    ----------
    model : str
    contraction_predicted : ndarray
        ``|P M v^1| / |P v^1|`` with ``M v = update(v, P v)``.
    one_step_error : ndarray
        ``|d1 - P v^1| / |d1|``, d1 = e^1 - e^0 measured.
    learning_gain : ndarray
        ``|P Q L r1| / |r1|`` on the measured residual r1 = d1 - P v^1 (:mod:`.band`).
    predicted_trials : list of ndarray (n, joints)
        ``e^j = P v^j + d^j``, ``v^{j+1} = update(v^j, e^j)`` driven by the reference records d^j (rad).
    """

    model: str
    contraction_predicted: FloatArray
    one_step_error: FloatArray
    learning_gain: FloatArray
    predicted_trials: list[FloatArray]


def model_figures(model: str, plant: Any, update: Update, *, v1: FloatArray, step1: FloatArray,
                  references: Sequence[FloatArray]) -> ModelFigures:
    """The figures of ``plant`` (module docstring) for the input v^1 and the measured step d1.

    Parameters
    ----------
    model : str
        Its name (one of :data:`MODELS`).
    plant : object with ``apply(v, n_out)``
    update : callable
        ``update(v, e) -> v_next`` for all joints.
    v1 : ndarray, shape (n - advance, joints), keyword-only
        The input of noise-free trial 1.
    step1 : ndarray, shape (n, joints), keyword-only
        e^1 - e^0 of the noise-free trials (rad).
    references : sequence of ndarray (n, joints), keyword-only
        The disturbance records d^j driving the converged-error prediction (rad).
    """
    if model not in MODELS:
        raise InvalidParameter(f"model: expected one of {MODELS}, got {model!r}")
    v1, step1 = np.asarray(v1, dtype=np.float64), np.asarray(step1, dtype=np.float64)
    n_e = step1.shape[0]
    p_v1 = plant.apply(v1, n_e)
    c_pred = _rms(plant.apply(update(v1, p_v1), n_e)) / _rms(p_v1)
    r1 = step1 - p_v1
    eps = _rms(r1) / _rms(step1)
    gain = _rms(plant.apply(update(np.zeros_like(v1), r1), n_e)) / _rms(r1)
    v = np.zeros_like(v1)
    trials = []
    for d in references:
        e = plant.apply(v, n_e) + np.asarray(d)
        trials.append(e)
        v = update(v, e)
    return ModelFigures(model, c_pred, eps, gain, trials)
