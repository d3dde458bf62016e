"""The prediction models of a run on the simulated arm: ``lti``, ``lti_friction``, ``ltv``.

``lti``
    The six sampled PD + DOB loops coupled by W = M^-1 M0 at q_d(0)
    (:func:`ctilc_runtime.experiment.validation.coupled_loop`, the only model
    before the other two were added).
``lti_friction``
    The same loops with the true arm's viscous joint damping on the
    deviation, ``q~'' = -W v_a - M^-1 B q~'`` (:mod:`ilc_analysis.prediction.friction`:
    the whole B, since F0 is a feed-forward of q'_d).  Its derived Coulomb
    term -- the trial average of the reversal pulses,
    :func:`~ilc_analysis.prediction.friction.coulomb_equivalent_damping` -- is
    reported (``coulomb_equivalent_nm_s_rad``) but NOT added: measured on the
    paper's arm it raises the one-step error of joints 2-4 from 5-10 % to
    50-100 % (the reversal pulses are local in time; spread over the trial
    as a damping they damp everything), and the statistically linearized
    variant (Gaussian deviation velocity) is no better.  Stick-slip is
    carried by ``ltv``.
``ltv``
    The lifted operator of the whole closed loop linearized along the run's
    noise-free trial 0 (:mod:`ctilc_runtime.sim.linearize`,
    :mod:`ilc_analysis.prediction.ltv`).  Only a simulated run has it (it
    needs the simulator's state along the trial).

The default model is the most faithful one available (:data:`DEFAULT_ORDER`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.laws import update_joints
from ilc_analysis.prediction.band import contraction_band as derived_band
from ilc_analysis.prediction.model_figures import ModelFigures, model_figures
from ilc_analysis.prediction.friction import coulomb_equivalent_damping, damped_coupled_plant
from ilc_analysis.dob.sampled_loop import loop_factor

from ctilc_runtime.sim.controller import ControllerSettings
from ctilc_runtime.experiment.coupled_model import CoupledLoop, coupled_loop, rms
from ilc_analysis.prediction.band import verdict_of

__all__ = ["DEFAULT_ORDER", "ArmFriction", "arm_friction", "lti_friction_loop", "prediction_models",
           "default_model", "run_models", "model_set_figures", "band_of", "model_entry"]

FloatArray = NDArray[np.float64]

#: Most faithful first: the default model of a run is the first one it has.
DEFAULT_ORDER = ("ltv", "lti_friction", "lti")


@dataclass(frozen=True, eq=False)
class ArmFriction:
    """What ``lti_friction`` needs of the true arm (at q_d(0)).

    Attributes
    ----------
    mass_matrix_kgm2 : ndarray (n, n)
        True M(q_d(0)) with armature (MuJoCo).
    viscous_nm_s_rad : ndarray (n,)
        True viscous joint damping (N m s/rad).
    coulomb_equivalent_nm_s_rad : ndarray (n,)
        The derived trial average of the Coulomb term (reported, not used: module docstring).
    """

    mass_matrix_kgm2: FloatArray
    viscous_nm_s_rad: FloatArray
    coulomb_equivalent_nm_s_rad: FloatArray

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"viscous_nm_s_rad": self.viscous_nm_s_rad.tolist(),
                "coulomb_equivalent_nm_s_rad": self.coulomb_equivalent_nm_s_rad.tolist(),
                "coulomb_included": False}


def arm_friction(mj_model: mujoco.MjModel, q_rad: Any, *, viscous_nm_s_rad: Any, coulomb_nm: Any, qd_rad_s: Any,
                 qdd_rad_s2: Any, dt_s: float) -> ArmFriction:
    """The :class:`ArmFriction` of the true arm at ``q_rad`` for a trajectory (qd, qdd at the samples)."""
    d = mujoco.MjData(mj_model)
    d.qpos[:] = np.asarray(q_rad, dtype=np.float64)
    mujoco.mj_forward(mj_model, d)
    m = np.zeros((mj_model.nv, mj_model.nv))
    mujoco.mj_fullM(mj_model, d, m)
    eq = coulomb_equivalent_damping(qd_rad_s, qdd_rad_s2, coulomb_nm=coulomb_nm, dt_s=dt_s)
    return ArmFriction(m, np.asarray(viscous_nm_s_rad, dtype=np.float64).copy(), eq)


def lti_friction_loop(controller: ControllerSettings, kind: str, coupling: Any, friction: ArmFriction) -> CoupledLoop:
    """The ``lti_friction`` model of ``kind`` (module docstring)."""
    if kind not in ("control", "command"):
        raise InvalidParameter(f"kind: expected 'control' or 'command', got {kind!r}")
    dobs = controller.dob if controller.dob is not None else (None,) * controller.n_joints
    facs = [loop_factor(g, dob, dt_s=controller.dt_s, delay_samples=controller.delay_samples)
            for g, dob in zip(controller.gains, dobs)]
    damping = np.linalg.solve(friction.mass_matrix_kgm2, np.diag(friction.viscous_nm_s_rad))
    a, b, c = damped_coupled_plant(facs, coupling, damping, input="u_ilc" if kind == "control" else "r")
    return CoupledLoop(a, b, c, kind)


def prediction_models(controller: ControllerSettings, kind: str, coupling: Any, *,
                      friction: ArmFriction | None = None, ltv: Any = None) -> dict[str, Any]:
    """The models available for a run of ``kind``: ``lti`` always, ``lti_friction`` and ``ltv`` when given."""
    models: dict[str, Any] = {"lti": coupled_loop(controller, kind, coupling)}
    if friction is not None:
        models["lti_friction"] = lti_friction_loop(controller, kind, coupling, friction)
    if ltv is not None:
        if getattr(ltv, "kind", kind) != kind:
            raise InvalidParameter(f"ltv: expected the linearization of a {kind} run, got {ltv.kind!r}")
        models["ltv"] = ltv
    return models


def default_model(models: Mapping[str, Any]) -> str:
    """The most faithful model in ``models`` (:data:`DEFAULT_ORDER`)."""
    for name in DEFAULT_ORDER:
        if name in models:
            return name
    raise InvalidParameter(f"models: expected one of {DEFAULT_ORDER}, got {sorted(models)}")


def _ltv_models(arm: Any, ops: Mapping[str, Any]) -> dict[str, Any]:
    """The ``ltv`` loop of each ILC type from its noise-free trial 0 (one linearization when they coincide)."""
    from ctilc_runtime.sim.controller import linear_law
    from ctilc_runtime.sim.linearize import linearize_trial

    law = linear_law(arm.settings.controller)
    kinds = [k for k, op in ops.items() if op is not None]
    out: dict[str, Any] = {}
    if len(kinds) == 2 and np.array_equal(ops[kinds[0]].mj_states, ops[kinds[1]].mj_states):
        return linearize_trial(arm.robot, arm.pin_nominal, law, ops[kinds[0]], kinds=tuple(kinds))
    for k in kinds:
        out.update(linearize_trial(arm.robot, arm.pin_nominal, law, ops[k], kinds=(k,)))
    return out


def run_models(settings: Any, arm: Any, coupling: Any, noise_free: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Per ILC type the models of a simulated run (``lti``, ``lti_friction``, ``ltv``).

    Parameters
    ----------
    settings : RunSettings
    arm : ctilc_runtime.experiment.jobs.Arm
        The run's arm (true plant, nominal model, trajectory).
    coupling : ndarray (n, n)
        M^-1 M0 at q_d(0).
    noise_free : mapping
        ILC type -> the noise-free job's result (its ``operating_point`` is trial 0's recording).
    """
    traj = arm.trajectory
    friction = arm_friction(arm.robot.mj_model, traj.q_rad[0], viscous_nm_s_rad=arm.robot.viscous_friction_nm_s_rad,
                            coulomb_nm=arm.robot.coulomb_friction_nm, qd_rad_s=traj.qd_rad_s,
                            qdd_rad_s2=traj.qdd_rad_s2, dt_s=settings.dt_s)
    ltv = _ltv_models(arm, {k: getattr(r, "operating_point", None) for k, r in noise_free.items()})
    return {k: prediction_models(settings.controller, k, coupling, friction=friction, ltv=ltv.get(k))
            for k in noise_free}


