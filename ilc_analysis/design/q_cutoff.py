"""Robust-filter design: the ILC's converged error and robust condition as functions of Q's cutoff.

For one joint, one ILC type and one learning law (the objects ``analyze``
uses: :func:`ilc_analysis.analysis._law_of`, :func:`ilc_analysis.ilc.convergence.convergence`),
the Butterworth robust filter Q of the configured order is swept over its
cutoff f, and for each f:

* the converged repetitive residual, per frequency (proofs/q_design_error.py, R1-R2)
  ``E_inf(w) = (1 - Q) / (1 - Q + Q L G) E0(w)``;
* the amplified non-repetitive part (N1-N3), trial-stationary spectrum
  ``S_n (1 + |G Q L|^2 / (1 - |Q (1 - L G)|^2))``, infinite where ``|Q (1 - L G)| >= 1``;
* the predicted converged RMS, by Parseval on the rfft bins of the record
  (:class:`Spectra`): ``rms^2 = (1/N) sum_k c_k (|H_k|^2 P_e0,k + A_k P_n,k)``
  with the periodograms ``P = |X_k|^2 / N``, ``c_k = 1`` at DC and Nyquist
  and 2 elsewhere (exact for the record itself: ``sum x^2 = (1/N) sum |X|^2``);
* the robust ILC condition: ``hinf_upper(f)`` = the largest verified upper
  bound of ``||Q (1 - z L P)||_inf`` over the plants of the set (fails closed
  when the norm's methods disagree), and feasibility ``hinf_upper <= 1 - margin``.

Textbook sign (e = e0 - G v, v+ = Q (v + L e)) against the code's
(e = P v + d, v+ = Q (v + s K e)): ``G = -P``, ``L = s K`` (proofs, R2).

Approximation stated: the formulas are the infinite-trial (LTI symbol)
limit of the lifted operators applied to the periodic extension of the
record; the trial starts and ends at rest, and the error of K's advance
at the end of the trial (a few samples) is neglected.

The recommended cutoff minimises the predicted RMS over the feasible grid
points, then is refined between the neighbours of the best one (bounded
scalar minimisation in log f, the bracket shrunk to certified-feasible ends
by bisection); the refined point is kept only if its own certified check
is feasible and it predicts no more than the best grid point.

References
----------
Bristow, Tharayil and Alleyne, IEEE Control Systems Magazine 26(3), 2006;
Longman, Int. J. Control 73(10), 2000.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.optimize as opt
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import convergence, kind_label, learner_stability
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.limits import MIN_CUTOFF_T
from ilc_analysis.systems.lti import Lti
from ilc_analysis.arguments import positive_float
from ilc_analysis.results import ShortRepr

__all__ = ["Spectra", "CutoffPoint", "JointQDesign", "repetitive_gain", "noise_amplification", "predicted_rms",
           "cutoff_grid", "design_cutoff", "cap_hz_of", "configured_joint_design",
           "configured_joint_point", "DEFAULT_MARGIN", "F_MIN_HZ",
           "N_GRID", "N_BISECT"]

FloatArray = NDArray[np.float64]
#: Default robustness margin: feasible when hinf_upper <= 1 - margin.
DEFAULT_MARGIN = 0.05
#: Lowest cutoff of the grid (Hz) (the lower end of :mod:`ilc_analysis.design.gains`'s rule).
F_MIN_HZ = 1.0
#: Grid points (geometric).
N_GRID = 16
#: Bisection steps on a feasibility boundary inside the refinement bracket.
N_BISECT = 6


@dataclass(frozen=True, repr=False)
class Spectra(ShortRepr):
    """Periodograms of one joint's measured records on the rfft bins (rad^2 per bin).

    Attributes
    ----------
    dt_s : float
        Sampling period (s).
    n_samples : int
        Record length N.
    e0 : ndarray
        ``|rfft(e0)|^2 / N`` of the repetitive error (no ILC, noise-free).
    n : ndarray
        Mean over trials of ``|rfft(n_j)|^2 / N`` of the non-repetitive parts.
    n_trials : int
        Trials averaged into ``n``.
    """

    dt_s: float
    n_samples: int
    e0: FloatArray
    n: FloatArray
    n_trials: int

    @classmethod
    def from_records(cls, e0_rad: Any, n_rad: Any, *, dt_s: float) -> "Spectra":
        """From the repetitive record (N,) and the non-repetitive records (m, N) in rad."""
        e0 = np.asarray(e0_rad, dtype=np.float64)
        n = np.atleast_2d(np.asarray(n_rad, dtype=np.float64))
        if e0.ndim != 1 or e0.size < 4 or n.shape[1] != e0.size:
            raise InvalidParameter(f"n_rad: expected records of {e0.size} samples like e0_rad (>= 4), got shape "
                                   f"{n.shape}")
        big = e0.size
        return cls(positive_float("dt_s", dt_s), big, np.abs(np.fft.rfft(e0)) ** 2 / big,
                   np.mean(np.abs(np.fft.rfft(n, axis=1)) ** 2, axis=0) / big, int(n.shape[0]))

    @property
    def w_rad_s(self) -> FloatArray:
        """Bin frequencies (rad/s)."""
        return 2.0 * np.pi * np.fft.rfftfreq(self.n_samples, self.dt_s)

    @property
    def weights(self) -> FloatArray:
        """One-sided Parseval weights c_k (1 at DC and at Nyquist for even N, else 2)."""
        c = np.full(self.e0.size, 2.0)
        c[0] = 1.0
        if self.n_samples % 2 == 0:
            c[-1] = 1.0
        return c

    def rms(self, which: FloatArray) -> float:
        """sqrt((1/N) sum c_k P_k) of a periodogram: the RMS of the record it came from."""
        return float(np.sqrt(np.sum(self.weights * which) / self.n_samples))


def repetitive_gain(g: Any, q: Any, l: Any) -> NDArray[np.complex128]:
    """E_inf / E0 = (1 - Q)/(1 - Q + Q L G), textbook sign (proofs/q_design_error.py, R1)."""
    g, q, l = (np.asarray(x, dtype=np.complex128) for x in (g, q, l))
    return (1.0 - q) / (1.0 - q + q * l * g)


def noise_amplification(g: Any, q: Any, l: Any) -> FloatArray:
    """S_e / S_n = 1 + |G Q L|^2 / (1 - |Q (1 - L G)|^2); ``inf`` where |Q (1 - L G)| >= 1 (N3, N5)."""
    g, q, l = (np.asarray(x, dtype=np.complex128) for x in (g, q, l))
    a2 = np.abs(q * (1.0 - l * g)) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        amp = 1.0 + np.abs(g * q * l) ** 2 / (1.0 - a2)
    return np.where(a2 < 1.0, amp, np.inf)


@dataclass(frozen=True, repr=False)
class CutoffPoint(ShortRepr):
    """Predictions and the robust condition at one cutoff (RMS in rad, for the prediction plant)."""

    cutoff_hz: float
    predicted_rms_rad: float
    repetitive_rms_rad: float
    noise_rms_rad: float
    hinf_upper: float
    feasible: bool
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (degrees; non-finite values as null)."""
        fin = lambda x: float(x) if np.isfinite(x) else None  # noqa: E731
        return {"cutoff_hz": fin(self.cutoff_hz), "predicted_rms_deg": fin(math.degrees(self.predicted_rms_rad)),
                "repetitive_rms_deg": fin(math.degrees(self.repetitive_rms_rad)),
                "noise_rms_deg": fin(math.degrees(self.noise_rms_rad)), "hinf_upper": fin(self.hinf_upper),
                "feasible": self.feasible, "reason": self.reason}


