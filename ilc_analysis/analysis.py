"""The stability report of all joints: lemma, DOB and ILC verdicts.

For each joint and each ILC type the derived law (plant inversion of the
paper's impulse-invariant nominal model, robust filter Q) is evaluated
against

* ``nominal``: the impulse-invariant model the paper uses;
* ``sampled``: the loop the controller really drives (ZOH-held plant,
  discrete PD and DOB, ``plant.delay_samples``), worst case over the
  inertia ratios of the plant set: with a :class:`~ilc_analysis.verdicts.plant_set.PlantSet`
  (the arm's ranges, computed by the runtime) :data:`N_ALPHA_POINTS` ratios
  spanning each joint's range, endpoints included; without one the
  configured ``plant.inertia_ratio``;
* ``perturbed``: the sampled loop at that worst ratio with the inertia
  ratio halved and doubled, the DOB cutoff halved and doubled, and one more
  sample of delay;
* ``coupled`` (with a plant set): the multi-joint condition with the arm's
  W = M^-1 M0 frozen at each coupling sample (:mod:`ilc_analysis.ilc.coupled`).

Verdicts that decide the exit status: the lemma check (with sampling and
invertibility), DOB properness and sampled-loop stability, both ILC
conditions on ``nominal`` and ``sampled``, and the coupled arm: its
``converges`` verdict (some certified ||E^j||_inf < 1,
:mod:`ilc_analysis.prediction.transient`), or with ``require="monotone"``
the monotone condition ||E||_inf < 1 (``coupled_holds``, decided on the
upper end of its interval); both fail closed like the others.  Perturbed
plants are reported beside them.  On the paper's arm with the default
mismatch the coupled norm exceeds 1 (joint 1 drives joint 4 through
W_41 ~ -0.8 near Q's cutoff): monotone convergence of the coupled arm is not
certified, but ||E^3||_inf (control) and ||E^4||_inf (command) are below 1:
the arm converges, the error growing by at most 29 % / 50 % first.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ilc_analysis.compute.blas_threads import single_threaded_blas
from ilc_analysis.arguments import deprecated_alias
from ilc_analysis.config.schema import Config, load_config
from ilc_analysis.exceptions import ConfigError, InvalidParameter, InvalidType
from ilc_analysis.ilc.coupled import CoupledCondition, coupled_condition
from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.dob.observer import design_q, dob_filters
from ilc_analysis.verdicts.gain_check import GainCheck, check_gain_pair
from ilc_analysis.ilc.convergence import Convergence, LearningLaw, convergence, make_law
from ilc_analysis.ilc.filters import causality_requirement, robust_filter
from ilc_analysis.ilc.configured_law import configured_law
from ilc_analysis.ilc.laws import frequency_terms
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from ilc_analysis.systems.properties import Verdict, system_properties
from ilc_analysis.verdicts.plant_set import PlantSet
from ilc_analysis.dob.sampled_loop import DiscreteDob, discretize_dob, loop_factor, sampled_loop_ss
from ilc_analysis.systems.lti import Lti
from ilc_analysis.compute.workers import run_tasks
from ilc_analysis.results import ShortRepr
from ilc_analysis.prediction.transient import CoupledTransient, coupled_transient

__all__ = ["IlcVerdicts", "JointAnalysis", "Analysis", "analyze", "joint_plants", "E_INF_FREQUENCIES_HZ"]

E_INF_FREQUENCIES_HZ = (1.0, 3.0, 10.0)
KINDS = ("control", "command")
#: Inertia ratios evaluated per joint range of a plant set (endpoints included).
N_ALPHA_POINTS = 5


@dataclass(frozen=True, repr=False)
class IlcVerdicts(ShortRepr):
    """ILC conditions of one type (``ilc_type``: "control" or "command") on one joint."""

    ilc_type: str
    nominal: Convergence
    sampled: Convergence
    perturbed: dict[str, Convergence]
    causality: dict[str, Any]
    e_inf_gain: dict[str, float]
    worst_inertia_ratio: float = float("nan")
    sampled_over_set: dict[float, float] = field(default_factory=dict)
    #: Lifted (finite-trial) verdicts of the configured law for the trial run (:func:`_lifted`), or None.
    lifted: dict[str, Any] | None = None

    kind = deprecated_alias("kind", "ilc_type")

    @property
    def holds(self) -> bool:
        """Both the nominal and the sampled condition hold."""
        return self.nominal.holds and self.sampled.holds

    def _sampled_dict(self) -> dict[str, Any]:
        fin = lambda x: float(x) if np.isfinite(x) else None  # noqa: E731
        return {**self.sampled.to_dict(), "worst_inertia_ratio": fin(self.worst_inertia_ratio),
                "plant": "sampled PD + DOB loop, worst case over the inertia ratios evaluated",
                "over_set": [[float(a), fin(h)] for a, h in self.sampled_over_set.items()]}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``nominal`` and ``sampled`` per the analyze contract)."""
        nominal = {**self.nominal.to_dict(),
                   "plant": "nominal: the paper's impulse-invariant model (G_bar control, Gr_bar command)"}
        return {"nominal": nominal, "sampled": self._sampled_dict(),
                "perturbed": {k: v.to_dict() for k, v in self.perturbed.items()},
                "holds": self.holds, "causality": self.causality, "e_inf_gain": self.e_inf_gain,
                **({} if self.lifted is None else {"lifted": self.lifted})}


