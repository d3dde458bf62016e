"""Logged trials against the analysis: the next trial's input (``learn``) and the validation (``validate``).

Both use the runtime's own pieces, never a copy: the laws of
:func:`ctilc_runtime.experiment.jobs.learning_laws` (``LearningLaw.update``), and for the validation
:func:`ctilc_runtime.experiment.validation.validate` (``contraction_measured``, the verdict rules and
tolerances of ``ctilc run``).

Which plant the figures refer to
    The model is the coupled sampled loop of :mod:`ctilc_runtime.experiment.validation` with W =
    ``plant.coupling_M_inv_M0`` of the set's meta when present (``ctilc run`` writes the simulated arm's
    M^-1 M0), else W = diag(1 / ``plant.inertia_ratio``) of the configuration (the analysis's assumption;
    a real arm does not log its M^-1 M0).  The identified plant is the per-joint H1 estimate of
    :mod:`ctilc_runtime.experiment.identify`.

Which contraction definition applies (``definition`` in the JSON)
    ``noise_free``  the set names a noise-free companion (``related.noise_free``, as ``ctilc run``
                    writes): c = ||e^2 - e^1|| / ||e^1 - e^0|| on its trials 0, 1, 2 -- the operator M
                    on the repetitive disturbance alone, exactly run's figure;
    ``noisy``       only noisy trials (a real arm): the same ratio on the set's trials 0, 1, 2.  It
                    measures M plus the trial-to-trial change of the non-repetitive disturbance and of
                    what the law learned from it, so it exceeds the noise-free contraction by the noise
                    (run's ``noisy_contraction`` shows 0.25-0.5 against 0.04-0.23 on the simulated arm);
                    the prediction is then also the noise-free one, and a ``refuted`` may be the noise.

    The converged-error prediction is driven by the set's reference trials (``related.reference``: the
    same loop without ILC, as run's CT+DOB) when present, else by d^j = e^0 for every trial (trial 0
    has no ILC input: the repetitive assumption, noise of trial 0 repeated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import ILCDiverged, InvalidParameter
from ilc_analysis.ilc.convergence import LearningLaw, convergence

from ctilc_runtime.experiment.runtime_config import RunSettings, run_settings
from ctilc_runtime.experiment.identify import (ESTIMATOR, FrfEstimate, condition_on_identified, identify_frf,
                                               trial_differences)
from ctilc_runtime.experiment.jobs import learning_laws
from ctilc_runtime.experiment.trial_log import TrialSet, is_trial_set, read_meta, read_trial_set
from ctilc_runtime.experiment.trial_record import check_agreement, model_id, sha256_of
from ctilc_runtime.experiment.validation import (Validation, coupled_loop, inertia_ratio, rms, siso_plants,
                                                 validate)

__all__ = ["LoggedSetup", "setup_for", "next_input", "learn", "find_sets", "validate_set", "validate_folder",
           "SetValidation", "check_inputs", "check_desired", "UPDATE_RTOL", "DESIRED_ATOL_RAD"]

FloatArray = NDArray[np.float64]

#: Largest deviation of a logged input from the law's update of the previous trial, relative to the input's peak
#: per joint: ``run`` and ``learn`` reproduce it exactly (the CSV holds repr'd doubles), a controller logging
#: float32 is within 6e-8; a tampered trial (an input x3, zeroed, trials swapped) is off by O(1).
UPDATE_RTOL = 1e-6
#: Largest difference of q_d between the trials of a set and its companions (rad): far below an encoder count
#: (2 pi / 2^24 = 3.7e-7 rad); another trajectory differs by far more.
DESIRED_ATOL_RAD = 1e-9


@dataclass(frozen=True, eq=False)
class LoggedSetup:
    """A trial set with the settings, laws and model coupling it is analysed with."""

    trials: TrialSet
    settings: RunSettings
    laws: tuple[LearningLaw, ...]
    coupling: FloatArray
    coupling_source: str
    as_law: bool = False

    @property
    def advance(self) -> int:
        """Samples the error record is longer than the input (the law's advance)."""
        return self.laws[0].advance

    def inputs(self) -> list[FloatArray]:
        """The logged inputs on their n - advance samples (the last ``advance`` reach no recorded error)."""
        n = self.trials.trials[0].t_s.size - self.advance
        return [t.v[:n] for t in self.trials.trials]


def _settings(ts: TrialSet, config: str | Path | None, overrides: Sequence[str], robot: str | None,
              as_law: bool) -> RunSettings:
    from ctilc_runtime.experiment.arm_config import load_arm_config, requested_model

    path = config if config is not None else ts.config
    recorded_model = ts.recorded().get("robot.model")
    if not as_law and recorded_model is not None:          # before loading: another arm's keys would fail first
        model = model_id(requested_model(path, overrides, robot))
        if model != recorded_model:
            raise InvalidParameter(f"robot.model: expected {recorded_model!r} as {ts.meta_path} records (the trials "
                                   f"ran on it), got {model!r} from "
                                   f"{'--robot' if robot is not None else '--config/--set'}; pass --as-law to ask "
                                   f"what the configured law would have done")
    settings = run_settings(load_arm_config(path, overrides, robot=robot))
    if not math.isclose(settings.dt_s, ts.dt_s, rel_tol=1e-12):
        raise InvalidParameter(f"sampling.T_s: expected the logs' dt_s = {ts.dt_s!r} s of {ts.path / 'meta.toml'}, "
                               f"got {settings.dt_s!r} s in the configuration")
    if len(settings.controller.gains) != ts.n_joints:
        raise InvalidParameter(f"pd.kp: expected {ts.n_joints} joints as in {ts.path / 'meta.toml'}, got "
                               f"{len(settings.controller.gains)} in the configuration")
    if as_law:
        return settings
    if ts.version >= 2:
        _check_record(ts, settings, given=config is not None or bool(overrides) or robot is not None,
                      own_config=config is None)
        return settings
    info = ts.meta.get("ilc", {})
    for key, have in (("learning", settings.ilc_learning), ("robust_order", settings.ilc_robust_order),
                      ("robust_cutoff_hz", list(settings.ilc_robust_cutoff_hz))):
        if key in info and info[key] != have:
            raise InvalidParameter(f"ilc.{key}: expected {info[key]!r} as the logs' meta records, got {have!r} "
                                   f"in the configuration; pass --as-law to ask what the configured law would have done")
    return settings


def _check_record(ts: TrialSet, settings: RunSettings, *, given: bool, own_config: bool) -> None:
    """A v2 set: the configuration must rebuild the recorded law, controller and robot (trial_record)."""
    recorded = ts.recorded()
    source = "--config/--set/--robot" if given else f"the set's ilc.config ({ts.config})"
    check_agreement(recorded, settings, ts.kind, laws=learning_laws(settings, ts.kind), meta_path=ts.meta_path,
                    source=source)
    if own_config and ts.config is not None and "config_sha256" in recorded:
        have = sha256_of(ts.config.read_bytes())
        if have != recorded["config_sha256"]:
            raise InvalidParameter(f"ilc.config: expected the file the trials ran with (SHA-256 "
                                   f"{str(recorded['config_sha256'])[:16]}... as {ts.meta_path} records), got "
                                   f"{str(ts.config)!r} with SHA-256 {have[:16]}... (changed since the run)")


def setup_for(ts: TrialSet, *, config: str | Path | None = None, overrides: Sequence[str] = (),
              robot: str | None = None, as_law: bool = False) -> LoggedSetup:
    """Settings, laws and the model's coupling for a trial set (module docstring).

    A v2 set's recorded law, controller and robot must agree with the configuration (``--config``, else the
    set's ``ilc.config``, plus ``--set`` and ``--robot``); ``as_law`` skips that check: what would the
    configured law have done with these trials.
    """
    if ts.kind not in ("control", "command"):
        raise InvalidParameter(f"{ts.path / 'meta.toml'}: key 'ilc.kind': expected 'control' or 'command' for "
                               f"learning or validation, got {ts.kind!r}")
    settings = _settings(ts, config, overrides, robot, as_law)
    laws = learning_laws(settings, ts.kind)
    if ts.coupling is not None:
        coupling, source = ts.coupling, f"plant.coupling_M_inv_M0 of {ts.path / 'meta.toml'}"
    else:
        alpha = np.asarray(settings.config.get("plant.inertia_ratio"), dtype=np.float64)
        coupling, source = np.diag(1.0 / alpha), "diag(1 / plant.inertia_ratio) of the configuration"
    return LoggedSetup(ts, settings, laws, coupling, source, as_law)


def _update(laws: Sequence[Any], v: FloatArray, e: FloatArray) -> FloatArray:
    return np.column_stack([law.update(v[:, i], e[:, i]) for i, law in enumerate(laws)])


def next_input(setup: LoggedSetup, trial: int = -1) -> FloatArray:
    """v^{k+1} = law.update(v^k, e^k) per joint from logged trial ``trial`` (n - advance samples)."""
    tr = setup.trials.trials[trial]
    v = setup.inputs()[trial]
    out = _update(setup.laws, v, tr.error_rad)
    bad = ~np.isfinite(out)
    if bad.any():                          # e.g. an unstable learning filter: no input file of NaN (review)
        k, j = np.argwhere(bad)[0]
        raise ILCDiverged("the learning law's next input is not finite", joint=int(j) + 1,
                          iteration=int(trial % len(setup.trials.trials)) + 1, time_s=float(tr.t_s[k]))
    return out


def check_inputs(setup: LoggedSetup, ts: TrialSet | None = None) -> None:
    """Raise unless every trial's input is the law's update of the previous trial (to :data:`UPDATE_RTOL`).

    Trial k + 1 of a set ``ctilc run`` (or a controller applying ``ctilc learn``) logged carries
    v^{k+1} = update(v^k, e^k) on its first n - advance samples and 0 after them; an input scaled, zeroed or
    taken from another trial (reliability review: ``validate`` gave the same verdicts on such logs) is refused naming
    the trial, the joint and the row.
    """
    ts = setup.trials if ts is None else ts
    n_in = ts.trials[0].t_s.size - setup.advance
    name = setup.settings.config["ilc"].get("law", "inversion")
    for prev, cur in zip(ts.trials, ts.trials[1:]):
        want = _update(setup.laws, prev.v[:n_in], prev.error_rad)
        got = cur.v
        for j, joint in enumerate(ts.joints):
            dev = np.abs(got[:n_in, j] - want[:, j])
            scale = max(float(np.max(np.abs(want[:, j]))), float(np.max(np.abs(got[:n_in, j]))))
            k = int(np.argmax(dev))
            tail = np.flatnonzero(got[n_in:, j])
            if dev[k] > UPDATE_RTOL * scale or not np.isfinite(dev[k]) or tail.size:
                row = k + 1 if not tail.size else n_in + int(tail[0]) + 1
                got_text = (f"{got[n_in + int(tail[0]), j]!r} in the last {setup.advance} rows, which no recorded error "
                            f"reaches" if tail.size else f"a deviation of {dev[k]:.3g} {ts.v_unit} (input peak "
                            f"{scale:.3g})")
                raise InvalidParameter(
                    f"{cur.path}: column 'v.{joint}', row {row}: expected trial {cur.index}'s input to be the "
                    f"law's update of trial {prev.index} (ilc.law = {name!r}, to {UPDATE_RTOL:g} relative), got "
                    f"{got_text}; the logs were altered or ran another law (--as-law judges them anyway)")


def check_desired(reference: TrialSet, others: Sequence[TrialSet]) -> None:
    """Raise unless every trial of ``reference`` and of its companions tracks trial 0's q_d (to 1e-9 rad)."""
    q0 = reference.trials[0].q_d_rad
    for ts in (reference, *others):
        for tr in ts.trials:
            if tr is reference.trials[0]:
                continue
            dev = np.abs(tr.q_d_rad - q0)
            if np.max(dev) > DESIRED_ATOL_RAD:
                k, j = (int(x) for x in np.unravel_index(int(np.argmax(dev)), dev.shape))
                raise InvalidParameter(f"{tr.path}: column 'q_d.{ts.joints[j]}', row {k + 1}: expected the desired "
                                       f"trajectory of {reference.trials[0].path} (one q_d for every trial and "
                                       f"companion set, to {DESIRED_ATOL_RAD:g} rad), got a difference of "
                                       f"{dev[k, j]:.3g} rad (trial {tr.index}, joint {ts.joints[j]})")


def _check_errors(ts: TrialSet) -> None:
    """A joint whose error is 0 in every row of every trial (q = q_d) has no contraction to measure: bad input."""
    zero = np.all([np.all(e == 0.0, axis=0) for e in ts.errors_rad()], axis=0)
    if zero.any():
        j = int(np.argmax(zero))
        raise InvalidParameter(f"{ts.path}: columns 'q.{ts.joints[j]}' and 'q_d.{ts.joints[j]}': expected a measured "
                               f"tracking error, got q = q_d in every row of every trial (nothing to validate)")


def learn(setup: LoggedSetup, *, trial: int = -1) -> dict[str, Any]:
    """The next input, the law, its verdicts on the configured plant and the predicted next error."""
    ts, s = setup.trials, setup.settings
    k = trial % len(ts.trials)
    v_next = next_input(setup, k)
    plant = coupled_loop(s.controller, ts.kind, setup.coupling)
    n = ts.trials[k].t_s.size
    e_k = ts.trials[k].error_rad
    e_pred = e_k + plant.apply(v_next - setup.inputs()[k], n)      # e^{k+1} = e^k + P (v^{k+1} - v^k)
    alpha = inertia_ratio(setup.coupling)
    verdicts = [{"joint": i + 1, "name": ts.joints[i], "alpha": float(alpha[i]),
                 "sampled": convergence(law, p).to_dict()}
                for i, (law, p) in enumerate(zip(setup.laws, siso_plants(s.controller, ts.kind, alpha)))]
    return {"v": v_next, "from_trial": k, "next_trial": k + 1,
            "law": {"name": str(s.config["ilc"].get("law", "inversion")), "kind": ts.kind, "learning": s.ilc_learning, "robust_order": s.ilc_robust_order,
                    "robust_cutoff_hz": list(s.ilc_robust_cutoff_hz), "zero_phase": s.ilc_zero_phase,
                    "advance": setup.advance, "unit": ts.v_unit},
            "plant": {"coupling_source": setup.coupling_source, "inertia_ratio": alpha.tolist(),
                      "model": "coupled sampled loop (PD + DOB + delay), W = M^-1 M0"},
            "verdicts": verdicts, "holds": all(v["sampled"]["holds"] for v in verdicts),
            "last_rms_deg": np.degrees(rms(e_k)).tolist(),
            "predicted_next_rms_deg": np.degrees(rms(e_pred)).tolist(),
            "as_law": setup.as_law, "format_version": ts.version, "notes": list(ts.notes)}


def find_sets(folder: str | Path) -> list[Path]:
    """The trial sets to validate under ``folder``: itself, or its ``*/trials`` ILC sets (a run's --out)."""
    folder = Path(folder)
    if is_trial_set(folder):
        return [folder]
    found = sorted(p.parent for p in folder.glob("*/trials/meta.toml"))
    if not found:
        raise InvalidParameter(f"--trials: expected a trial-log folder with meta.toml or a ctilc run folder with "
                               f"*/trials/meta.toml, got {str(folder)!r}")
    return found


@dataclass(frozen=True, eq=False)
class SetValidation:
    """The validation of one logged ILC trial set (JSON: :meth:`to_dict`)."""

    setup: LoggedSetup
    definition: str
    reference: str
    validation: Validation
    frf: tuple[FrfEstimate, ...]
    identified: tuple[Any, ...]
    model_frf: tuple[NDArray[np.complex128], ...]
    notes: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        """Every joint validated and the ILC condition holds on every identified plant (fail closed)."""
        return all(self.validation.passed) and all(c.holds for c in self.identified)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``validation`` has run's keys."""
        ts = self.setup.trials
        ident = {"method": ESTIMATOR, "confidence": self.frf[0].confidence, "pairs_used": self.frf[0].pairs_used,
                 "hinf_upper": [c.hinf_upper for c in self.identified],
                 "hinf_lower": [c.hinf_lower for c in self.identified],
                 "hinf_upper_below_cutoff": [c.hinf_upper_below_cutoff for c in self.identified],
                 "holds": [c.holds for c in self.identified],
                 "model_within_confidence": [c.model_within_confidence for c in self.identified],
                 "joints": [dict(est.to_dict(), **c.to_dict(), joint=i + 1, name=ts.joints[i],
                                 model_re=m.real.tolist(), model_im=m.imag.tolist())
                            for i, (est, c, m) in enumerate(zip(self.frf, self.identified, self.model_frf))]}
        return {"trials": str(ts.path), "name": ts.name, "kind": ts.kind, "joints": list(ts.joints),
                "n_trials": len(ts.trials), "definition": self.definition, "reference": self.reference,
                "plant": {"coupling_source": self.setup.coupling_source,
                          "inertia_ratio": inertia_ratio(self.setup.coupling).tolist()},
                "validation": self.validation.to_dict(), "identified": ident, "passed": self.passed,
                "as_law": self.setup.as_law, "format_version": ts.version, "notes": list(self.notes)}


def _companion(ts: TrialSet, key: str, *, kind: str, noise: bool, min_trials: int) -> TrialSet | None:
    """The companion set ``related.<key>`` names (None when the meta names none; a named but missing folder is
    refused: reliability review, it silently switched to the noisy definition)."""
    if key not in ts.meta.get("related", {}):
        return None
    path = ts.related[key]
    if not is_trial_set(path):
        raise InvalidParameter(f"{ts.meta_path}: key 'related.{key}': expected a trial-log folder with meta.toml, "
                               f"got {str(path)!r} ({'no meta.toml' if path.is_dir() else 'missing'})")
    other = read_trial_set(path, min_trials=min_trials)
    if other.kind != kind or other.noise != noise or other.joints != ts.joints or \
            other.trials[0].t_s.size != ts.trials[0].t_s.size or other.dt_s != ts.dt_s:
        raise InvalidParameter(f"{ts.meta_path}: key 'related.{key}': expected a set of kind {kind!r}, "
                               f"noise = {str(noise).lower()}, the same joints, dt_s and trial length, got {other.path}")
    mine, theirs = ts.recorded(), other.recorded()
    for k in sorted(set(mine) & set(theirs) - {"config_sha256"}):
        if mine[k] != theirs[k]:
            raise InvalidParameter(f"{other.meta_path}: key {k!r}: expected {mine[k]!r} as the set it accompanies "
                                   f"records ({ts.meta_path}), got {theirs[k]!r}"[:400])
    return other


def _check_trial0(setup: LoggedSetup) -> None:
    v0 = setup.inputs()[0]
    if np.any(v0 != 0.0):
        i = int(np.argmax(np.max(np.abs(v0), axis=0)))
        raise InvalidParameter(f"{setup.trials.trials[0].path}: column 'v.{setup.trials.joints[i]}': expected trial "
                               f"0 without ILC input (all zeros) for validate, got max |v| = {np.max(np.abs(v0)):.3g}")


def _checked_sets(path: str | Path, *, config: str | Path | None, overrides: Sequence[str], robot: str | None,
                  as_law: bool) -> tuple[LoggedSetup, TrialSet | None, TrialSet | None]:
    """The set, its noise-free and reference companions, every consistency check done (bad input: exit 2)."""
    ts = read_trial_set(path, min_trials=2)
    nf = _companion(ts, "noise_free", kind=ts.kind, noise=False, min_trials=3)
    if nf is None and len(ts.trials) < 3:      # the set itself then gives the contraction's e^0, e^1, e^2
        raise InvalidParameter(f"--trials: expected at least 3 trial files trial_000.csv ... in {str(path)!r} "
                               f"(or 2 with a noise-free companion set of 3), got {len(ts.trials)}")
    setup = setup_for(ts, config=config, overrides=overrides, robot=robot, as_law=as_law)
    _check_trial0(setup)
    ref = _companion(ts, "reference", kind="none", noise=ts.noise, min_trials=len(ts.trials))
    check_desired(ts, [s for s in (nf, ref) if s is not None])
    if not as_law:                  # under another law the logged inputs are, by design, not its updates
        check_inputs(setup)
        if nf is not None:
            check_inputs(setup, nf)
    _check_errors(ts)
    return setup, nf, ref


def validate_set(path: str | Path, *, config: str | Path | None = None, overrides: Sequence[str] = (),
                 fir_samples: int | None = None, confidence: float = 0.95, pairs: str = "first",
                 robot: str | None = None, as_law: bool = False) -> SetValidation:
    """Validate one logged ILC trial set against the analysis and identify its plant (module docstring).

    Before anything is judged, the set must be consistent (bad input otherwise): a v2 set's recorded law and
    controller agree with the configuration (unless ``as_law``), trial 0 has no input, every trial's input is
    the law's update of the previous one (unless ``as_law``), one q_d across trials and companions, and a
    non-zero measured error.
    """
    if pairs not in ("first", "all"):
        raise InvalidParameter(f"--pairs: expected 'first' or 'all', got {pairs!r}")
    setup, nf, ref = _checked_sets(path, config=config, overrides=overrides, robot=robot, as_law=as_law)
    ts, s = setup.trials, setup.settings
    contraction_set = LoggedSetup(nf, s, setup.laws, setup.coupling, setup.coupling_source) if nf else setup
    errors = ts.errors_rad()
    references = ref.errors_rad()[:len(errors)] if ref else [errors[0]] * len(errors)
    tol = {"contraction_abs_tol": s.contraction_abs_tol, "contraction_rel_tol": s.contraction_rel_tol,
           "converged_tol": s.converged_tol}
    val = validate(ts.kind, setup.laws, s.controller, setup.coupling,
                   noise_free_errors=contraction_set.trials.errors_rad()[:3],
                   noise_free_v1=contraction_set.inputs()[1], ilc_errors=errors, reference_errors=references,
                   tolerances=tol)
    dv, de = trial_differences(setup.inputs(), errors)
    if pairs == "first":        # later input changes are mostly the learned noise of the trial before (identify.py)
        dv, de = dv[:1], de[:1]
    siso = siso_plants(s.controller, ts.kind, inertia_ratio(setup.coupling))
    frfs, conds, models = [], [], []
    for i, law in enumerate(setup.laws):
        est = identify_frf([x[:, i] for x in dv], [x[:, i] for x in de], dt_s=ts.dt_s, fir_samples=fir_samples,
                           confidence=confidence)
        frfs.append(est)
        conds.append(condition_on_identified(law, est, model=siso[i], below_hz=s.ilc_robust_cutoff_hz[i]))
        models.append(siso[i].freqresp(2 * np.pi * est.f_hz))
    notes = tuple(dict.fromkeys(ts.notes + (nf.notes if nf else ()) + (ref.notes if ref else ())))
    return SetValidation(setup, "noise_free" if nf else "noisy",
                         "related.reference" if ref else "d^j = e^0 (repetitive assumption)", val,
                         tuple(frfs), tuple(conds), tuple(models), notes)


def validate_folder(folder: str | Path, **options: Any) -> list[SetValidation]:
    """Every noisy ILC set under ``folder`` (:func:`find_sets`; noise-free and reference sets are companions)."""
    paths = find_sets(folder)
    out = []
    for path in paths:
        meta = read_meta(path)
        if len(paths) > 1 and (meta.get("ilc", {}).get("kind") == "none" or meta.get("trials", {}).get("noise") is False):
            continue                                # companions of the ILC sets of a run folder
        out.append(validate_set(path, **options))
    if not out:
        raise InvalidParameter(f"--trials: expected at least one ILC trial set (ilc.kind control or command) in "
                               f"{str(folder)!r}, got none")
    return out