@dataclass(frozen=True, repr=False)
class JointQDesign(ShortRepr):
    """The cutoff design of one joint and ILC type.

    Attributes
    ----------
    joint : int
        1-based.
    kind : str
    margin : float
        Feasible when hinf_upper <= 1 - margin.
    paper : CutoffPoint
        At the configured cutoff.
    designed : CutoffPoint or None
        The recommended cutoff (None when no cutoff of the grid is feasible).
    curve : tuple of CutoffPoint
        The grid.
    reason : str
        Why there is no designed cutoff (empty otherwise).
    """

    joint: int
    kind: str
    margin: float
    paper: CutoffPoint
    designed: CutoffPoint | None
    curve: tuple[CutoffPoint, ...]
    reason: str = ""

    @property
    def feasible(self) -> bool:
        """Some cutoff satisfies the robust condition with the margin."""
        return self.designed is not None

    @property
    def at_bound(self) -> str | None:
        """``"upper"`` / ``"lower"`` when the designed cutoff is the search grid's last / first cutoff (the
        optimum may lie beyond the search; review finding: every RA605 design sat there unflagged)."""
        if self.designed is None or not self.curve:
            return None
        f = self.designed.cutoff_hz
        if f >= self.curve[-1].cutoff_hz * (1.0 - 1e-9):
            return "upper"
        return "lower" if f <= self.curve[0].cutoff_hz * (1.0 + 1e-9) else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (degrees)."""
        c = [p.to_dict() for p in self.curve]
        return {"joint": self.joint, "paper_cutoff_hz": self.paper.cutoff_hz,
                "designed_cutoff_hz": None if self.designed is None else self.designed.cutoff_hz,
                "feasible": self.feasible, "designed_at_bound": self.at_bound, "reason": self.reason,
                "curve": {k: [p[k] for p in c] for k in ("cutoff_hz", "predicted_rms_deg", "hinf_upper", "feasible")},
                "paper": self.paper.to_dict(), "designed": None if self.designed is None else self.designed.to_dict()}


def _textbook(law: Any, plant: Lti, w: FloatArray) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """(G, L) = (-P, s K) at ``w``."""
    if not hasattr(law, "k") or not hasattr(law, "sign"):
        raise InvalidParameter(f"law: expected a law of the form v+ = Q(v + s K e) (inversion, p, pd, lti), got "
                               f"{getattr(law, 'name', type(law).__name__)!r}")
    return -plant.freqresp(w), law.sign * law.k.freqresp(w)


def predicted_rms(q_resp: Any, g: Any, l: Any, spectra: Spectra) -> tuple[float, float, float]:
    """(total, repetitive, noise) predicted converged RMS (rad) for Q's response on the bins."""
    rep = np.abs(repetitive_gain(g, q_resp, l)) ** 2 * spectra.e0
    amp = noise_amplification(g, q_resp, l)
    with np.errstate(invalid="ignore"):
        noise = np.where(spectra.n > 0.0, amp * spectra.n, 0.0)
    r, n = spectra.rms(rep), spectra.rms(noise)
    return float(math.hypot(r, n)), r, n


