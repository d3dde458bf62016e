"""Robust-filter design on the simulated arm: measured spectra in, designed cutoffs out, both run.

1. **Spectra** (:func:`measure_spectra`): CT+DOB without ILC, the same jobs
   ``ctilc run`` plans for its references (:mod:`ctilc_runtime.experiment.jobs`):
   one noise-free trial gives the repetitive error e0 (what trial 0 of an ILC
   sees without the non-repetitive disturbance), trials 0..N-1 with the
   disturbance give the non-repetitive parts n_j = e_j - e0 (exactly how
   :func:`ctilc_runtime.experiment.validation.validate` computes its floor).
2. **Design** (:func:`ilc_analysis.design.q_cutoff.configured_joint_design`) per joint
   and ILC type: predictions on the per-joint sampled loop at the arm's inertia
   ratio alpha_i = 1/(M^-1 M0)_ii at q_d(0) (the validation's ``siso`` plant),
   robust condition worst case over the joint's plant-set ratios (``analyze``'s
   :data:`~ilc_analysis.analysis.N_ALPHA_POINTS` over the range along q_d).
3. **Coupled condition** (:mod:`ilc_analysis.design.q_coupled`): the n-joint
   condition ``analyze`` reports as ``coupled`` at the configured and at the
   designed cutoffs; with ``coupled=True`` the designed cutoffs are scaled
   towards the configured ones along the log-f segment between them until
   that condition's certified bound is no worse than at the configured
   cutoffs (the rule of :mod:`ilc_analysis.design.q_coupled`), and each joint's
   point is re-evaluated at its scaled cutoff.
4. **Measurement** (unless ``measure=False``): the ILC of each type run for N
   trials with the configured cutoffs and with the designed ones (a joint
   without a feasible cutoff keeps the configured one); the measured converged
   RMS is the last trial's, the floor the RMS of the non-repetitive parts.

Every figure names its plant: ``predicted_*`` the per-joint sampled loop
(nominal structure, the arm's alpha_i), ``hinf_upper`` the plant set,
``measured_*`` / ``floor_*`` the simulated arm.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ilc_analysis.analysis import N_ALPHA_POINTS
from ilc_analysis.config.schema import Config
from ilc_analysis.exceptions import ILCDiverged, SimulationDiverged
from ilc_analysis.verdicts.plant_set import PlantSet
from ilc_analysis.design.q_coupled import CoupledQDesign, coupled_design
from ilc_analysis.design.q_cutoff import (DEFAULT_MARGIN, JointQDesign, Spectra, configured_joint_design,
                                   configured_joint_point)

from ctilc_runtime.experiment.runtime_config import RunSettings, run_settings
from ctilc_runtime.experiment.jobs import Arm, Job, run_jobs
from ctilc_runtime.experiment.arm_plants import arm_plant_set
from ctilc_runtime.experiment.validation import coupling_matrix, inertia_ratio, rms

__all__ = ["MeasuredSpectra", "Measured", "QDesignResult", "measure_spectra", "measure_ilc", "design_q_on_arm",
           "PLANT_NOTE", "ILC_CONFIGURATION"]

#: The configuration of ``ctilc run`` that runs each ILC type.
ILC_CONFIGURATION = {"control": "CT+DOB+Ctrl-ILC", "command": "CT+DOB+Cmd-ILC"}
PLANT_NOTE = ("predicted_rms_deg: the per-joint sampled PD + DOB loop (nominal structure) at the arm's inertia "
              "ratio 1/(M^-1 M0)_ii at q_d(0), driven by the spectra measured on the simulated arm (CT+DOB, no ILC); "
              "hinf_upper: certified upper bound of ||Q(1 - zLP)||_inf, worst case over the joint's inertia-ratio "
              "range of the plant set (per joint; the coupled n-joint condition is the type's 'coupled' object); "
              "measured_rms_deg / "
              "floor_rms_deg: measured on the simulated arm (last ILC trial / non-repetitive part of CT+DOB)")


@dataclass(frozen=True, eq=False)
class MeasuredSpectra:
    """What CT+DOB without ILC gave on the arm.

    Attributes
    ----------
    spectra : tuple of Spectra
        Per joint.
    floor_rms_deg : tuple of float
        Per joint, RMS of the non-repetitive parts n_j = e_j - e0 over all trials (deg).
    alpha : tuple of float
        Per joint, the arm's inertia ratio at q_d(0) (the prediction plant).
    """

    spectra: tuple[Spectra, ...]
    floor_rms_deg: tuple[float, ...]
    alpha: tuple[float, ...]


@dataclass(frozen=True)
class Measured:
    """Converged RMS of one ILC type on the arm with one set of cutoffs (deg), or why there is none."""

    cutoffs_hz: tuple[float, ...]
    rms_deg: tuple[float, ...] | None
    failure: str = ""


@dataclass(frozen=True, eq=False)
class QDesignResult:
    """The ``ctilc design-q`` result: designs per type and joint, and what the arm measured."""

    robot: str
    law: str
    margin: float
    designs: dict[str, tuple[JointQDesign, ...]]
    floor_rms_deg: tuple[float, ...]
    measured: dict[str, dict[str, Measured]]
    coupled: dict[str, CoupledQDesign] = dataclasses.field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        """Every joint of every type has a feasible cutoff."""
        return all(d.feasible for ds in self.designs.values() for d in ds)

    def _entry(self, kind: str, which: str, i: int, d: JointQDesign) -> dict[str, Any] | None:
        point = d.paper if which == "paper" else d.designed
        if point is None:
            return None
        m = self.measured.get(kind, {}).get(which)
        meas = None
        if m is not None and m.rms_deg is not None and not (which == "designed" and not d.feasible):
            meas = m.rms_deg[i]
        pd = point.to_dict()
        floor = self.floor_rms_deg[i]
        return {"predicted_rms_deg": pd["predicted_rms_deg"], "hinf_upper": pd["hinf_upper"],
                "measured_rms_deg": meas, "floor_rms_deg": floor,
                "measured_over_floor": None if meas is None or not floor > 0 else meas / floor}

    def to_dict(self) -> dict[str, Any]:
        """The ``ctilc design-q --json`` contract (docs: reference/cli)."""
        types = {}
        for kind, ds in self.designs.items():
            joints = []
            for i, d in enumerate(ds):
                full = d.to_dict()
                joints.append({k: full[k] for k in ("joint", "paper_cutoff_hz", "designed_cutoff_hz", "feasible",
                                                    "designed_at_bound", "reason", "curve")}
                              | {"paper": self._entry(kind, "paper", i, d),
                                 "designed": self._entry(kind, "designed", i, d)})
            types[kind] = {"joints": joints}
            if kind in self.coupled:
                types[kind]["coupled"] = self.coupled[kind].to_dict()
        return {"robot": self.robot, "law": self.law, "margin": self.margin, "types": types, "plant": PLANT_NOTE}


def measure_spectra(settings: RunSettings, *, workers: int = 1) -> MeasuredSpectra:
    """The per-joint spectra of CT+DOB on the arm (module docstring, step 1)."""
    jobs = [Job("CT+DOB", 1, noise=False), Job("CT+DOB", settings.iterations)]
    quiet, noisy = run_jobs(settings, jobs, workers=workers)
    for r in (quiet, noisy):
        r.raise_failure()
    e0 = np.asarray(quiet.errors_rad[0])
    n = np.stack([np.asarray(e) - e0 for e in noisy.errors_rad])          # (trials, N, joints)
    spectra = tuple(Spectra.from_records(e0[:, j], n[:, :, j], dt_s=settings.dt_s) for j in range(e0.shape[1]))
    floor = np.degrees(rms(n.reshape(-1, e0.shape[1])))
    arm = Arm(settings)
    alpha = inertia_ratio(coupling_matrix(arm.robot.mj_model, arm.pin_nominal, arm.trajectory.q_rad[0]))
    return MeasuredSpectra(spectra, tuple(float(x) for x in floor), tuple(float(a) for a in alpha))


def measure_ilc(settings: RunSettings, kind: str, cutoffs_hz: Sequence[float], *, workers: int = 1) -> Measured:
    """Run the ILC of ``kind`` with per-joint ``cutoffs_hz``: the last trial's RMS per joint (deg)."""
    s = dataclasses.replace(settings, ilc_robust_cutoff_hz=tuple(float(f) for f in cutoffs_hz))
    result = run_jobs(s, [Job(ILC_CONFIGURATION[kind], settings.iterations)], workers=workers)[0]
    try:
        result.raise_failure()
    except (ILCDiverged, SimulationDiverged) as exc:
        return Measured(tuple(s.ilc_robust_cutoff_hz), None, str(exc))
    return Measured(tuple(s.ilc_robust_cutoff_hz), tuple(float(x) for x in result.rms_deg[-1]))


