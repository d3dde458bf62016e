"""The plant set the arm presents: W = M^-1 M0 along the desired trajectory.

The same robot model ``ctilc run`` drives (:class:`~ctilc_runtime.experiment.jobs.Arm`:
MuJoCo plant with the configured payload and scaled links, Pinocchio
nominal model, the configured trajectory) gives, at the trajectory samples,
W(q_d(t)) = M(q_d)^-1 M0(q_d) and the per-joint inertia ratios
alpha_i = 1 / W_ii.  Only inertias are evaluated (``mj_forward`` +
``mj_fullM`` and ``pin.crba``, ~30 us per sample): no simulation.

``plant.inertia_ratio`` stays an explicit override: when the user's file
or ``--set`` gives it, the ranges are that value (and the set says so),
while the couplings for the coupled condition are still the arm's.

A joint whose W_ii(q) <= 0 somewhere along the trajectory has no inertia
ratio of its own there (its decoupled loop would have the wrong sign: the
payload's coupling dominates it).  W = M^-1 M0 is similar to the symmetric
positive definite M^-1/2 M0 M^-1/2, so its eigenvalues are real and
positive: the coupled loop's modes see the ratios 1/lambda(W).  Such a
joint gets the range of 1/lambda(W) over the samples (its ``joint_sources``
entry says so), and the coupled condition, which uses W itself, decides.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ilc_analysis.config.schema import Config
from ilc_analysis.verdicts.plant_set import PlantSet

from ctilc_runtime.experiment.runtime_config import run_settings
from ctilc_runtime.experiment.jobs import Arm

__all__ = ["couplings_along", "arm_plant_set", "ALPHA_STRIDE_S", "N_COUPLING_SAMPLES", "JointInertia",
           "joint_inertias"]

#: Time between the trajectory samples the inertia-ratio ranges are taken over (s).
ALPHA_STRIDE_S = 0.01
#: Number of trajectory samples (equally spaced, t = 0 included) of the coupled condition.
N_COUPLING_SAMPLES = 9


def couplings_along(mj_model: mujoco.MjModel, pin_nominal: pin.Model,
                    q_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """W = M(q)^-1 M0(q) at every row of ``q_rad`` (n, nv): shape (n, nv, nv)."""
    data, pdata = mujoco.MjData(mj_model), pin_nominal.createData()
    nv = mj_model.nv
    m_true = np.zeros((nv, nv))
    out = np.empty((q_rad.shape[0], nv, nv))
    for k, q in enumerate(np.asarray(q_rad, dtype=np.float64)):
        data.qpos[:] = q
        mujoco.mj_forward(mj_model, data)
        mujoco.mj_fullM(mj_model, data, m_true)
        m0 = pin.crba(pin_nominal, pdata, q)
        m0 = np.triu(m0) + np.triu(m0, 1).T
        out[k] = np.linalg.solve(m_true, m0)
    return out


def arm_plant_set(config: Config, *, alpha_stride_s: float = ALPHA_STRIDE_S,
                  n_coupling_samples: int = N_COUPLING_SAMPLES) -> PlantSet:
    """The :class:`~ilc_analysis.verdicts.plant_set.PlantSet` of the arm ``ctilc run`` drives under ``config``.

    Parameters
    ----------
    config : Config
        A runtime configuration (:func:`~ctilc_runtime.experiment.runtime_config.load_runtime_config`).
    alpha_stride_s : float, keyword-only
        Spacing of the samples the ranges are taken over (s).
    n_coupling_samples : int, keyword-only
        Number of W samples kept for the coupled condition.
    """
    arm = Arm(run_settings(config))
    traj = arm.trajectory
    dt = config.get("sampling.T_s")
    stride = max(1, int(round(alpha_stride_s / dt)))
    idx = np.arange(0, traj.time_s.size, stride)
    ws = couplings_along(arm.robot.mj_model, arm.pin_nominal, traj.q_rad[idx])
    diag = np.diagonal(ws, axis1=1, axis2=2)
    keep = np.unique(np.linspace(0, idx.size - 1, n_coupling_samples).round().astype(int))
    override = "plant.inertia_ratio" in getattr(config, "explicit", frozenset())
    joint_sources: tuple[str, ...] = ()
    if override:
        given = tuple(float(a) for a in config.get("plant.inertia_ratio"))
        lo = hi = given
        source = "configured override plant.inertia_ratio (the arm's own ratios are not used)"
    else:
        lo, hi = _ranges(ws, diag)
        source = (f"arm: 1/(M^-1 M0)_ii of the MuJoCo plant vs the Pinocchio nominal over {idx.size} samples "
                  f"of q_d (every {stride * dt:g} s), mismatch as configured")
        joint_sources = tuple("" if np.all(diag[:, j] > 0) else
                              f"coupled: W_ii = (M^-1 M0)_ii <= 0 at {int(np.sum(diag[:, j] <= 0))} of {idx.size} "
                              f"samples (min {float(diag[:, j].min()):.3g}): the range of the coupled modes' ratios "
                              f"1/lambda(W), the coupled condition decides" for j in range(diag.shape[1]))
    return PlantSet(lo, hi, ws[keep], traj.time_s[idx[keep]], int(idx.size), source, override, joint_sources)


def _ranges(ws: NDArray[np.float64], diag: NDArray[np.float64]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Per joint, min and max of 1/W_ii, or of 1/lambda(W) for a joint with W_ii <= 0 somewhere."""
    lo, hi = [], []
    modes = None
    for j in range(diag.shape[1]):
        if np.all(diag[:, j] > 0):
            lo.append(float(np.min(1.0 / diag[:, j])))
            hi.append(float(np.max(1.0 / diag[:, j])))
            continue
        if modes is None:
            modes = 1.0 / np.real(np.linalg.eigvals(ws))            # real > 0 up to rounding (module docstring)
        lo.append(float(np.min(modes)))
        hi.append(float(np.max(modes)))
    return tuple(lo), tuple(hi)


