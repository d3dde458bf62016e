"""Validated runs: what the analysis predicts for the arm against what the arm did.

The plant the ILC drives
------------------------
Per joint it is the sampled PD + DOB loop of
:func:`ilc_analysis.dob.sampled_loop.sampled_loop` from v (u_ILC or r) to q~.  On the
arm, computed torque with the nominal model turns the commanded
accelerations a into q'' = M(q)^-1 M0(q) a, so the six loops are coupled by
W = M^-1 M0 (:func:`coupling_matrix`); joint i alone sees the inertia ratio
``alpha_i = 1 / W_ii`` (:func:`inertia_ratio`).  With the default 2 kg
payload unknown to the model, W has off-diagonal entries up to 0.8 (joint 1
drives joint 4), and the per-joint loops alone under-predict the
contraction of joints 2, 4 and 5 by up to 0.16.  The prediction therefore
uses :class:`CoupledLoop`: the same six sampled loops
(:func:`ilc_analysis.dob.sampled_loop.loop_factor`), each plant driven by
``sum_j W_ij v_a,j`` with W at q_d(0) (taking W along the trajectory instead
changes the predictions by < 0.004).  The per-joint (``*_siso``) figures and
the certified ||Q (1 - z L P)||_inf of the analysis are reported beside it.

Contraction (noise-free trials 0, 1, 2: the repetitive disturbance only)
    measured  c = ||e^2 - e^1|| / ||e^1 - e^0||          (RMS over the trial)
    predicted c = ||P M v^1|| / ||P v^1||

with M v = Q (v - K P v) the trial-to-trial operator of the laws and
v^1 = law.update(0, e^0) the input the arm really received in trial 1.
Without noise the linear model says e^1 - e^0 = P v^1 and
e^2 - e^1 = P (v^2 - v^1) = P M v^1, so both ratios measure the same
operator on the same signal.  With the non-repetitive disturbance,
e^2 - e^1 also holds the trial-to-trial change of the noise and of what the
law learned from it; on this arm that change is larger than P M v^1 (the
noisy ratio is 0.25-0.5 against 0.04-0.23), so a noisy ratio would measure
the noise.  It is reported too (``noisy_contraction``, with its own
prediction), and the two agree to ~0.02.

Converged error (the noisy trials)
    predicted: the linear recursion e_p^j = P v_p^j + d^j,
    v_p^{j+1} = law.update(v_p^j, e_p^j), driven by d^j = the error of CT+DOB
    (no ILC) in trial j -- the same seeded disturbance realization as ILC
    trial j, measured in a run that never saw the ILC.  Compared with the
    measured ILC error of the last trial (RMS per joint).  Reported beside it:
    the repetitive e_inf of the coupled loop (noise-free record) and the
    floor = RMS of the non-repetitive part of the CT+DOB error (noisy minus
    noise-free record: the response to the non-repetitive disturbance alone,
    which no ILC removes), and converged RMS / floor.

Prediction models (since 0.2; :mod:`ctilc_runtime.experiment.run_predictions`)
    ``lti`` (the coupled loop above), ``lti_friction`` (the same with the
    arm's viscous damping) and ``ltv`` (the whole closed loop linearized along
    the run's noise-free trial 0).  Every prediction is made by each model
    (``models`` in the JSON); the most faithful one available is the default
    (``model``): its figures are ``contraction_predicted``, ``verdict``, ...

Tolerances (why)
----------------
* contraction: ``|c_meas - c_pred| <= abs_tol + eps (2 c_pred + g)``
  (:mod:`ilc_analysis.prediction.band` derives it): eps is the default
  model's one-step error on this trial, g = |P Q L r1| / |r1| how much of
  its residual the law learns back.  abs_tol (0.01, at most
  :data:`MAX_ABS_TOL`) is the friction-free residual (integrator and
  quantization, 0.001-0.011 measured, tests/test_runtime_experiment.py);
  eps is capped at ``contraction_rel_tol / 2`` (at most :data:`MAX_REL_TOL`
  / 2 = 0.15).  The same band (the default model's eps and g) checks every
  model and alternative on the trial.  A wrong sign, advance or plant
  changes c by O(1), a wrong inertia ratio or coupling by a factor 2-6 on
  joints 2, 4, 5 -- far beyond it (tests/test_prediction_band.py).
* one-step model error: at most :data:`MODEL_ERROR_LIMIT` = 0.13, the range
  of eps where the first-order band holds.  Beyond it the linear model does
  not describe the trial: the contraction is neither evidence for nor
  against it (``inconclusive``).  The ltv model leaves 1-3.5 % at the
  defaults (lti 3-13 %: Coulomb friction is a stick-slip constraint, which
  only the trajectory-local linearization carries).
* converged RMS: ``|rms_meas - rms_pred| <= converged_tol * learned`` (20 %),
  ``learned`` = predicted RMS change the ILC makes (last trial minus trial
  0).  Most of the converged error is what no ILC touches (the part of the
  disturbance above Q's cutoff and the noise floor); both the model and the
  arm carry it identically.  What the model can get wrong is the learned
  correction, by about its one-step error (observed up to 16 % of
  ``learned``).  The prediction is driven by the same noise realization
  (seeded by the trial index) as the arm.

Verdicts (per joint, ILC type and model; :func:`verdict_of`)

* ``refuted``: the converged RMS lies outside its band, or (with the
  one-step error within the limit) the measured contraction outside the
  band: the prediction is wrong;
* ``inconclusive``: the one-step model error exceeds :data:`MODEL_ERROR_LIMIT`
  (or a figure is not finite): no band is derived there;
* ``validated``: both agree and the model describes the trial response.

Only ``validated`` passes (fail closed).

Alternatives the measurement must tell apart (:func:`alternatives`)

* ``siso``: the per-joint sampled loops at the arm's alpha_i, no coupling;
* ``alpha_1``: the analysis's sampled loop at inertia ratio 1 (no mismatch);
* ``one_iteration``: the nominal claim "convergence in one iteration", c = 0;
* ``lti``: today's coupled model, when the default is another one.

Each is ``rejected`` on a joint when the measured contraction lies outside
the band around that alternative's prediction.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import LearningLaw, convergence, lti_filter
from ilc_analysis.ilc.laws import update_joints
from ilc_analysis.ilc.lifted import lifted_operator
from ilc_analysis.dob.sampled_loop import loop_factor
from ilc_analysis.systems.lti import Lti
from ilc_analysis.prediction.band import BAND_FORMULA, MODEL_ERROR_LIMIT, VERDICTS, verdict_of

from ctilc_runtime.experiment.coupled_model import (CoupledLoop, _dobs, _input_name, coupled_loop, coupling_matrix,
                                                    inertia_ratio, rms, siso_plants)
from ctilc_runtime.experiment.run_predictions import band_of, model_entry, model_set_figures
from ctilc_runtime.sim.controller import ControllerSettings

__all__ = ["coupling_matrix", "inertia_ratio", "siso_plants", "CoupledLoop", "coupled_loop", "JointValidation",
           "Validation", "validate", "contraction_measured", "contraction_siso", "contraction_coupled",
           "predicted_trials", "converged_error", "sampling_floor", "rms", "VERDICTS", "MODEL_ERROR_LIMIT",
           "MAX_ABS_TOL", "MAX_REL_TOL", "contraction_band", "verdict_of", "alternatives"]

FloatArray = NDArray[np.float64]

#: The widest contraction band any configuration may ask for: MAX_ABS_TOL + MAX_REL_TOL * c_pred.
MAX_ABS_TOL = 0.01
MAX_REL_TOL = 0.3


def sampling_floor(controller: ControllerSettings, q_rad: FloatArray, qd_rad_s: FloatArray,
                   qdd_rad_s2: FloatArray) -> FloatArray:
    """Predicted error q~[k] (rad) of the loop on an EXACT model without disturbance.

    With M0 = M and no disturbance, computed torque gives exactly the held
    acceleration ``q''(t) = q''_d[k-D] + v[k-D]`` over period k (D the delay),
    so the error states obey, exactly,

        q~[k+1]  = q~[k] + T q~'[k] - T^2/2 v[k-D] + (q_d[k+1] - q_d[k] - T q'_d[k] - T^2/2 q''_d[k-D])
        q~'[k+1] = q~'[k]           - T v[k-D]     + (q'_d[k+1] - q'_d[k] - T q''_d[k-D]),

    i.e. the sampled loop of :func:`ilc_analysis.dob.sampled_loop.loop_factor` (alpha = 1)
    driven, in its two plant states, by what the held feed-forward misses of
    the desired motion over each period.  That is the floor computed torque
    reaches with a perfect model: set by sampling and delay, not by the model.

    Parameters
    ----------
    controller : ControllerSettings
    q_rad, qd_rad_s, qdd_rad_s2 : ndarray, shape (n, 6)
        Desired trajectory at the samples (starting at rest).
    """
    q, qd, qdd = (np.asarray(x, dtype=np.float64) for x in (q_rad, qd_rad_s, qdd_rad_s2))
    t, n, delay = controller.dt_s, q.shape[0], controller.delay_samples
    qdd_held = np.vstack([np.zeros((delay, q.shape[1])), qdd])[:n]
    w_pos, w_vel = np.zeros_like(q), np.zeros_like(q)
    w_pos[:-1] = q[1:] - q[:-1] - t * qd[:-1] - 0.5 * t * t * qdd_held[:-1]
    w_vel[:-1] = qd[1:] - qd[:-1] - t * qdd_held[:-1]
    out = np.empty_like(q)
    for i, (g, dob) in enumerate(zip(controller.gains, _dobs(controller))):
        fac = loop_factor(g, dob, dt_s=t, delay_samples=delay)
        a, c = fac.a(1.0), fac.c[0]
        x = np.zeros(a.shape[0])
        for k in range(n):
            out[k, i] = c @ x
            x = a @ x
            x[0] += w_pos[k, i]
            x[1] += w_vel[k, i]
    return out


def _advance(laws: Sequence[LearningLaw]) -> int:
    adv = {law.advance for law in laws}
    if len(adv) != 1:
        raise InvalidParameter(f"laws: expected the same advance on every joint, got {sorted(adv)}")
    return adv.pop()


def _update(laws: Sequence[LearningLaw], v: FloatArray, e: FloatArray) -> FloatArray:
    # bit-for-bit the per-column law.update (one Q pass per shared Q; see update_joints)
    return update_joints(laws, v, e)


def contraction_measured(errors_rad: Sequence[FloatArray]) -> FloatArray:
    """||e^2 - e^1|| / ||e^1 - e^0|| per joint (RMS over the trial)."""
    e0, e1, e2 = (np.asarray(errors_rad[i]) for i in range(3))
    return rms(e2 - e1) / rms(e1 - e0)


def contraction_siso(law: LearningLaw, plant: Lti, v1: FloatArray) -> float:
    """||P M v^1|| / ||P v^1|| for one joint with the analysis's lifted operator M."""
    adv = law.advance
    pf = lti_filter(plant)
    apply = lambda v: pf.apply(np.concatenate([v, np.zeros(adv)]))  # noqa: E731
    return float(rms(apply(lifted_operator(law, plant, v1.size).matvec(v1))) / rms(apply(v1)))