def _restricted(config: Config, kind: str, designs: tuple[JointQDesign, ...], cutoffs_hz: Sequence[float],
                ms: MeasuredSpectra, plant_set: PlantSet, margin: float) -> tuple[JointQDesign, ...]:
    """The per-joint designs with their designed point moved to ``cutoffs_hz`` (re-evaluated; fail closed)."""
    out = []
    for j, (d, f) in enumerate(zip(designs, cutoffs_hz)):
        if d.designed is None or f == d.designed.cutoff_hz:
            out.append(d)
            continue
        p = configured_joint_point(config, j, kind, f, spectra=ms.spectra[j], predict_alpha=ms.alpha[j],
                                   set_alphas=plant_set.ratios(j, N_ALPHA_POINTS), margin=margin)
        why = "" if p.feasible else f"the coupled-restricted cutoff {f:.4g} Hz is not per-joint feasible: {p.reason}"
        out.append(dataclasses.replace(d, designed=p if p.feasible else None, reason=why))
    return tuple(out)


def _joint_ok(config: Config, kind: str, designs: tuple[JointQDesign, ...], ms: MeasuredSpectra,
              plant_set: PlantSet, margin: float) -> Any:
    def ok(cutoffs_hz: Sequence[float]) -> bool:
        return all(configured_joint_point(config, j, kind, f, spectra=ms.spectra[j], predict_alpha=ms.alpha[j],
                                          set_alphas=plant_set.ratios(j, N_ALPHA_POINTS), margin=margin).feasible
                   for j, (d, f) in enumerate(zip(designs, cutoffs_hz)) if d.designed is not None)
    return ok