# ------------------------------------------------- the figures and verdicts of every model on a run
def model_entry(fig: ModelFigures, i: int, *, c_meas: float, rms_meas: float, band: float,
                 converged_tol: float) -> dict[str, Any]:
    """One model's figures and verdict on joint i (contraction band of the reference model)."""
    rms_pred = float(np.degrees(rms(fig.predicted_trials[-1]))[i])
    learned = float(np.degrees(rms(fig.predicted_trials[-1] - fig.predicted_trials[0]))[i])
    c_pred, eps = float(fig.contraction_predicted[i]), float(fig.one_step_error[i])
    c_ok = bool(abs(c_meas - c_pred) <= band)                 # NaN compares False: not ok
    conv_ok = bool(abs(rms_meas - rms_pred) <= converged_tol * learned)
    return {"contraction_predicted": c_pred, "model_error_one_step": eps,
            "learning_gain": float(fig.learning_gain[i]), "contraction_tolerance": float(band),
            "contraction_ok": c_ok, "converged_rms_predicted_deg": rms_pred, "learned_rms_deg": learned,
            "converged_ok": conv_ok, "verdict": verdict_of(contraction_ok=c_ok, converged_ok=conv_ok,
                                                           model_error=eps)}


def band_of(reference: ModelFigures, tolerances: dict[str, float]) -> Callable[[float, int], float]:
    """The contraction band of joint i around a prediction c, from the reference model's residual."""
    return lambda c, i: derived_band(c, one_step_error=float(reference.one_step_error[i]),  # noqa: E731
                                     learning_gain=float(reference.learning_gain[i]),
                                     abs_tol=tolerances["contraction_abs_tol"],
                                     rel_tol=tolerances["contraction_rel_tol"])


def model_set_figures(laws: Sequence[Any], models: Mapping[str, Any] | None, lti: Any, v1: FloatArray,
                      step1: FloatArray, ref: Sequence[FloatArray]) -> tuple[str, dict[str, ModelFigures]]:
    """(default model, figures of every model); ``lti`` is added when absent."""
    plants = dict(models) if models is not None else {}
    plants.setdefault("lti", lti)
    upd = lambda v, e: update_joints(laws, v, e)  # noqa: E731
    figs = {name: model_figures(name, plant, upd, v1=v1, step1=step1, references=ref)
            for name, plant in plants.items()}
    return default_model(plants), figs
