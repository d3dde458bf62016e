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
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ilc_analysis.config.schema import Config
from ilc_analysis.verdicts.plant_set import PlantSet

from ctilc_runtime.experiment.runtime_config import run_settings
from ctilc_runtime.experiment.jobs import Arm

__all__ = ["couplings_along", "arm_plant_set", "ALPHA_STRIDE_S", "N_COUPLING_SAMPLES"]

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
    alpha = 1.0 / np.diagonal(ws, axis1=1, axis2=2)
    keep = np.unique(np.linspace(0, idx.size - 1, n_coupling_samples).round().astype(int))
    override = "plant.inertia_ratio" in getattr(config, "explicit", frozenset())
    if override:
        given = tuple(float(a) for a in config.get("plant.inertia_ratio"))
        lo = hi = given
        source = "configured override plant.inertia_ratio (the arm's own ratios are not used)"
    else:
        lo, hi = tuple(alpha.min(axis=0).tolist()), tuple(alpha.max(axis=0).tolist())
        source = (f"arm: 1/(M^-1 M0)_ii of the MuJoCo plant vs the Pinocchio nominal over {idx.size} samples "
                  f"of q_d (every {stride * dt:g} s), mismatch as configured")
    return PlantSet(lo, hi, ws[keep], traj.time_s[idx[keep]], int(idx.size), source, override)
