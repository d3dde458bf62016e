"""The coupled n-joint ILC condition at designed robust-filter cutoffs, and the coupled design rule.

The per-joint design (:mod:`ilc_analysis.design.q_cutoff`) certifies each joint's
robust condition over its inertia-ratio range; it says nothing about the
coupled condition ``||Q (I - z L P_W)||_inf < 1`` of :mod:`ilc_analysis.ilc.coupled`
(W = M^-1 M0 of the arm frozen at each coupling sample of the plant set),
which ``analyze`` reports as ``coupled``.  This module evaluates that
condition exactly as ``analyze`` does (:func:`ilc_analysis.analysis._coupled`:
the configured law of every joint from :func:`ilc_analysis.analysis._law_of`,
the sampled-loop factors of :func:`ilc_analysis.dob.sampled_loop.loop_factor`, the
plant set's couplings) with ``ilc.robust_cutoff_hz`` replaced by a per-joint
list, for one ILC type.

Coupled design rule (``coupled=True`` of :func:`coupled_design`): with the
configured cutoffs f_c and the per-joint designed ones f_d (a joint without
a feasible design keeps f_c), the cutoffs ``f(s) = f_c^(1 - s) f_d^s``
(the segment between them in log f, one common factor s in [0, 1]) are
accepted when the certified coupled upper bound at f(s) is no larger than
at f_c and every per-joint design stays per-joint feasible at f(s).  s = 1
is taken when it is accepted; otherwise s is bisected (:data:`N_BISECT_COUPLED`
steps, lower end kept: every reported s was itself checked).  The result is
"the largest accepted s found", not a proof that no larger s is acceptable
(the bound is not known to be monotone in s).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from ilc_analysis.config.schema import Config
from ilc_analysis.ilc.coupled import CoupledCondition, coupled_condition
from ilc_analysis.dob.observer import design_q, dob_filters
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.verdicts.plant_set import PlantSet
from ilc_analysis.dob.sampled_loop import LoopFactor, discretize_dob, loop_factor
from ilc_analysis.results import ShortRepr

__all__ = ["with_cutoffs", "coupled_at", "CoupledQDesign", "coupled_design", "N_BISECT_COUPLED", "COUPLED_PLANT"]

#: Bisection steps on the common factor s (resolution 2^-6 of the log-f segment).
N_BISECT_COUPLED = 6
#: Which plant the coupled figures refer to.
COUPLED_PLANT = ("the {n} sampled PD + DOB loops coupled by W = M^-1 M0 of the arm ({robot}), W frozen at each of "
                 "{samples} trajectory samples of the plant set, worst case (the condition analyze reports as "
                 "'coupled'; certified upper bound, fails closed)")


def with_cutoffs(config: Config, cutoffs_hz: Sequence[float]) -> Config:
    """``config`` with ``ilc.robust_cutoff_hz`` replaced by the per-joint ``cutoffs_hz``."""
    f = tuple(float(x) for x in cutoffs_hz)
    if len(f) != config.n_joints or not all(np.isfinite(x) and x > 0 for x in f):
        raise InvalidParameter(f"cutoffs_hz: expected {config.n_joints} positive finite cutoffs (Hz), got {f!r}")
    values = {s: dict(kv) for s, kv in config.values.items()}
    values["ilc"]["robust_cutoff_hz"] = f
    return dataclasses.replace(config, values=values)


def _factors(config: Config) -> list[LoopFactor] | None:
    """The sampled-loop factors of every joint, built as :func:`ilc_analysis.analysis._coupled` builds them.

    (None when a DOB of (5) is improper.)  They do not depend on Q; the
    tests check :func:`coupled_at` against ``analysis._coupled`` itself.
    """
    dt = config.get("sampling.T_s")
    out = []
    for j in range(config.n_joints):
        dob = None
        if config.get("dob.enabled"):
            q = design_q(config.get("dob.order"), config.joint("dob.cutoff_hz", j))
            if not dob_filters(q).proper:
                return None
            dob = discretize_dob(q, dt_s=dt, method=config.get("dob.method"))
        out.append(loop_factor(PdGains(config.joint("pd.kp", j), config.joint("pd.kd", j)), dob, dt_s=dt,
                               delay_samples=config.get("plant.delay_samples")))
    return out


def coupled_at(config: Config, plant_set: PlantSet, kind: str, cutoffs_hz: Sequence[float]) -> CoupledCondition:
    """The coupled condition of ``kind`` (``analyze``'s code path) with the cutoffs ``cutoffs_hz``."""
    from ilc_analysis.analysis import _law_of          # deferred: analysis imports most of the package

    if kind not in ("control", "command"):
        raise InvalidParameter(f"type: expected 'control' or 'command', got {kind!r}")
    cfg = with_cutoffs(config, cutoffs_hz)
    factors = _factors(cfg)
    laws = [_law_of(cfg, j, kind, PdGains(cfg.joint("pd.kp", j), cfg.joint("pd.kd", j)))[0]
            for j in range(cfg.n_joints)]
    if factors is None or any(law is None for law in laws):
        inf = float("inf")
        return CoupledCondition(kind, inf, inf, False, float("nan"), float("nan"), 0, (),
                                "the coupled condition cannot be built (improper DOB or a law that cannot be built)",
                                cfg.n_joints)
    return coupled_condition(laws, factors, plant_set.couplings, plant_set.coupling_times_s)


@dataclass(frozen=True, repr=False)
class CoupledQDesign(ShortRepr):
    """The coupled condition of one ILC type at the configured and at the designed cutoffs.

    Attributes
    ----------
    kind : str
    configured_cutoffs_hz, per_joint_cutoffs_hz, designed_cutoffs_hz : tuple of float
        f_c, f_d of the per-joint design, and the reported designed cutoffs
        (= f_d unless the coupled rule scaled them).
    scale : float
        The common factor s of the rule (1 without ``coupled``).
    configured, designed : CoupledCondition
        At f_c and at the reported designed cutoffs.
    restricted : bool
        The coupled rule was applied.
    plant : str
    tried : tuple of (float, float, bool)
        The bisection's (s, coupled hinf_upper at f(s), accepted), in order.
    """

    kind: str
    configured_cutoffs_hz: tuple[float, ...]
    per_joint_cutoffs_hz: tuple[float, ...]
    designed_cutoffs_hz: tuple[float, ...]
    scale: float
    configured: CoupledCondition
    designed: CoupledCondition
    restricted: bool
    plant: str
    tried: tuple[tuple[float, float, bool], ...] = ()

    @property
    def worse(self) -> bool:
        """The designed cutoffs' certified coupled bound exceeds the configured one's."""
        return not self.designed.hinf_upper <= self.configured.hinf_upper

    def to_dict(self) -> dict[str, Any]:
        """The ``coupled`` object of a type in ``ctilc design-q --json``."""
        fin = lambda x: float(x) if np.isfinite(x) else None  # noqa: E731
        out = {"configured_hinf_upper": fin(self.configured.hinf_upper),
               "designed_hinf_upper": fin(self.designed.hinf_upper),
               "configured_holds": self.configured.holds, "designed_holds": self.designed.holds,
               "plant": self.plant, "mode": "coupled" if self.restricted else "per-joint",
               "scale": self.scale, "per_joint_cutoff_hz": list(self.per_joint_cutoffs_hz),
               "designed_cutoff_hz": list(self.designed_cutoffs_hz),
               "tried": [{"scale": a, "coupled_hinf_upper": fin(h), "accepted": ok} for a, h, ok in self.tried]}
        reasons = {w: c.reason for w, c in (("configured", self.configured), ("designed", self.designed)) if c.reason}
        if reasons:
            out["reason"] = reasons
        return out


def _segment(f_c: Sequence[float], f_d: Sequence[float], s: float) -> tuple[float, ...]:
    return tuple(float(np.exp((1.0 - s) * np.log(a) + s * np.log(b))) for a, b in zip(f_c, f_d))


def coupled_design(config: Config, plant_set: PlantSet, kind: str, per_joint_cutoffs_hz: Sequence[float], *,
                   coupled: bool = False, joint_ok: Callable[[tuple[float, ...]], bool] | None = None,
                   robot: str = "", n_bisect: int = N_BISECT_COUPLED) -> CoupledQDesign:
    """The coupled condition at the configured and designed cutoffs; with ``coupled`` the rule of the module.

    Parameters
    ----------
    config : Config
        The configuration (its ``ilc.robust_cutoff_hz`` are the configured cutoffs f_c).
    plant_set : PlantSet
        The arm's plant set (couplings W at its trajectory samples).
    kind : {"control", "command"}
    per_joint_cutoffs_hz : sequence of float
        f_d, one per joint (f_c for a joint without a feasible per-joint design).
    coupled : bool, keyword-only
        Apply the coupled design rule (module docstring).
    joint_ok : callable, keyword-only, optional
        ``joint_ok(cutoffs)`` is True when every per-joint design is per-joint
        feasible at ``cutoffs`` (part of the rule's acceptance); None accepts.
    robot : str, keyword-only
        Named in the plant string.
    n_bisect : int, keyword-only
    """
    f_c = tuple(float(x) for x in config.get("ilc.robust_cutoff_hz"))
    f_d = tuple(float(x) for x in per_joint_cutoffs_hz)
    at_c = coupled_at(config, plant_set, kind, f_c)
    plant = COUPLED_PLANT.format(n=config.n_joints, robot=robot or "configured",
                                 samples=len(plant_set.coupling_times_s))
    at_d, scale, tried = coupled_at(config, plant_set, kind, f_d), 1.0, []
    if coupled and not at_d.hinf_upper <= at_c.hinf_upper:
        ok = joint_ok or (lambda _f: True)
        lo, hi, best = 0.0, 1.0, at_c
        tried = [(1.0, at_d.hinf_upper, False)]
        for _ in range(int(n_bisect)):
            mid = 0.5 * (lo + hi)
            cand = coupled_at(config, plant_set, kind, _segment(f_c, f_d, mid))
            accepted = bool(cand.hinf_upper <= at_c.hinf_upper and ok(_segment(f_c, f_d, mid)))
            tried.append((mid, cand.hinf_upper, accepted))
            if accepted:
                lo, best = mid, cand
            else:
                hi = mid
        at_d, scale = best, lo
    designed = f_d if scale == 1.0 else f_c if scale == 0.0 else _segment(f_c, f_d, scale)
    return CoupledQDesign(kind, f_c, f_d, designed, float(scale), at_c, at_d, bool(coupled), plant,
                          tuple(tried) if coupled and scale < 1.0 else ())