def contraction_coupled(laws: Sequence[LearningLaw], plant: CoupledLoop, v1: FloatArray) -> FloatArray:
    """||P M v^1|| / ||P v^1|| per joint with the coupled plant: M v = update(v, P v) (no disturbance)."""
    n_e = v1.shape[0] + _advance(laws)
    p_v1 = plant.apply(v1, n_e)
    return rms(plant.apply(_update(laws, v1, p_v1), n_e)) / rms(p_v1)


def predicted_trials(laws: Sequence[LearningLaw], plant: CoupledLoop,
                     d_records: Sequence[FloatArray]) -> list[FloatArray]:
    """Linear prediction of ILC trials 0..N-1: e^j = P v^j + d^j, v^{j+1} = update(v^j, e^j)."""
    n_e = np.asarray(d_records[0]).shape[0]
    v = np.zeros((n_e - _advance(laws), np.asarray(d_records[0]).shape[1]))
    out = []
    for d in d_records:
        e = plant.apply(v, n_e) + np.asarray(d)
        out.append(e)
        v = _update(laws, v, e)
    return out


def converged_error(laws: Sequence[LearningLaw], plant: CoupledLoop, d: FloatArray, *,
                    rtol: float = 1e-9, max_trials: int = 200) -> FloatArray:
    """e_inf of the coupled loop for a repetitive disturbance record ``d`` (fixed-point iteration)."""
    d = np.asarray(d)
    n_e = d.shape[0]
    v = np.zeros((n_e - _advance(laws), d.shape[1]))
    for _ in range(max_trials):
        e = plant.apply(v, n_e) + d
        v_next = _update(laws, v, e)
        if np.max(np.abs(v_next - v)) <= rtol * max(np.max(np.abs(v_next)), 1e-300):
            break
        v = v_next
    else:
        raise InvalidParameter(f"laws: the recursion did not converge within {max_trials} trials")
    return plant.apply(v_next, n_e) + d