def cutoff_grid(cap_hz: float, dt_s: float, *, f_min_hz: float = F_MIN_HZ, n_grid: int = N_GRID) -> FloatArray:
    """Geometric grid of cutoffs in [f_min_hz, cap_hz], both ends inside (MIN_CUTOFF_T/T, Nyquist)."""
    lo = max(positive_float("f_min_hz", f_min_hz), MIN_CUTOFF_T / dt_s)
    hi = min(positive_float("cap_hz", cap_hz), 0.49 / dt_s)
    if n_grid < 2 or hi <= lo:
        raise InvalidParameter(f"cap_hz: expected a cap above f_min_hz = {lo:g} Hz and n_grid >= 2, got "
                               f"{cap_hz!r} Hz and {n_grid!r}")
    return np.geomspace(lo, hi, int(n_grid))


class _Evaluator:
    """Everything at one cutoff; the plant responses are computed once."""

    def __init__(self, law: Any, predict_plant: Lti, set_plants: Sequence[Lti], spectra: Spectra,
                 margin: float) -> None:
        self.law, self.set_plants, self.spectra, self.margin = law, tuple(set_plants), spectra, margin
        self.g, self.l = _textbook(law, predict_plant, spectra.w_rad_s)

    def law_at(self, cutoff_hz: float) -> Any:
        q = self.law.q
        return dataclasses.replace(self.law, q=robust_filter(q.order, cutoff_hz, q.dt_s, zero_phase=q.zero_phase))

    def rms(self, cutoff_hz: float) -> tuple[float, float, float]:
        return predicted_rms(self.law_at(cutoff_hz).q.freqresp(self.spectra.w_rad_s), self.g, self.l, self.spectra)

    def robust(self, cutoff_hz: float) -> tuple[float, bool, str]:
        law = self.law_at(cutoff_hz)
        verdicts = [convergence(law, p) for p in self.set_plants]
        worst = max(verdicts, key=lambda v: v.hinf)
        closed = [v.reason for v in verdicts if v.reason.startswith(("fails closed", "plant not stable"))]
        if closed:
            return worst.hinf, False, closed[0]
        ok = bool(worst.hinf <= 1.0 - self.margin)
        return worst.hinf, ok, "" if ok else f"hinf_upper {worst.hinf:.6g} > 1 - margin = {1.0 - self.margin:g}"

    def point(self, cutoff_hz: float) -> CutoffPoint:
        tot, rep, noise = self.rms(cutoff_hz)
        h, ok, why = self.robust(cutoff_hz)
        return CutoffPoint(float(cutoff_hz), tot, rep, noise, h, ok, why)


