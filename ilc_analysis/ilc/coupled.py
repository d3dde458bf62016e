"""The coupled multi-joint ILC condition: ||Q (I - z L P_W)||_inf < 1 with W = M^-1 M0.

The six sampled loops of :func:`ilc_analysis.dob.sampled_loop.loop_factor` are
coupled by the arm: joint i's plant receives ``sum_j W_ij v_a,j`` instead
of ``v_a,i / alpha_i`` (with a diagonal W it is exactly the six
:func:`~ilc_analysis.dob.sampled_loop.sampled_loop` s).  With the diagonal learning
operators K = z^m Kc and robust filters Q of the laws, the trial-to-trial
operator is ``E = Q (I - z^m Kc P_W)``; since z^m I is a scalar all-pass,
``||E||_inf = ||Q (z^-m I - Kc P_W)||_inf``, a causal MIMO system whose
norm :func:`ilc_analysis.norms.certified.certified_hinf` brackets by a verified
interval (level-gamma pencil test; AB13DD is only a starting value and a
cross-check).  A zero-phase
Q is replaced by Q1^2, a diagonal unitary factor away from it on the unit
circle (same singular values).

W depends on the configuration q; the condition is evaluated with W frozen
at each of a stated number of trajectory samples and the worst case is
reported (a frozen-W verdict per sample, not a proof for the time-varying
operator).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import control
import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.arguments import deprecated_alias
from ilc_analysis.ilc.convergence import LearningLaw, learner_stability
from ilc_analysis.norms.certified import certified_hinf
from ilc_analysis.systems.operators import delay
from ilc_analysis.dob.sampled_loop import LOOP_INPUTS, LoopFactor
from ilc_analysis.results import ShortRepr, count_word

__all__ = ["coupled_plant", "coupled_error_operator", "mimo_interval", "CoupledCondition", "coupled_condition"]

FloatArray = NDArray[np.float64]

#: Relative tolerance given to AB13DD for the MIMO norm.
MIMO_TOL = 1e-8


def coupled_plant(factors: Sequence[LoopFactor], coupling: Any, *, input: str) -> tuple[FloatArray, ...]:  # noqa: A002
    """(a, b, c) of the coupled loop from v (u_ilc or r, one per joint) to q~ (no feedthrough)."""
    if input not in LOOP_INPUTS[:2]:
        raise InvalidParameter(f"input: expected 'u_ilc' or 'r', got {input!r}")
    col = LOOP_INPUTS.index(input)
    w = np.asarray(coupling, dtype=np.float64)
    if w.shape != (len(factors), len(factors)):
        raise InvalidParameter(f"coupling: expected shape {(len(factors),) * 2}, got {w.shape}")
    bp = sla.block_diag(*[f.b_plant for f in factors])
    a = sla.block_diag(*[f.a0 for f in factors]) + bp @ w @ sla.block_diag(*[f.k_state for f in factors])
    b = (sla.block_diag(*[f.b0[:, [col]] for f in factors])
         + bp @ w @ sla.block_diag(*[f.k_input[:, [col]] for f in factors]))
    return a, b, sla.block_diag(*[f.c for f in factors])


def _diag(systems: Sequence[Any]) -> control.StateSpace:
    return control.append(*[s.to_control_ss() for s in systems])


def coupled_error_operator(laws: Sequence[LearningLaw], factors: Sequence[LoopFactor], coupling: Any) -> control.StateSpace:
    """``Q (z^-m I - Kc P_W)``: the causal MIMO system with the norm of the trial-to-trial operator."""
    adv = {law.k.advance for law in laws}
    if len(adv) != 1:
        raise InvalidParameter(f"laws: expected the same advance on every joint, got {sorted(adv)}")
    m = adv.pop()
    kinds = {law.ilc_type for law in laws}
    if len(kinds) != 1:
        raise InvalidParameter(f"laws: expected one ILC type, got {sorted(kinds)}")
    a, b, c = coupled_plant(factors, coupling, input="u_ilc" if kinds.pop() == "control" else "r")
    dt = factors[0].dt_s
    p = control.ss(a, b, c, np.zeros((c.shape[0], b.shape[1])), dt)
    kc = _diag([law.k.causal for law in laws])
    shift = _diag([delay(m, dt)] * len(laws))
    q = _diag([law.q.magnitude_equivalent() for law in laws])
    return q * (shift - kc * p)


def mimo_interval(system: control.StateSpace, *, tol: float = MIMO_TOL) -> tuple[float, float, float]:
    """(lower, upper, peak_hz) of ||system||_inf, certified by :func:`ilc_analysis.norms.certified.certified_hinf`.

    ``upper`` is verified by the level-gamma pencil test, independently of
    AB13DD; when the methods disagree (or the level test does not converge)
    the upper end is ``inf`` so that every verdict on it fails closed.
    """
    n = certified_hinf(system.A, system.B, system.C, system.D, dt_s=system.dt, tol=min(tol, 1e-10))
    if not np.isfinite(n.upper):
        return float("inf"), float("inf"), float("nan")
    upper = float("inf") if n.disagreement else float(n.upper)
    return float(n.lower), upper, float(n.peak_hz)


@dataclass(frozen=True, repr=False)
class CoupledCondition(ShortRepr):
    """Worst case of the coupled condition over the coupling samples of one ILC type.

    Attributes
    ----------
    ilc_type : {"control", "command"}
        Which input the laws learn.
    hinf_lower, hinf_upper : float
        Certified interval of the worst ||E||_inf over the samples (dimensionless).
    holds : bool
        ``hinf_upper < 1`` (decided on the upper end) and every sampled loop stable.
    peak_hz : float
        Frequency of the worst peak (Hz).
    worst_time_s : float
        Trajectory time of the worst sample (s).
    n_samples : int
        Number of W samples evaluated.
    per_sample_upper : tuple of float
        Upper end per sample.
    reason : str
    n_joints : int
        Joints of the arm (the loops coupled).
    """

    ilc_type: str
    hinf_lower: float
    hinf_upper: float
    holds: bool
    peak_hz: float
    worst_time_s: float
    n_samples: int
    per_sample_upper: tuple[float, ...]
    reason: str = ""
    n_joints: int = 6

    kind = deprecated_alias("kind", "ilc_type")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (non-finite values become null)."""
        fin = lambda x: float(x) if np.isfinite(x) else None  # noqa: E731
        out = {"hinf_lower": fin(self.hinf_lower), "hinf_upper": fin(self.hinf_upper), "holds": self.holds,
               "peak_hz": fin(self.peak_hz), "worst_time_s": fin(self.worst_time_s), "n_samples": self.n_samples,
               "plant": f"the {count_word(self.n_joints)} sampled loops coupled by W = M^-1 M0 of the arm, W frozen "
                        f"at each sample",
               "per_sample_upper": [fin(x) for x in self.per_sample_upper]}
        if self.reason:
            out["reason"] = self.reason
        return out