@dataclass(frozen=True)
class JointInertia:
    """One joint's inertia at q_d(0) (kg m^2), as the design's refusals and ``ctilc design`` state it.

    Attributes
    ----------
    nominal_kgm2 : float
        M0_ii of the nominal model (the mismatch's scales applied): what the controller assumes.
    true_kgm2 : float
        M_ii of the true plant (MuJoCo, payload included).
    payload_kgm2 : float
        The payload's share of M_ii: true plant minus the model file.
    armature_kgm2 : float
        The drive's reflected rotor inertia in both (0 when the file has none).
    """

    nominal_kgm2: float
    true_kgm2: float
    payload_kgm2: float
    armature_kgm2: float

    def to_dict(self) -> dict[str, float]:
        """JSON-ready dict, with ``payload_share`` = payload / true."""
        return {"nominal_kgm2": self.nominal_kgm2, "true_kgm2": self.true_kgm2, "payload_kgm2": self.payload_kgm2,
                "payload_share": self.payload_kgm2 / self.true_kgm2 if self.true_kgm2 > 0 else float("nan"),
                "armature_kgm2": self.armature_kgm2}

    def sentence(self) -> str:
        """One clause for a message."""
        share = self.payload_kgm2 / self.true_kgm2 if self.true_kgm2 > 0 else float("nan")
        return (f"nominal M0_ii = {self.nominal_kgm2:.4g} kg m^2, true M_ii = {self.true_kgm2:.4g} kg m^2 (payload "
                f"{self.payload_kgm2:.4g}, {100 * share:.0f} %; armature {self.armature_kgm2:.4g}) at q_d(0)")


def joint_inertias(config: Config) -> tuple[JointInertia, ...]:
    """Every joint's :class:`JointInertia` on the arm ``ctilc run`` drives under ``config``."""
    arm = Arm(run_settings(config))
    q = arm.trajectory.q_rad[0]
    data = mujoco.MjData(arm.robot.mj_model)
    data.qpos[:] = q
    mujoco.mj_forward(arm.robot.mj_model, data)
    nv = arm.robot.mj_model.nv
    full = np.zeros((nv, nv))
    mujoco.mj_fullM(arm.robot.mj_model, data, full)
    nominal = np.diag(pin.crba(arm.pin_nominal, arm.pin_nominal.createData(), q))
    file = np.diag(pin.crba(arm.robot.pin_model, arm.robot.pin_model.createData(), q))
    true = np.diag(full)
    return tuple(JointInertia(float(n), float(t), float(t - f), float(a))
                 for n, t, f, a in zip(nominal, true, file, arm.robot.armature_kgm2))