@dataclass(frozen=True)
class JointValidation:
    """Predicted vs measured for one joint and ILC type (contractions dimensionless, RMS in degrees).

    ``*_siso`` entries use the analysis's per-joint sampled loop alone; the
    others the coupled loop (module docstring).
    """

    joint: int
    alpha: float
    hinf_siso: float
    contraction_predicted: float
    contraction_predicted_siso: float
    contraction_measured: float
    contraction_ok: bool
    converged_rms_predicted_deg: float
    converged_rms_measured_deg: float
    converged_ok: bool
    learned_rms_deg: float
    e_inf_repetitive_rms_deg: float
    floor_rms_deg: float
    model_error_one_step: float
    contraction_tolerance: float = float("nan")
    verdict: str = "inconclusive"
    alternatives: dict[str, tuple[float, bool]] = field(default_factory=dict)
    learning_gain: float = float("nan")
    model: str = "lti"
    models: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """The verdict is ``validated`` (fail closed: refuted and inconclusive do not pass)."""
        return self.verdict == "validated"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        d = dict(self.__dict__)
        d["alternatives"] = {k: {"predicted": p, "rejected": r} for k, (p, r) in self.alternatives.items()}
        d["passed"] = self.passed
        return d


@dataclass(frozen=True)
class Validation:
    """The validation of one ILC type on the six joints.

    Attributes
    ----------
    kind : str
    joints : tuple of JointValidation
    tolerances : dict
        The tolerances used (see module docstring).
    trial : int
        The trial whose RMS is compared (the last one).
    predicted_rms_deg : list of list of float
        Linear prediction of every noisy ILC trial's RMS, per joint (deg).
    noisy_contraction : dict
        ``{"measured", "predicted"}`` per joint on the noisy trials 0-2 (or None).
    """

    kind: str
    joints: tuple[JointValidation, ...]
    tolerances: dict[str, float]
    trial: int
    predicted_rms_deg: list[list[float]]
    noisy_contraction: dict[str, list[float]] | None = None

    @property
    def passed(self) -> list[bool]:
        """Per joint."""
        return [j.passed for j in self.joints]

    @property
    def model(self) -> str:
        """The default model, whose figures are ``contraction_predicted``, ``verdict``, ..."""
        return self.joints[0].model if self.joints else "lti"

    def _models_dict(self) -> dict[str, Any]:
        """``model`` (the default), ``models`` (every model's figures per joint) and the ``band``."""
        names = list(self.joints[0].models) if self.joints else []
        models = {name: {key: [j.models[name][key] for j in self.joints] for key in self.joints[0].models[name]}
                  for name in names}
        for name in names:
            models[name]["default"] = name == self.model
        band = {"formula": BAND_FORMULA, "reference_model": self.model,
                "abs_tol": self.tolerances.get("contraction_abs_tol"),
                "max_one_step_error": 0.5 * self.tolerances.get("contraction_rel_tol", float("nan")),
                "one_step_error": [j.model_error_one_step for j in self.joints],
                "learning_gain": [j.learning_gain for j in self.joints]}
        return {"model": self.model, "models": models, "band": band}

    def to_dict(self) -> dict[str, Any]:
        """The ``ctilc run`` contract keys first, then the details."""
        per = lambda key: [getattr(j, key) for j in self.joints]  # noqa: E731
        floor = np.asarray(per("floor_rms_deg"))
        conv = np.asarray(per("converged_rms_measured_deg"))
        out = {"contraction_predicted": per("contraction_predicted"),
               "contraction_measured": per("contraction_measured"), "passed": self.passed,
               "verdict": per("verdict"),
               "alternatives": {name: {"predicted": [j.alternatives[name][0] for j in self.joints],
                                       "rejected": [j.alternatives[name][1] for j in self.joints]}
                                for name in (self.joints[0].alternatives if self.joints else {})}}
        for key in ("contraction_tolerance", "contraction_predicted_siso", "hinf_siso", "contraction_ok",
                    "converged_rms_predicted_deg", "converged_rms_measured_deg", "converged_ok", "learned_rms_deg",
                    "e_inf_repetitive_rms_deg", "floor_rms_deg", "model_error_one_step", "alpha"):
            out[key] = per(key)
        out["model_error_limit"] = MODEL_ERROR_LIMIT
        out.update(self._models_dict())
        e_inf = np.asarray(per("e_inf_repetitive_rms_deg"))
        out["converged_over_floor"] = (conv / np.maximum(floor, 1e-300)).tolist()
        out["quadrature_e_inf_floor_deg"] = np.hypot(e_inf, floor).tolist()
        out["compared_trial"] = self.trial
        out["predicted_rms_deg"] = self.predicted_rms_deg
        out["noisy_contraction"] = self.noisy_contraction
        out["tolerances"] = self.tolerances
        return out


