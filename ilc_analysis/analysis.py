"""The stability report of all joints: lemma, DOB and ILC verdicts.

For each joint and each ILC type the derived law (plant inversion of the
paper's impulse-invariant nominal model, robust filter Q) is evaluated
against

* ``nominal``: the impulse-invariant model the paper uses;
* ``sampled``: the loop the controller really drives (ZOH-held plant,
  discrete PD and DOB, ``plant.delay_samples``, ``plant.inertia_ratio``);
* ``perturbed``: the sampled loop with the inertia ratio halved and
  doubled, the DOB cutoff halved and doubled, and one more sample of delay.

Verdicts that decide the exit status: the lemma check, DOB properness and
sampled-loop stability, and both ILC conditions on ``nominal`` and
``sampled``.  Perturbed plants are reported as robustness information.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .config import Config
from .discretize import impulse_invariant
from .dob import design_q, dob_filters
from .gain_check import GainCheck, check_gain_pair
from .ilc import Convergence, LearningLaw, convergence, make_law
from .ilc_filters import causality_requirement, robust_filter
from .loops import PdGains, loop_G, loop_Gr
from .properties import Verdict, system_properties
from .sampled import discretize_dob, sampled_loop_ss
from .systems import Lti

__all__ = ["IlcVerdicts", "JointAnalysis", "Analysis", "analyze", "joint_plants", "E_INF_FREQUENCIES_HZ"]

E_INF_FREQUENCIES_HZ = (1.0, 3.0, 10.0)
KINDS = ("control", "command")


@dataclass(frozen=True)
class IlcVerdicts:
    """ILC conditions of one type on one joint."""

    kind: str
    nominal: Convergence
    sampled: Convergence
    perturbed: dict[str, Convergence]
    causality: dict[str, Any]
    e_inf_gain: dict[str, float]

    @property
    def holds(self) -> bool:
        """Both the nominal and the sampled condition hold."""
        return self.nominal.holds and self.sampled.holds

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``nominal`` and ``sampled`` per the analyze contract)."""
        return {"nominal": self.nominal.to_dict(), "sampled": self.sampled.to_dict(),
                "perturbed": {k: v.to_dict() for k, v in self.perturbed.items()},
                "holds": self.holds, "causality": self.causality, "e_inf_gain": self.e_inf_gain}


@dataclass(frozen=True)
class JointAnalysis:
    """All verdicts of one joint."""

    joint: int
    gains: PdGains
    lemma: GainCheck
    dob_proper: bool
    sampled_stable: Verdict
    sampled_spectral_radius: float
    ilc: dict[str, IlcVerdicts]

    @property
    def holds(self) -> bool:
        """Every deciding verdict of this joint holds (the lemma check includes sampling/invertibility)."""
        return (self.lemma.usable and self.dob_proper and self.sampled_stable.holds
                and all(v.holds for v in self.ilc.values()))

    @property
    def sampling(self) -> dict[str, Any]:
        """Pathological-sampling verdict of the joint's PD loop (:mod:`ilc_analysis.sampling`)."""
        s = self.lemma.sampling
        return {"pathological": s.pathological, "reason": s.reason} if s is not None else {}

    @property
    def invertibility(self) -> dict[str, Any]:
        """Gain/condition of L = (z P)^{-1} for G_bar and Gr_bar; ``holds`` when both hold."""
        inv = self.lemma.invertibility
        reasons = "; ".join(f"{k}_bar: {v.reason}" for k, v in inv.items())
        return {"holds": all(v.holds for v in inv.values()), "reason": reasons,
                **{k: v.to_dict() for k, v in inv.items()}}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        lem = self.lemma.to_dict()
        return {"joint": self.joint, "kp": self.gains.kp, "kd": self.gains.kd, "zeta": self.gains.zeta,
                "lemma": {"passes": lem["passes"], "critically_damped": lem["critically_damped"],
                          "G": {k: lem["G"][k] for k in ("relative_degree", "minimum_phase", "zeros", "stable")},
                          "Gr": {k: lem["Gr"][k] for k in ("relative_degree", "minimum_phase", "zeros", "stable")}},
                "dob": {"proper": self.dob_proper, "sampled_stable": self.sampled_stable.holds,
                        "sampled_reason": self.sampled_stable.reason,
                        "sampled_spectral_radius": (self.sampled_spectral_radius
                                                    if np.isfinite(self.sampled_spectral_radius) else None)},
                "ilc": {k: v.to_dict() for k, v in self.ilc.items()}, "holds": self.holds,
                "sampling": self.sampling, "invertibility": self.invertibility}