@dataclass(frozen=True, repr=False)
class JointAnalysis(ShortRepr):
    """All verdicts of one joint."""

    joint: int
    gains: PdGains
    lemma: GainCheck
    dob_proper: bool
    sampled_stable: Verdict
    sampled_spectral_radius: float
    ilc: dict[str, IlcVerdicts]
    plant: dict[str, Any] = field(default_factory=dict)

    @property
    def holds(self) -> bool:
        """Every deciding verdict of this joint holds (the lemma check includes sampling/invertibility)."""
        return (self.lemma.holds and self.dob_proper and self.sampled_stable.holds
                and all(v.holds for v in self.ilc.values()))

    @property
    def sampling(self) -> dict[str, Any]:
        """Pathological-sampling verdict of the joint's PD loop (:mod:`ilc_analysis.verdicts.pathological_sampling`)."""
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
                "plant": self.plant, "ilc": {k: v.to_dict() for k, v in self.ilc.items()}, "holds": self.holds,
                "sampling": self.sampling, "invertibility": self.invertibility}


@dataclass(frozen=True, repr=False)
class Analysis(ShortRepr):
    """The whole stability report."""

    joints: list[JointAnalysis]
    config: dict[str, Any] = field(default_factory=dict)
    coupled: dict[str, CoupledCondition] | None = None
    plant_source: str = "configured plant.inertia_ratio"
    transient: dict[str, CoupledTransient] | None = None
    require: str = "converges"

    @property
    def holds(self) -> bool:
        """Every deciding verdict holds: every joint's, and the coupled arm's where it was evaluated.

        The coupled arm's verdict is ``converges`` (some certified ||E^j||_inf < 1,
        :mod:`ilc_analysis.prediction.transient`), or with ``require="monotone"`` the
        monotone condition ||E||_inf < 1.  It fails closed like every other: a per-joint
        "holds" does not certify the arm whose joints the nominal model couples.
        """
        coupled = self.coupled_holds if self.require == "monotone" else self.coupled_converges
        return all(j.holds for j in self.joints) and coupled is not False

    @property
    def coupled_converges(self) -> bool | None:
        """The coupled arm of both types converges (None when not evaluated)."""
        if self.coupled is None:
            return None
        return all(self.transient is not None and k in self.transient and self.transient[k].converges
                   for k in self.coupled)

    @property
    def coupled_holds(self) -> bool | None:
        """The coupled condition of both types holds (None when not evaluated)."""
        return None if self.coupled is None else all(c.holds for c in self.coupled.values())

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the ``ctilc analyze --json`` contract)."""
        coupled = None if self.coupled is None else {
            k: dict(v.to_dict(), **(self.transient[k].to_dict() if self.transient and k in self.transient else {}))
            for k, v in self.coupled.items()}
        return {"holds": self.holds, "coupled_holds": self.coupled_holds,
                "coupled_converges": self.coupled_converges, "require": self.require,
                "joints": [j.to_dict() for j in self.joints], "coupled": coupled,
                "plant_source": self.plant_source, "config": self.config}


def _q_of(config: Config, joint: int) -> LearningLaw | Any:
    dt = config.get("sampling.T_s")
    try:
        return robust_filter(config.get("ilc.robust_order"), config.joint("ilc.robust_cutoff_hz", joint), dt,
                             zero_phase=config.get("ilc.zero_phase"))
    except InvalidParameter as exc:         # name the configuration keys the arguments came from
        keys = {"order": "ilc.robust_order", "cutoff_hz": f"ilc.robust_cutoff_hz[{joint}]", "dt_s": "sampling.T_s"}
        arg, _, rest = str(exc).partition(":")
        raise ConfigError(", ".join(keys.get(a.strip(), a.strip()) for a in arg.split(",")) + ":" + rest) from None


def joint_plants(config: Config, joint: int, *, alpha_scale: float = 1.0, cutoff_scale: float = 1.0,
                 extra_delay: int = 0, alpha: float | None = None) -> tuple[Any, Any]:
    """(SampledLoop, gains) of one joint for the configuration, optionally perturbed.

    ``alpha`` replaces the configured ``plant.inertia_ratio`` (e.g. a ratio of the arm's plant set).
    """
    dt = config.get("sampling.T_s")
    gains = PdGains(kp=config.joint("pd.kp", joint), kd=config.joint("pd.kd", joint))
    dob = None
    if config.get("dob.enabled"):
        dob = _discrete_dob(config.get("dob.order"), config.joint("dob.cutoff_hz", joint) * cutoff_scale, dt,
                            config.get("dob.method"))
    base = config.joint("plant.inertia_ratio", joint) if alpha is None else alpha
    loop = sampled_loop_ss(gains, dob, dt_s=dt, alpha=base * alpha_scale,
                           delay_samples=config.get("plant.delay_samples") + extra_delay)
    return loop, gains


@functools.lru_cache(maxsize=256)
def _discrete_dob(order: int, cutoff_hz: float, dt_s: float, method: str) -> DiscreteDob:
    """The discretized DOB of (order, cutoff): the same for every inertia ratio and perturbation of a joint
    (a frozen DiscreteDob with read-only arrays, safe to share)."""
    return discretize_dob(design_q(order, cutoff_hz), dt_s=dt_s, method=method)


def _e_inf_gain(law: LearningLaw, plant: Lti) -> dict[str, float]:
    w = 2 * np.pi * np.asarray(E_INF_FREQUENCIES_HZ)
    q = law.q.freqresp(w)
    s, b = frequency_terms(law, w)
    e_op = q * (s + b * plant.freqresp(w))
    return {f"{f:g}_hz": float(v) for f, v in zip(E_INF_FREQUENCIES_HZ, np.abs((1.0 - q) / (1.0 - e_op)))}


def _failed(kind: str, reason: str) -> IlcVerdicts:
    bad = Convergence(float("inf"), False, float("-inf"), float("nan"), None, reason)
    return IlcVerdicts(kind, bad, bad, {}, {}, {})


def _law_of(config: Config, joint: int, kind: str, gains: PdGains) -> tuple[LearningLaw | None, Lti, str]:
    """(law or None, nominal plant, reason when the law cannot be built)."""
    nominal = impulse_invariant((loop_G if kind == "control" else loop_Gr)(gains), config.get("sampling.T_s"))
    if config["ilc"].get("law", "inversion") != "inversion":       # P/PD-type: no inversion needed
        return configured_law(kind, nominal, _q_of(config, joint), config, joint,
                              variant=config.get("ilc.learning")), nominal, ""
    mp = system_properties(nominal).minimum_phase
    if not mp.holds:
        return None, nominal, f"nominal plant not invertible by plant inversion: {mp.reason}"
    return make_law(kind, nominal, _q_of(config, joint), variant=config.get("ilc.learning")), nominal, ""


def _worst(law: LearningLaw, sampled: dict[float, Any], inp: str) -> tuple[float, Convergence, dict[float, float]]:
    """The worst (largest certified norm; an unstable loop is worst) ratio of the set."""
    verdicts = {a: convergence(law, loop.lti(inp)) for a, loop in sampled.items()}
    worst = max(verdicts, key=lambda a: verdicts[a].hinf)
    return worst, verdicts[worst], {a: v.hinf for a, v in verdicts.items()}


def _ilc_verdicts(config: Config, joint: int, kind: str, sampled: dict[float, Any] | None,
                  gains: PdGains, perturbed_cache: dict[float, dict[str, Any]] | None = None) -> IlcVerdicts:
    law, nominal, why = _law_of(config, joint, kind, gains)
    if law is None:
        return _failed(kind, why)
    if sampled is None:
        return _failed(kind, "the sampled loop cannot be realized: the DOB filters of (5) are improper")
    inp = "u_ilc" if kind == "control" else "r"
    worst, worst_verdict, over = _worst(law, sampled, inp)
    cache = {} if perturbed_cache is None else perturbed_cache       # both types share the loops of one ratio
    loops = cache[worst] if worst in cache else cache.setdefault(worst, _perturbed_loops(config, joint, worst))
    perturbed = {name: convergence(law, loop.lti(inp)) for name, loop in loops.items()}
    rd = 1 if kind == "control" else 0
    q_rd = law.q.causal.poles().size - law.q.causal.zeros().size
    need = causality_requirement(rd, variant=config.get("ilc.learning"))
    causality = {"robust_filter_relative_degree": int(q_rd), "required_for_causal_QzL": need,
                 "causal_if_implemented_causally": bool(q_rd >= need and not law.q.zero_phase),
                 "implementation": "offline: the whole recorded trial is filtered between trials"}
    return IlcVerdicts(kind, convergence(law, nominal), worst_verdict, perturbed, causality,
                       _e_inf_gain(law, sampled[worst].lti(inp)), worst, over,
                       _lifted(config, law, {a: loop.lti(inp) for a, loop in sampled.items()}, worst, worst_verdict))


def _lifted(config: Config, law: Any, plants: dict[float, Lti], worst: float, verdict: Convergence) -> dict | None:
    """Lifted verdicts (:func:`ilc_analysis.verdicts.law_convergence.set_lifted_verdicts`) for the trial the runtime runs:
    N = experiment.duration_s / T + 1 recorded samples minus the law's advance (None without the runtime's
    ``experiment`` section)."""
    from ilc_analysis.verdicts.law_convergence import set_lifted_verdicts

    duration = config.values.get("experiment", {}).get("duration_s")
    if duration is None:
        return None
    n = int(round(duration / config.get("sampling.T_s"))) + 1 - law.advance
    lv, plant = set_lifted_verdicts(law, plants, n, worst=worst, hinf_upper=verdict.hinf_upper,
                                    peak_hz=verdict.peak_hz)
    return {**lv.to_dict(), "plant": plant, "frequency_condition": {"hinf_lower": verdict.to_dict()["hinf_lower"],
                                                                     "hinf_upper": verdict.to_dict()["hinf_upper"],
                                                                     "holds": verdict.holds}}


def _perturbed_loops(config: Config, joint: int, alpha: float) -> dict[str, Any]:
    loops = {"inertia_x0.5": joint_plants(config, joint, alpha_scale=0.5, alpha=alpha)[0],
             "inertia_x2": joint_plants(config, joint, alpha_scale=2.0, alpha=alpha)[0],
             "delay_plus_1": joint_plants(config, joint, extra_delay=1, alpha=alpha)[0]}
    if config.get("dob.enabled"):
        nyq = 0.5 / config.get("sampling.T_s")
        loops["dob_cutoff_x0.5"] = joint_plants(config, joint, cutoff_scale=0.5, alpha=alpha)[0]
        if 2.0 * config.joint("dob.cutoff_hz", joint) < nyq:
            loops["dob_cutoff_x2"] = joint_plants(config, joint, cutoff_scale=2.0, alpha=alpha)[0]
    return loops


def _plant_of(config: Config, joint: int, plant_set: PlantSet | None) -> tuple[tuple[float, ...], dict[str, Any]]:
    if plant_set is None:
        a = float(config.joint("plant.inertia_ratio", joint))
        return (a,), {"inertia_ratio_range": [a, a], "inertia_ratio_source": "configured plant.inertia_ratio",
                      "inertia_ratio_override": True, "trajectory_samples": 0}
    return plant_set.ratios(joint, N_ALPHA_POINTS), plant_set.joint_dict(joint)


def analyze_joint(config: Config, joint: int, *, plant_set: PlantSet | None = None) -> JointAnalysis:
    """All verdicts of 0-based ``joint``; a failing verdict never raises."""
    gains = PdGains(kp=config.joint("pd.kp", joint), kd=config.joint("pd.kd", joint))
    lemma = check_gain_pair(gains.kp, gains.kd, config.get("sampling.T_s"))
    proper = (dob_filters(design_q(config.get("dob.order"), config.joint("dob.cutoff_hz", joint))).proper
              if config.get("dob.enabled") else True)
    alphas, plant = _plant_of(config, joint, plant_set)
    plant["inertia_ratios_evaluated"] = list(alphas)
    if not proper:
        ilc = {k: _ilc_verdicts(config, joint, k, None, gains) for k in KINDS}
        why = Verdict(False, f"DOB filters of (5) improper for order {config.get('dob.order')} (needs >= 2)")
        return JointAnalysis(joint + 1, gains, lemma, False, why, float("nan"), ilc, plant)
    sampled = {a: joint_plants(config, joint, alpha=a)[0] for a in alphas}
    shared: dict[float, dict[str, Any]] = {}
    ilc = {k: _ilc_verdicts(config, joint, k, sampled, gains, shared) for k in KINDS}
    radius = {a: loop.spectral_radius() for a, loop in sampled.items()}
    worst = max(radius, key=radius.get)
    return JointAnalysis(joint + 1, gains, lemma, proper, sampled[worst].stability(), radius[worst], ilc, plant)


def _coupled(config: Config, plant_set: PlantSet) -> dict[str, CoupledCondition] | None:
    out = {k: _coupled_kind(config, plant_set, k) for k in KINDS}
    return None if any(v is _NO_DOB for v in out.values()) else {k: v for k, v in out.items() if v is not None}


#: Marker of :func:`_coupled_kind`: a DOB is improper, so there is no coupled condition at all.
_NO_DOB = "improper DOB"


def _coupled_kind(config: Config, plant_set: PlantSet, kind: str) -> CoupledCondition | str | None:
    """The coupled condition of one ILC type; None when a joint's law cannot be built, _NO_DOB when a DOB is improper."""
    inputs = _coupled_inputs(config)
    if inputs is None:
        return _NO_DOB
    laws, factors = inputs
    if any(x is None for x in laws[kind]):
        return None
    if not all(isinstance(x, LearningLaw) for x in laws[kind]):
        return _coupled_not_evaluated(kind, laws[kind])
    return coupled_condition(laws[kind], factors, plant_set.couplings, plant_set.coupling_times_s)