def _boundary(ev: _Evaluator, good: float, bad: float) -> float:
    """A certified-feasible cutoff near the feasibility boundary between ``good`` and ``bad`` (log bisection)."""
    for _ in range(N_BISECT):
        mid = math.sqrt(good * bad)
        if ev.robust(mid)[1]:
            good = mid
        else:
            bad = mid
    return good


def _refine(ev: _Evaluator, curve: Sequence[CutoffPoint], best: int) -> CutoffPoint:
    lo_i, hi_i = max(best - 1, 0), min(best + 1, len(curve) - 1)
    f_best = curve[best].cutoff_hz
    lo = curve[lo_i].cutoff_hz if curve[lo_i].feasible else _boundary(ev, f_best, curve[lo_i].cutoff_hz)
    hi = curve[hi_i].cutoff_hz if curve[hi_i].feasible else _boundary(ev, f_best, curve[hi_i].cutoff_hz)
    if hi <= lo * (1.0 + 1e-9):
        return curve[best]
    res = opt.minimize_scalar(lambda x: ev.rms(math.exp(x))[0], bounds=(math.log(lo), math.log(hi)),
                              method="bounded", options={"xatol": 1e-3})   # 0.1 % of the cutoff: far below any effect
    cand = ev.point(math.exp(float(res.x)))
    return cand if cand.feasible and cand.predicted_rms_rad <= curve[best].predicted_rms_rad else curve[best]


def design_cutoff(law: Any, *, joint: int, predict_plant: Lti, set_plants: Sequence[Lti], spectra: Spectra,
                  cap_hz: float, margin: float = DEFAULT_MARGIN, f_min_hz: float = F_MIN_HZ,
                  n_grid: int = N_GRID) -> JointQDesign:
    """The recommended robust-filter cutoff of one joint (module docstring).

    Parameters
    ----------
    law : LearningLaw
        The configured law with its configured Q (order, zero-phase, cutoff = the paper's).
    joint : int, keyword-only
        1-based joint number (reported).
    predict_plant : Lti
        The plant v -> e the predictions use (the sampled loop at the arm's inertia ratio).
    set_plants : sequence of Lti
        The plants of the set the robust condition must hold on (worst case taken).
    spectra : Spectra
        The measured periodograms of the joint.
    cap_hz : float, keyword-only
        Largest cutoff of the grid (Hz).
    margin : float, keyword-only
        Feasible when hinf_upper <= 1 - margin, 0 <= margin < 1.
    f_min_hz, n_grid : keyword-only
        Lower end and size of the geometric grid.
    """
    if not (isinstance(margin, (int, float)) and 0.0 <= margin < 1.0):
        raise InvalidParameter(f"margin: expected a number in [0, 1), got {margin!r}")
    if getattr(law, "q", None) is None or law.q.order == 0:
        raise InvalidParameter("ilc.robust_order: expected a Butterworth robust filter (order >= 1) to design, "
                               "got Q = 1")
    if not set_plants:
        raise InvalidParameter("set_plants: expected at least one plant, got none")
    ev = _Evaluator(law, predict_plant, set_plants, spectra, float(margin))
    curve = tuple(ev.point(f) for f in cutoff_grid(cap_hz, law.q.dt_s, f_min_hz=f_min_hz, n_grid=n_grid))
    paper = ev.point(law.q.cutoff_hz)
    ok = [i for i, p in enumerate(curve) if p.feasible and np.isfinite(p.predicted_rms_rad)]
    learner = learner_stability(law)
    if learner is not None and not learner.holds:     # no cutoff certifies an unstable L (third review)
        return JointQDesign(joint, kind_label(getattr(law, "ilc_type", None)), float(margin), paper, None, curve,
                            f"fails closed: learning filter not stable: {learner.reason}")
    if not ok:
        smallest = min(curve, key=lambda p: p.hinf_upper)
        why = (f"no cutoff in [{curve[0].cutoff_hz:.4g}, {curve[-1].cutoff_hz:.4g}] Hz has hinf_upper <= "
               f"1 - margin = {1.0 - margin:g} over the plant set (smallest {smallest.hinf_upper:.6g} at "
               f"{smallest.cutoff_hz:.4g} Hz)")
        return JointQDesign(joint, kind_label(getattr(law, "ilc_type", None)), float(margin), paper, None, curve, why)
    best = min(ok, key=lambda i: curve[i].predicted_rms_rad)
    return JointQDesign(joint, kind_label(getattr(law, "ilc_type", None)), float(margin), paper, _refine(ev, curve, best), curve)