def design_q_on_arm(config: Config, *, kinds: Sequence[str] = ("control", "command"), margin: float = DEFAULT_MARGIN,
                    measure: bool = True, coupled: bool = False, workers: int = 1) -> QDesignResult:
    """Design the robust-filter cutoffs of every joint on the configured arm (module docstring).

    Parameters
    ----------
    config : Config
        A runtime configuration (:func:`ctilc_runtime.experiment.arm_config.load_arm_config`).
    kinds : sequence of {"control", "command"}, keyword-only
    margin : float, keyword-only
        Feasible when hinf_upper <= 1 - margin.
    measure : bool, keyword-only
        Run the ILC with the configured and the designed cutoffs (else only the spectra are measured).
    coupled : bool, keyword-only
        Restrict the design so that the coupled condition's certified bound is
        no worse than at the configured cutoffs (:mod:`ilc_analysis.design.q_coupled`).
    workers : int, keyword-only
        Worker processes for the trial jobs.
    """
    settings = run_settings(config)
    ms = measure_spectra(settings, workers=workers)
    plant_set = arm_plant_set(config)
    n = settings.n_joints
    designs: dict[str, tuple[JointQDesign, ...]] = {}
    measured: dict[str, dict[str, Measured]] = {}
    couplings: dict[str, CoupledQDesign] = {}
    paper = tuple(settings.ilc_robust_cutoff_hz)
    for kind in kinds:
        ds = tuple(configured_joint_design(
            config, j, kind, spectra=ms.spectra[j], predict_alpha=ms.alpha[j],
            set_alphas=plant_set.ratios(j, N_ALPHA_POINTS), margin=margin) for j in range(n))
        per_joint = tuple(d.designed.cutoff_hz if d.designed is not None else paper[i] for i, d in enumerate(ds))
        couplings[kind] = coupled_design(config, plant_set, kind, per_joint, coupled=coupled,
                                         joint_ok=_joint_ok(config, kind, ds, ms, plant_set, margin),
                                         robot=settings.robot_model)
        designs[kind] = _restricted(config, kind, ds, couplings[kind].designed_cutoffs_hz, ms, plant_set, margin)
        if measure:
            designed = tuple(d.designed.cutoff_hz if d.designed is not None else paper[i]
                             for i, d in enumerate(designs[kind]))
            measured[kind] = {"paper": measure_ilc(settings, kind, paper, workers=workers),
                              "designed": measure_ilc(settings, kind, designed, workers=workers)}
    return QDesignResult(settings.robot_model, str(config["ilc"].get("law", "inversion")), float(margin), designs,
                         ms.floor_rms_deg, measured, couplings)