def _analysis_task(task: str, config: Config, plant_set: PlantSet | None, arg: Any) -> Any:
    """One independent part of :func:`analyze` (module level: run by :func:`ilc_analysis.compute.workers.run_tasks`)."""
    if task == "coupled":
        cond = _coupled_kind(config, plant_set, arg)
        return cond, _transient_kind(config, plant_set, arg, cond)
    return analyze_joint(config, arg, plant_set=plant_set)


def _transient_kind(config: Config, plant_set: PlantSet, kind: str, cond: Any) -> CoupledTransient | None:
    """How the coupled arm of ``kind`` converges (None without a coupled condition; fails closed with it)."""
    if not isinstance(cond, CoupledCondition):
        return None
    laws, factors = _coupled_inputs(config)           # not None: a DOB is proper when cond exists
    return coupled_transient(laws[kind], factors, plant_set.couplings, times_s=plant_set.coupling_times_s,
                             condition=cond)


def _coupled_inputs(config: Config) -> tuple[dict[str, list], list] | None:
    """(laws per type and joint, loop factors per joint) of the coupled condition; None when a DOB is improper."""
    n = len(config.get("pd.kp"))
    dt = config.get("sampling.T_s")
    laws = {k: [_law_of(config, j, k, PdGains(config.joint("pd.kp", j), config.joint("pd.kd", j)))[0]
                for j in range(n)] for k in KINDS}
    factors = []
    for j in range(n):
        dob = None
        if config.get("dob.enabled"):
            filters = dob_filters(design_q(config.get("dob.order"), config.joint("dob.cutoff_hz", j)))
            if not filters.proper:
                return None
            dob = _discrete_dob(config.get("dob.order"), config.joint("dob.cutoff_hz", j), dt,
                                config.get("dob.method"))
        factors.append(loop_factor(PdGains(config.joint("pd.kp", j), config.joint("pd.kd", j)), dob, dt_s=dt,
                                   delay_samples=config.get("plant.delay_samples")))
    return laws, factors