@dataclass(frozen=True)
class Analysis:
    """The whole stability report."""

    joints: list[JointAnalysis]
    config: dict[str, Any] = field(default_factory=dict)

    @property
    def holds(self) -> bool:
        """Every deciding verdict of every joint holds."""
        return all(j.holds for j in self.joints)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the ``ctilc analyze --json`` contract)."""
        return {"holds": self.holds, "joints": [j.to_dict() for j in self.joints], "config": self.config}


def _q_of(config: Config, joint: int) -> LearningLaw | Any:
    dt = config.get("sampling.T_s")
    return robust_filter(config.get("ilc.robust_order"), config.joint("ilc.robust_cutoff_hz", joint), dt,
                         zero_phase=config.get("ilc.zero_phase"))


def joint_plants(config: Config, joint: int, *, alpha_scale: float = 1.0, cutoff_scale: float = 1.0,
                 extra_delay: int = 0) -> tuple[Any, Any]:
    """(SampledLoop, gains) of one joint for the configuration, optionally perturbed."""
    dt = config.get("sampling.T_s")
    gains = PdGains(kp=config.joint("pd.kp", joint), kd=config.joint("pd.kd", joint))
    dob = None
    if config.get("dob.enabled"):
        q = design_q(config.get("dob.order"), config.joint("dob.cutoff_hz", joint) * cutoff_scale)
        dob = discretize_dob(q, dt_s=dt, method=config.get("dob.method"))
    loop = sampled_loop_ss(gains, dob, dt_s=dt, alpha=config.joint("plant.inertia_ratio", joint) * alpha_scale,
                           delay_samples=config.get("plant.delay_samples") + extra_delay)
    return loop, gains


def _e_inf_gain(law: LearningLaw, plant: Lti) -> dict[str, float]:
    w = 2 * np.pi * np.asarray(E_INF_FREQUENCIES_HZ)
    q = law.q.freqresp(w)
    e_op = q * (1.0 + law.sign * law.k.freqresp(w) * plant.freqresp(w))
    return {f"{f:g}_hz": float(v) for f, v in zip(E_INF_FREQUENCIES_HZ, np.abs((1.0 - q) / (1.0 - e_op)))}


def _failed(kind: str, reason: str) -> IlcVerdicts:
    bad = Convergence(float("inf"), False, float("-inf"), float("nan"), None, reason)
    return IlcVerdicts(kind, bad, bad, {}, {}, {})


def _ilc_verdicts(config: Config, joint: int, kind: str, loops: dict[str, Any] | None,
                  gains: PdGains) -> IlcVerdicts:
    dt = config.get("sampling.T_s")
    nominal = impulse_invariant((loop_G if kind == "control" else loop_Gr)(gains), dt)
    mp = system_properties(nominal).minimum_phase
    if not mp.holds:
        return _failed(kind, f"nominal plant not invertible by plant inversion: {mp.reason}")
    if loops is None:
        return _failed(kind, "the sampled loop cannot be realized: the DOB filters of (5) are improper")
    law = make_law(kind, nominal, _q_of(config, joint), variant=config.get("ilc.learning"))
    inp = "u_ilc" if kind == "control" else "r"
    sampled = loops["sampled"].lti(inp)
    perturbed = {name: convergence(law, loop.lti(inp)) for name, loop in loops.items() if name != "sampled"}
    rd = 1 if kind == "control" else 0
    q_rd = law.q.causal.poles().size - law.q.causal.zeros().size
    need = causality_requirement(rd, variant=config.get("ilc.learning"))
    causality = {"robust_filter_relative_degree": int(q_rd), "required_for_causal_QzL": need,
                 "causal_if_implemented_causally": bool(q_rd >= need and not law.q.zero_phase),
                 "implementation": "offline: the whole recorded trial is filtered between trials"}
    return IlcVerdicts(kind, convergence(law, nominal), convergence(law, sampled), perturbed, causality,
                       _e_inf_gain(law, sampled))


def _perturbed_loops(config: Config, joint: int) -> dict[str, Any]:
    loops = {"sampled": joint_plants(config, joint)[0],
             "inertia_x0.5": joint_plants(config, joint, alpha_scale=0.5)[0],
             "inertia_x2": joint_plants(config, joint, alpha_scale=2.0)[0],
             "delay_plus_1": joint_plants(config, joint, extra_delay=1)[0]}
    if config.get("dob.enabled"):
        nyq = 0.5 / config.get("sampling.T_s")
        loops["dob_cutoff_x0.5"] = joint_plants(config, joint, cutoff_scale=0.5)[0]
        if 2.0 * config.joint("dob.cutoff_hz", joint) < nyq:
            loops["dob_cutoff_x2"] = joint_plants(config, joint, cutoff_scale=2.0)[0]
    return loops


def analyze_joint(config: Config, joint: int) -> JointAnalysis:
    """All verdicts of 0-based ``joint``; a failing verdict never raises."""
    gains = PdGains(kp=config.joint("pd.kp", joint), kd=config.joint("pd.kd", joint))
    lemma = check_gain_pair(gains.kp, gains.kd, config.get("sampling.T_s"))
    proper = (dob_filters(design_q(config.get("dob.order"), config.joint("dob.cutoff_hz", joint))).proper
              if config.get("dob.enabled") else True)
    if not proper:
        ilc = {k: _ilc_verdicts(config, joint, k, None, gains) for k in KINDS}
        why = Verdict(False, f"DOB filters of (5) improper for order {config.get('dob.order')} (needs >= 2)")
        return JointAnalysis(joint + 1, gains, lemma, False, why, float("nan"), ilc)
    loops = _perturbed_loops(config, joint)
    ilc = {k: _ilc_verdicts(config, joint, k, loops, gains) for k in KINDS}
    return JointAnalysis(joint + 1, gains, lemma, proper, loops["sampled"].stability(),
                         loops["sampled"].spectral_radius(), ilc)


def analyze(config: Config) -> Analysis:
    """The stability report for every joint of ``config``.

    Examples
    --------
    >>> from ilc_analysis.config import load_config
    >>> a = analyze(load_config())
    >>> len(a.joints), a.holds
    (6, True)
    """
    n = len(config.get("pd.kp"))
    return Analysis([analyze_joint(config, j) for j in range(n)], config.to_dict())