def contraction_band(c_pred: float, tolerances: dict[str, float]) -> float:
    """Half-width of the band around a predicted contraction: abs_tol + rel_tol * |c_pred|."""
    return float(tolerances["contraction_abs_tol"] + tolerances["contraction_rel_tol"] * abs(c_pred))


def _check_tolerances(tolerances: dict[str, float]) -> None:
    for key, cap in (("contraction_abs_tol", MAX_ABS_TOL), ("contraction_rel_tol", MAX_REL_TOL)):
        if not 0.0 <= tolerances[key] <= cap:
            raise InvalidParameter(f"validation.{key}: expected a value in [0, {cap:g}] (the band may never be "
                                   f"wider than {MAX_ABS_TOL:g} + {MAX_REL_TOL:g} c_pred), got {tolerances[key]!r}")


def alternatives(laws: Sequence[LearningLaw], controller: ControllerSettings, kind: str, alpha: FloatArray,
                 v1: FloatArray, c_meas: FloatArray, tolerances: dict[str, float],
                 siso_pred: Sequence[float], *, band: Callable[[float, int], float] | None = None,
                 extra: Mapping[str, Sequence[float]] | None = None) -> list[dict[str, tuple[float, bool]]]:
    """Per joint ``{name: (predicted contraction, rejected by the measurement)}`` (module docstring).

    ``band(c, joint)`` is the half-width around a prediction c (default: :func:`contraction_band`);
    ``extra`` adds named predictions per joint (e.g. the ``lti`` model against a default ``ltv``).
    """
    unit = siso_plants(controller, kind, np.ones(len(laws)))
    width = band if band is not None else (lambda c, i: contraction_band(c, tolerances))  # noqa: E731
    out = []
    for i, law in enumerate(laws):
        preds = {"siso": float(siso_pred[i]), "alpha_1": contraction_siso(law, unit[i], v1[:, i]),
                 "one_iteration": 0.0}
        preds.update({k: float(p[i]) for k, p in (extra or {}).items()})
        out.append({k: (p, bool(not abs(c_meas[i] - p) <= width(p, i))) for k, p in preds.items()})
    return out


