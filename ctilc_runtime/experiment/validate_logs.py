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

from ctilc_runtime.experiment.runtime_config import RunSettings, load_runtime_config, run_settings
from ctilc_runtime.experiment.identify import (ESTIMATOR, FrfEstimate, condition_on_identified, identify_frf,
                                               trial_differences)
from ctilc_runtime.experiment.jobs import learning_laws
from ctilc_runtime.experiment.trial_log import TrialSet, is_trial_set, read_meta, read_trial_set
from ctilc_runtime.experiment.validation import (Validation, coupled_loop, inertia_ratio, rms, siso_plants,
                                                 validate)

__all__ = ["LoggedSetup", "setup_for", "next_input", "learn", "find_sets", "validate_set", "validate_folder",
           "SetValidation"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class LoggedSetup:
    """A trial set with the settings, laws and model coupling it is analysed with."""

    trials: TrialSet
    settings: RunSettings
    laws: tuple[LearningLaw, ...]
    coupling: FloatArray
    coupling_source: str

    @property
    def advance(self) -> int:
        """Samples the error record is longer than the input (the law's advance)."""
        return self.laws[0].advance

    def inputs(self) -> list[FloatArray]:
        """The logged inputs on their n - advance samples (the last ``advance`` reach no recorded error)."""
        n = self.trials.trials[0].t_s.size - self.advance
        return [t.v[:n] for t in self.trials.trials]


def _settings(ts: TrialSet, config: str | Path | None, overrides: Sequence[str]) -> RunSettings:
    path = config if config is not None else ts.config
    settings = run_settings(load_runtime_config(path, overrides))
    if not math.isclose(settings.dt_s, ts.dt_s, rel_tol=1e-12):
        raise InvalidParameter(f"sampling.T_s: expected the logs' dt_s = {ts.dt_s!r} s of {ts.path / 'meta.toml'}, "
                               f"got {settings.dt_s!r} s in the configuration")
    if len(settings.controller.gains) != ts.n_joints:
        raise InvalidParameter(f"pd.kp: expected {ts.n_joints} joints as in {ts.path / 'meta.toml'}, got "
                               f"{len(settings.controller.gains)} in the configuration")
    info = ts.meta.get("ilc", {})
    for key, have in (("learning", settings.ilc_learning), ("robust_order", settings.ilc_robust_order),
                      ("robust_cutoff_hz", list(settings.ilc_robust_cutoff_hz))):
        if key in info and info[key] != have:
            raise InvalidParameter(f"ilc.{key}: expected {info[key]!r} as the logs' meta records, got {have!r} "
                                   f"in the configuration")
    return settings


def setup_for(ts: TrialSet, *, config: str | Path | None = None, overrides: Sequence[str] = ()) -> LoggedSetup:
    """Settings, laws and the model's coupling for a trial set (module docstring)."""
    if ts.kind not in ("control", "command"):
        raise InvalidParameter(f"{ts.path / 'meta.toml'}: key 'ilc.kind': expected 'control' or 'command' for "
                               f"learning or validation, got {ts.kind!r}")
    settings = _settings(ts, config, overrides)
    laws = learning_laws(settings, ts.kind)
    if ts.coupling is not None:
        coupling, source = ts.coupling, f"plant.coupling_M_inv_M0 of {ts.path / 'meta.toml'}"
    else:
        alpha = np.asarray(settings.config.get("plant.inertia_ratio"), dtype=np.float64)
        coupling, source = np.diag(1.0 / alpha), "diag(1 / plant.inertia_ratio) of the configuration"
    return LoggedSetup(ts, settings, laws, coupling, source)


def next_input(setup: LoggedSetup, trial: int = -1) -> FloatArray:
    """v^{k+1} = law.update(v^k, e^k) per joint from logged trial ``trial`` (n - advance samples)."""
    tr = setup.trials.trials[trial]
    v = setup.inputs()[trial]
    e = tr.error_rad
    out = np.column_stack([law.update(v[:, i], e[:, i]) for i, law in enumerate(setup.laws)])
    bad = ~np.isfinite(out)
    if bad.any():                          # e.g. an unstable learning filter: no input file of NaN (review)
        k, j = np.argwhere(bad)[0]
        raise ILCDiverged("the learning law's next input is not finite", joint=int(j) + 1,
                          iteration=int(trial % len(setup.trials.trials)) + 1, time_s=float(tr.t_s[k]))
    return out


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
            "predicted_next_rms_deg": np.degrees(rms(e_pred)).tolist()}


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
                "validation": self.validation.to_dict(), "identified": ident, "passed": self.passed}


def _companion(ts: TrialSet, key: str, *, kind: str, noise: bool, min_trials: int) -> TrialSet | None:
    path = ts.related.get(key)
    if path is None or not is_trial_set(path):
        return None
    other = read_trial_set(path, min_trials=min_trials)
    if other.kind != kind or other.noise != noise or other.joints != ts.joints or \
            other.trials[0].t_s.size != ts.trials[0].t_s.size:
        raise InvalidParameter(f"{ts.path / 'meta.toml'}: key 'related.{key}': expected a set of kind {kind!r}, "
                               f"noise = {str(noise).lower()}, the same joints and trial length, got {other.path}")
    return other


def _check_trial0(setup: LoggedSetup) -> None:
    v0 = setup.inputs()[0]
    if np.any(v0 != 0.0):
        i = int(np.argmax(np.max(np.abs(v0), axis=0)))
        raise InvalidParameter(f"{setup.trials.trials[0].path}: column 'v.{setup.trials.joints[i]}': expected trial "
                               f"0 without ILC input (all zeros) for validate, got max |v| = {np.max(np.abs(v0)):.3g}")


def validate_set(path: str | Path, *, config: str | Path | None = None, overrides: Sequence[str] = (),
                 fir_samples: int | None = None, confidence: float = 0.95, pairs: str = "first") -> SetValidation:
    """Validate one logged ILC trial set against the analysis and identify its plant (module docstring)."""
    if pairs not in ("first", "all"):
        raise InvalidParameter(f"--pairs: expected 'first' or 'all', got {pairs!r}")
    ts = read_trial_set(path, min_trials=2)
    nf = _companion(ts, "noise_free", kind=ts.kind, noise=False, min_trials=3)
    if nf is None and len(ts.trials) < 3:      # the set itself then gives the contraction's e^0, e^1, e^2
        raise InvalidParameter(f"--trials: expected at least 3 trial files trial_000.csv ... in {str(path)!r} "
                               f"(or 2 with a noise-free companion set of 3), got {len(ts.trials)}")
    setup = setup_for(ts, config=config, overrides=overrides)
    _check_trial0(setup)
    s = setup.settings
    ref = _companion(ts, "reference", kind="none", noise=ts.noise, min_trials=len(ts.trials))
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
    return SetValidation(setup, "noise_free" if nf else "noisy",
                         "related.reference" if ref else "d^j = e^0 (repetitive assumption)", val,
                         tuple(frfs), tuple(conds), tuple(models))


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