def _coupled_not_evaluated(kind: str, laws: list[Any]) -> CoupledCondition:
    """Fail closed: the coupled condition needs filter laws K = z^m H (not gradient / norm-optimal)."""
    return CoupledCondition(kind, float("nan"), float("inf"), False, float("nan"), float("nan"), 0, (),
                            f"not evaluated for ilc.law = {laws[0].name!r} (the coupled condition needs a filter "
                            "law K = z^m H): fails closed", len(laws))


def analyze(config: Config | None = None, *, plant_set: PlantSet | None = None,
            workers: int | None = None, require: str = "converges") -> Analysis:
    """The stability report for every joint of ``config``.

    Parameters
    ----------
    config : Config, optional
        The configuration (:func:`~ilc_analysis.config.schema.load_config`); default the paper's setup.
    plant_set : PlantSet, keyword-only, optional
        The inertia-ratio ranges and couplings of the arm (computed by the
        runtime, :func:`ctilc_runtime.experiment.arm_plants.arm_plant_set`);
        ``None`` analyses the configured ``plant.inertia_ratio`` alone and
        no coupled condition.
    workers : int, keyword-only, optional
        Processes for the independent parts (each joint, each type's
        coupled condition): ``None`` uses up to ``os.cpu_count()``, 1 runs
        serially; serial inside a worker process or without ``fork``
        (:mod:`ilc_analysis.compute.workers`).  The result does not depend on it.
    require : {"converges", "monotone"}, keyword-only
        Which verdict of the coupled arm decides :attr:`Analysis.holds`.

    Examples
    --------
    >>> from ilc_analysis.config.schema import load_config
    >>> a = analyze(load_config())
    >>> len(a.joints), a.holds
    (6, True)
    """
    if config is None:
        config = load_config()
    if not isinstance(config, Config):
        raise InvalidType(f"config: expected a Config (ilc_analysis.load_config), got {type(config).__name__}")
    if require not in ("converges", "monotone"):
        raise InvalidParameter(f"require: expected 'converges' or 'monotone', got {require!r}")
    n = len(config.get("pd.kp"))
    # the coupled conditions first: the longest tasks, so that the pool's last tasks are short joints
    tasks = [("coupled", config, plant_set, k) for k in (KINDS if plant_set is not None else ())]
    tasks += [("joint", config, plant_set, j) for j in range(n)]
    with single_threaded_blas():       # small matrices: BLAS threads only contend (ilc_analysis/compute/blas_threads.py)
        results = run_tasks(_analysis_task, tasks, workers=workers)
    pairs, joints = dict(zip(KINDS, results[:len(tasks) - n])), results[len(tasks) - n:]
    coupled = {k: v[0] for k, v in pairs.items()}
    transient = {k: v[1] for k, v in pairs.items() if v[1] is not None}
    if plant_set is None:
        return Analysis(joints, config.to_dict(), require=require)
    if any(v is _NO_DOB for v in coupled.values()):
        return Analysis(joints, config.to_dict(), None, plant_set.source, require=require)
    return Analysis(joints, config.to_dict(), {k: v for k, v in coupled.items() if v is not None}, plant_set.source,
                    transient, require)