def _noisy_contraction(ilc_errors: Sequence[FloatArray], predicted: Sequence[FloatArray]) -> dict | None:
    if len(ilc_errors) < 3 or len(predicted) < 3:
        return None
    return {"measured": contraction_measured(ilc_errors).tolist(),
            "predicted": contraction_measured(predicted).tolist()}


def validate(kind: str, laws: Sequence[LearningLaw], controller: ControllerSettings, coupling: FloatArray, *,
             noise_free_errors: Sequence[FloatArray], noise_free_v1: FloatArray,
             ilc_errors: Sequence[FloatArray], reference_errors: Sequence[FloatArray],
             tolerances: dict[str, float], models: Mapping[str, Any] | None = None) -> Validation:
    """Compare the arm with the analysis for one ILC type (module docstring).

    Parameters
    ----------
    kind : {"control", "command"}
    laws : 6 LearningLaw
    controller : ControllerSettings
        The controller the arm ran (gains, DOB, delay).
    coupling : ndarray (6, 6)
        M^-1 M0 of the arm at q_d(0) (:func:`coupling_matrix`).
    noise_free_errors : 3 arrays (n, 6)
        Errors of noise-free ILC trials 0, 1, 2 (rad).
    noise_free_v1 : ndarray (n - advance, 6)
        The input of noise-free trial 1.
    ilc_errors : arrays (n, 6)
        Errors of the noisy ILC trials 0..N-1 (rad).
    reference_errors : arrays (n, 6)
        Errors of CT+DOB (no ILC) with the same seeds 0..N-1 (rad).
    tolerances : dict
        ``contraction_abs_tol``, ``contraction_rel_tol``, ``converged_tol``.
    models : mapping, keyword-only, optional
        Prediction models by name (:mod:`ctilc_runtime.experiment.run_predictions`); ``lti`` (the coupled
        loop at ``coupling``) is added when absent.  The most faithful one is the default: its figures
        are ``contraction_predicted``, ``verdict``, ..., and its residual sizes every band
        (:mod:`ilc_analysis.prediction.band`).
    """
    if len(noise_free_errors) < 3:
        raise InvalidParameter(f"noise_free_errors: expected 3 trials, got {len(noise_free_errors)}")
    n_cmp = min(len(ilc_errors), len(reference_errors))
    if n_cmp < 1:
        raise InvalidParameter("ilc_errors: expected at least one trial with its CT+DOB reference, got none")
    _check_tolerances(tolerances)
    alpha = inertia_ratio(coupling)
    plant = coupled_loop(controller, kind, coupling)
    siso = siso_plants(controller, kind, alpha)
    v1 = np.asarray(noise_free_v1)
    e_rep = np.asarray(noise_free_errors[0])
    ref = [np.asarray(r) for r in reference_errors[:n_cmp]]
    c_meas = contraction_measured(noise_free_errors)

    default, figs = model_set_figures(laws, models, coupled_loop(controller, kind, coupling), v1,
                                      np.asarray(noise_free_errors[1]) - e_rep, ref)
    band = band_of(figs[default], tolerances)
    rms_meas = np.degrees(rms(np.asarray(ilc_errors[n_cmp - 1])))
    entries = [{name: model_entry(fig, i, c_meas=float(c_meas[i]), rms_meas=float(rms_meas[i]),
                                   band=band(float(fig.contraction_predicted[i]), i),
                                   converged_tol=tolerances["converged_tol"]) for name, fig in figs.items()}
               for i in range(len(laws))]
    try:
        e_inf = np.degrees(rms(converged_error(laws, plant, e_rep)))
    except InvalidParameter:                 # the predicted recursion does not settle: no e_inf to report
        e_inf = np.full(len(laws), np.nan)
    floor = np.degrees(rms(np.concatenate([r - e_rep for r in ref])))
    c_siso = [contraction_siso(laws[i], siso[i], v1[:, i]) for i in range(len(laws))]
    extra = {"lti": figs["lti"].contraction_predicted} if default != "lti" else None
    alts = alternatives(laws, controller, kind, alpha, v1, c_meas, tolerances, c_siso, band=band, extra=extra)
    joints = tuple(_joint(i, entries[i], default, alpha=alpha, hinf_siso=convergence(laws[i], siso[i]).hinf,
                          c_siso=c_siso[i], c_meas=float(c_meas[i]), rms_meas=float(rms_meas[i]),
                          e_inf=float(e_inf[i]), floor=float(floor[i]), alts=alts[i])
                   for i in range(len(laws)))
    pred = figs[default].predicted_trials
    return Validation(kind, joints, dict(tolerances), n_cmp - 1, [np.degrees(rms(p)).tolist() for p in pred],
                      _noisy_contraction(ilc_errors, pred))


def _joint(i: int, entry: dict[str, dict[str, Any]], default: str, *, alpha: FloatArray, hinf_siso: float,
           c_siso: float, c_meas: float, rms_meas: float, e_inf: float, floor: float,
           alts: dict[str, tuple[float, bool]]) -> JointValidation:
    """Joint i's :class:`JointValidation`: the default model's figures, every model's beside them."""
    d = entry[default]
    return JointValidation(
        joint=i + 1, alpha=float(alpha[i]), hinf_siso=hinf_siso, contraction_predicted=d["contraction_predicted"],
        contraction_predicted_siso=c_siso, contraction_measured=c_meas, contraction_ok=d["contraction_ok"],
        converged_rms_predicted_deg=d["converged_rms_predicted_deg"], converged_rms_measured_deg=rms_meas,
        converged_ok=d["converged_ok"], learned_rms_deg=d["learned_rms_deg"], e_inf_repetitive_rms_deg=e_inf,
        floor_rms_deg=floor, model_error_one_step=d["model_error_one_step"],
        contraction_tolerance=d["contraction_tolerance"], verdict=d["verdict"], alternatives=alts,
        learning_gain=d["learning_gain"], model=default, models=entry)