def cap_hz_of(kp: float) -> float:
    """The grid's upper end 4 wn / 2 pi (Hz), wn = sqrt(kp): the range :mod:`ilc_analysis.design.gains` searches."""
    return 4.0 * math.sqrt(kp) / (2.0 * math.pi)


def _configured_plants(config: Any, joint: int, kind: str, predict_alpha: float,
                       set_alphas: Sequence[float]) -> tuple[Any, Lti, list[Lti], float]:
    """(law, prediction plant, set plants, kp) of 0-based ``joint`` as ``analyze`` builds them."""
    from ilc_analysis.analysis import _law_of, joint_plants     # deferred: analysis imports most of the package
    from ilc_analysis.systems.pd_loops import PdGains

    if kind not in ("control", "command"):
        raise InvalidParameter(f"type: expected 'control' or 'command', got {kind!r}")
    gains = PdGains(kp=config.joint("pd.kp", joint), kd=config.joint("pd.kd", joint))
    law, _nominal, why = _law_of(config, joint, kind, gains)
    if law is None:
        raise InvalidParameter(f"ilc.law: expected a law that can be built on joint {joint + 1}, got: {why}")
    inp = "u_ilc" if kind == "control" else "r"
    predict = joint_plants(config, joint, alpha=float(predict_alpha))[0].lti(inp)
    plants = [joint_plants(config, joint, alpha=float(a))[0].lti(inp) for a in set_alphas]
    return law, predict, plants, float(gains.kp)


def configured_joint_design(config: Any, joint: int, kind: str, *, spectra: Spectra, predict_alpha: float,
                            set_alphas: Sequence[float], margin: float = DEFAULT_MARGIN,
                            f_min_hz: float = F_MIN_HZ, n_grid: int = N_GRID) -> JointQDesign:
    """:func:`design_cutoff` for 0-based ``joint`` of ``config`` with the plants ``analyze`` uses.

    The law is the configured one (:func:`ilc_analysis.analysis._law_of`:
    ``ilc.law``, ``ilc.learning``, the impulse-invariant nominal); the plants
    are the sampled PD + DOB loops (:func:`ilc_analysis.analysis.joint_plants`)
    at ``predict_alpha`` (predictions) and at each of ``set_alphas`` (robust condition).
    """
    law, predict, plants, kp = _configured_plants(config, joint, kind, predict_alpha, set_alphas)
    return design_cutoff(law, joint=joint + 1, predict_plant=predict, set_plants=plants, spectra=spectra,
                         cap_hz=cap_hz_of(kp), margin=margin, f_min_hz=f_min_hz, n_grid=n_grid)


def configured_joint_point(config: Any, joint: int, kind: str, cutoff_hz: float, *, spectra: Spectra,
                           predict_alpha: float, set_alphas: Sequence[float],
                           margin: float = DEFAULT_MARGIN) -> CutoffPoint:
    """The :class:`CutoffPoint` at ``cutoff_hz`` of 0-based ``joint`` (plants of :func:`configured_joint_design`)."""
    law, predict, plants, _kp = _configured_plants(config, joint, kind, predict_alpha, set_alphas)
    if getattr(law, "q", None) is None or law.q.order == 0:
        raise InvalidParameter("ilc.robust_order: expected a Butterworth robust filter (order >= 1), got Q = 1")
    return _Evaluator(law, predict, plants, spectra, float(margin)).point(float(cutoff_hz))