def coupled_condition(laws: Sequence[LearningLaw], factors: Sequence[LoopFactor], couplings: Any,
                      times_s: Any) -> CoupledCondition:
    """The coupled condition with W frozen at each of ``couplings`` (n, J, J); worst case over them."""
    kind = laws[0].ilc_type
    ws, ts = np.asarray(couplings, dtype=np.float64), np.asarray(times_s, dtype=np.float64)
    best = (-1.0, -1.0, float("nan"), float("nan"))
    uppers, reason = [], ""
    for j, law in enumerate(laws, 1):
        verdict = learner_stability(law)
        if verdict is not None and not verdict.holds:       # the circle bounds a stable E only (review finding)
            return CoupledCondition(kind, float("inf"), float("inf"), False, float("nan"), float("nan"), 0, (),
                                    f"fails closed: learning filter of joint {j} not stable: {verdict.reason}",
                                    len(laws))
    seen: dict[bytes, tuple[float, float, float]] = {}
    for w, t in zip(ws, ts):
        key = w.tobytes()
        if key in seen:                # the same W (e.g. a periodic trajectory's first and last sample)
            lo, hi, peak = seen[key]
            uppers.append(hi)
            continue
        a = coupled_plant(factors, w, input="u_ilc" if kind == "control" else "r")[0]
        rho = float(np.max(np.abs(np.linalg.eigvals(a))))
        if not rho < 1.0 - 1e-10:      # same boundary tolerance as ilc_analysis.systems.properties
            lo = hi = float("inf")
            peak = float("nan")
            reason = reason or f"coupled loop not stable at t = {t:g} s (spectral radius {rho:.6g})"
        else:
            lo, hi, peak = mimo_interval(coupled_error_operator(laws, factors, w))
        seen[key] = (lo, hi, peak)
        uppers.append(hi)
        if hi > best[1]:
            best = (lo, hi, peak, float(t))
    lo, hi, peak, t = best
    return CoupledCondition(kind, lo, hi, bool(np.isfinite(hi) and hi < 1.0 and not reason), peak, t, len(uppers),
                            tuple(uppers), reason, len(laws))
