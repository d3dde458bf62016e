"""ILC laws, their trial-to-trial error operator, convergence and e_inf.

One implementation of the update serves the analysis (lifted operators,
trial simulations) and the runtime (between trials on the MuJoCo arm):

    v^{j+1} = Q [ v^j + sign * K e^j ],     K = z L (may be non-causal),

with ``sign = -1`` for the derived law (:mod:`proofs.ilc_error_propagation`)
and ``+1`` for the law as printed.  For a plant P from v to e (e = P v + d'),
the error operator is E = Q (1 + sign K P); the derived law with
K = P_nom^{-1} gives E = Q (1 - P_nom^{-1} P), zero on the nominal plant.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.signal as sig
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.arguments import deprecated_alias, warn_deprecated
from ilc_analysis.ilc.filters import RobustFilter, learning_operator, robust_filter
from ilc_analysis.norms.certified import NormResult, linf_norm
from ilc_analysis.systems.operators import Advanced, delay
from ilc_analysis.systems.properties import stability_verdict
from ilc_analysis.systems.sos_filter import checked_sos, sosfilt_last
from ilc_analysis.systems.lti import Lti, as_lti
from ilc_analysis.results import ShortRepr

__all__ = ["ILC_TYPES", "ilc_type_arg", "kind_label", "LtiFilter", "lti_filter", "LearningLaw", "make_law",
           "error_operator", "Convergence",
           "convergence", "learner_stability", "simulate_trials", "converged_error_spectrum", "default_law"]


@dataclass(frozen=True)
class LtiFilter:
    """A causal discrete Lti as second-order sections plus a pure delay.

    ``scipy.signal.zpk2sos`` writes every section as b(z^-1)/a(z^-1), which
    silently advances a strictly proper system by its relative degree; the
    delay restores it.  Filtering is along the last axis.
    """

    sos: NDArray[np.float64]
    delay: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "sos", checked_sos(self.sos))      # checked once, not per call

    def apply(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """y = H x with zero initial state (the lifted lower-triangular Toeplitz)."""
        y = sosfilt_last(self.sos, x)                               # bit-for-bit sig.sosfilt(axis=-1)
        if self.delay:
            y = np.concatenate([np.zeros(y.shape[:-1] + (self.delay,)), y[..., :-self.delay]], axis=-1)
        return y

    def apply_transpose(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """y = H^T x (time reversal around the causal filter)."""
        return self.apply(x[..., ::-1])[..., ::-1]


def lti_filter(system: Any) -> LtiFilter:
    """Build an :class:`LtiFilter` from a discrete system (zpk from the pencil)."""
    sys = as_lti(system)
    if not sys.is_discrete:
        raise InvalidParameter("system: expected a discrete-time system, got a continuous one")
    z, p, k = sys.zpk()
    rel = p.size - z.size
    if p.size == 0:
        return LtiFilter(np.array([[k, 0.0, 0.0, 1.0, 0.0, 0.0]]), 0)
    try:
        sos = sig.zpk2sos(z, p, k, pairing="nearest" if p.size % 2 == 0 else "keep_odd")
    except (IndexError, ValueError):
        # scipy's keep_odd pairing fails when the odd count of real poles exceeds the real zeros it can pair
        # (e.g. an FIR L of 10 taps: 9 poles at 0, 8 complex zeros); "nearest" pads a cancelling pole and
        # zero at the origin instead, the same filter (tests/test_ilc.py).
        try:
            sos = sig.zpk2sos(z, p, k, pairing="nearest")
        except (IndexError, ValueError) as exc:
            raise InvalidParameter(f"system: expected zeros and poles scipy can pair into second-order sections "
                                   f"({z.size} zeros, {p.size} poles), got {type(exc).__name__}: {exc}") from None
    return LtiFilter(sos, rel)


def _advance(x: NDArray[np.float64], m: int) -> NDArray[np.float64]:
    """x[k + m] with zeros past the end of the trial."""
    if m == 0:
        return x
    return np.concatenate([x[..., m:], np.zeros(x.shape[:-1] + (m,))], axis=-1)


#: The two ILC types of the paper: which input the law learns (u_ILC of the control-based ILC, or the
#: reference r of the command-based ILC).  ``None`` is a law on a plain SISO plant of one's own.
ILC_TYPES = ("control", "command")


def ilc_type_arg(ilc_type: str | None, kind: str | None = None) -> str | None:
    """The ``ilc_type`` argument of a law constructor, with the deprecated ``kind`` folded in.

    ``kind="siso"`` (the old name of "no ILC type") becomes ``None``.
    """
    if kind is not None:
        warn_deprecated("the law argument kind", "ilc_type")
        if ilc_type is None:
            ilc_type = None if kind == "siso" else kind
    if ilc_type == "siso":
        ilc_type = None
    if ilc_type is not None and ilc_type not in ILC_TYPES:
        raise InvalidParameter(f"ilc_type: expected 'control', 'command' or None, got {ilc_type!r}")
    return ilc_type


def kind_label(ilc_type: str | None) -> str:
    """The ``kind`` of a law's JSON (``"siso"`` for a law without an ILC type: the JSON contract)."""
    return ilc_type or "siso"


@dataclass(frozen=True, repr=False)
class LearningLaw(ShortRepr):
    """v^{j+1} = Q [v^j + sign K e^j] on whole trials.

    Attributes
    ----------
    ilc_type : {"control", "command"} or None
        Which input v is: u_ILC or r (None: a law on a plain SISO plant).
    q : RobustFilter
        Robust filter.
    k : Advanced
        K = z L, the operator applied to the recorded error e^j(k).
    k_filter : LtiFilter
        K's causal part as sections (applied after the advance).
    sign : float
        -1 for the derived law, +1 for the law as printed.
    """

    ilc_type: str | None
    q: RobustFilter
    k: Advanced
    k_filter: LtiFilter
    sign: float = -1.0
    name: str = "inversion"
    params: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "ilc_type", ilc_type_arg(self.ilc_type))

    kind = deprecated_alias("kind", "ilc_type")

    @property
    def advance(self) -> int:
        """Samples the error is recorded past the last input (the advance of K)."""
        return self.k.advance

    @property
    def has_state_weight(self) -> bool:
        """False: the update is v + (a term in e only) before Q."""
        return False

    def learn(self, es: NDArray[np.float64]) -> NDArray[np.float64]:
        """The e -> v part before Q, ``sign K e`` on the error already advanced (``e[advance:]``)."""
        return self.sign * self.k_filter.apply(np.asarray(es, float))

    def learn_transpose(self, w: NDArray[np.float64]) -> NDArray[np.float64]:
        """Transpose of :meth:`learn` as a lifted N x N matrix."""
        return self.sign * self.k_filter.apply_transpose(np.asarray(w, float))

    def to_dict(self) -> dict[str, Any]:
        """The law and its robust filter, JSON-ready."""
        return law_dict(self.name, dict(self.params), self.q, self.advance, self.ilc_type)

    def learning_term(self, e: NDArray[np.float64], n: int | None = None) -> NDArray[np.float64]:
        """K e for the ``n`` input samples of a trial.

        ``e`` may hold ``n + advance`` samples (the error recorded one
        relative degree past the last input: exact, the lifted Toeplitz
        form) or ``n`` samples (zero-padded past the end: the last
        ``advance`` samples learn from a truncated error).
        """
        e = np.asarray(e, float)
        m = self.k.advance
        n = e.shape[-1] if n is None else n
        if e.shape[-1] == n + m:
            shifted = e[..., m:]
        elif e.shape[-1] == n:
            shifted = _advance(e, m)
        else:
            raise InvalidParameter(f"e: expected {n} or {n + m} samples, got {e.shape[-1]}")
        return self.k_filter.apply(shifted)

    def update(self, v: NDArray[np.float64], e: NDArray[np.float64]) -> NDArray[np.float64]:
        """The next trial's input from this trial's input ``v`` (n samples)
        and error ``e`` (n or n + advance samples, see :meth:`learning_term`)."""
        return self.q.apply(self.update_before_q(v, e))

    def update_before_q(self, v: NDArray[np.float64], e: NDArray[np.float64]) -> NDArray[np.float64]:
        """The argument of Q in :meth:`update`: v + sign K e (batched over joints sharing a Q by
        :func:`ilc_analysis.ilc.laws.update_joints`)."""
        v = np.asarray(v, float)
        return v + self.sign * self.learning_term(e, v.shape[-1])

    def update_transpose(self, w: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Adjoint of (v, e) -> update(v, e) with e of n + advance samples:
        returns (dv, de) with de of n + advance samples."""
        qt = self.q.apply_transpose(np.asarray(w, float))
        kt = self.k_filter.apply_transpose(qt)
        de = np.concatenate([np.zeros(kt.shape[:-1] + (self.k.advance,)), kt], axis=-1)
        return qt, self.sign * de


def law_dict(name: str, params: dict[str, Any], q: RobustFilter, advance: int, ilc_type: str | None) -> dict[str, Any]:
    """JSON-ready description of a law (shared by every law class)."""
    fin = lambda x: float(x) if np.isfinite(x) else None  # noqa: E731
    qd = ({"type": "none"} if q.order == 0 else
          {"type": "butterworth", "order": q.order, "cutoff_hz": fin(q.cutoff_hz), "zero_phase": q.zero_phase,
           "edges": ("forward-backward sosfilt with zero initial state at both ends (no padding): exactly the "
                     "lifted F^T F" if q.zero_phase else "causal sosfilt, zero initial state")})
    out: dict[str, Any] = {"name": name, "kind": kind_label(ilc_type), "advance": int(advance)}
    out.update({k: (float(v) if isinstance(v, (int, float, np.floating)) and not isinstance(v, bool) else v)
                for k, v in params.items()})
    out["q"] = qd
    return out


def make_law(ilc_type: str | None = None, plant_nominal: Any = None, q: RobustFilter | None = None, *,
             variant: str = "derived", kind: str | None = None) -> LearningLaw:
    """The learning law of ``ilc_type`` ("control" or "command") by plant inversion of ``plant_nominal``.

    ``variant="derived"`` uses L = (z P)^{-1} and sign -1; ``"printed"``
    uses the paper's L = P^{-1} and sign +1 exactly as printed.  ``kind`` is the deprecated name of
    ``ilc_type`` (0.1); ``plant_nominal`` and ``q`` are required.
    """
    if kind is not None:
        if ilc_type is not None:
            raise InvalidParameter("ilc_type, kind: expected one of them (kind is its old name), got both")
        warn_deprecated("make_law(kind=...)", "make_law(ilc_type=...)")
        ilc_type = kind
    for name, value in (("plant_nominal", plant_nominal), ("q", q)):
        if value is None:
            raise InvalidParameter(f"{name}: expected a value (make_law(ilc_type, plant_nominal, q)), got None")
    if ilc_type not in ILC_TYPES:
        raise InvalidParameter(f"ilc_type: expected 'control' or 'command', got {ilc_type!r}")
    k = learning_operator(plant_nominal, variant=variant)
    return LearningLaw(ilc_type, q, k, lti_filter(k.causal), -1.0 if variant == "derived" else 1.0)


def plant_argument(law: Any, plant: Any) -> Any:
    """``plant`` checked at the boundary: a SISO discrete-time system (``Lti``, python-control, scipy.signal or
    ``(num, den, dt)``) at the law's sampling period, as an :class:`Lti`; errors name ``plant``.  An
    :class:`Advanced` (the toolkit's own operator) passes as it is."""
    from ilc_analysis.exceptions import InvalidType

    if isinstance(plant, Advanced):
        return plant
    try:
        p = as_lti(plant)
    except (InvalidParameter, InvalidType) as exc:
        raise type(exc)(f"plant: {str(exc).partition(': ')[2] or exc}") from None
    if p.dt_s is None:
        raise InvalidParameter("plant: expected a discrete-time system (a sampling period dt_s > 0), got a "
                               "continuous-time one (discretize it first: ilc_analysis.discretize)")
    dt = getattr(getattr(law, "q", None), "dt_s", None)
    if dt is not None and not np.isclose(p.dt_s, dt, rtol=1e-9, atol=0.0):
        raise InvalidParameter(f"plant: expected the law's sampling period dt_s = {dt:g} s, got {p.dt_s:g} s")
    return p


def error_operator(law: Any, plant: Any) -> Advanced:
    """E = Q (1 + sign K P) with Q replaced by a magnitude-equivalent causal
    system for zero-phase filters (same |E| on the unit circle).

    Laws that are not of the form K = z^m H (gradient, norm-optimal) provide
    ``error_symbol(plant)``: a causal system with the magnitude of their
    trial-to-trial symbol on the unit circle.
    """
    plant = plant_argument(law, plant)
    if hasattr(law, "error_symbol"):
        return Advanced.of(law.error_symbol(plant))
    p = Advanced.of(plant)
    one = Advanced.of(delay(0, p.dt_s))
    kp = p.then(law.k)
    inner = one.plus(kp) if law.sign > 0 else one.minus(kp)
    return inner.then(law.q.magnitude_equivalent())


@dataclass(frozen=True, repr=False)
class Convergence(ShortRepr):
    """Verdict of ||E||_inf < 1 for one plant, decided on the verified upper bound.

    Attributes
    ----------
    hinf : float
        Verified upper bound of ||Q (1 - z L P)||_inf (``hinf_upper``).
    holds : bool
        hinf_upper < 1 and every method agrees (else fails closed).
    margin : float
        1 - hinf_upper.
    peak_hz : float
        Frequency of the evaluated peak (``hinf_lower``) in Hz.
    norm : NormResult or None
        Full norm result with the grid cross-check (None when not computed).
    reason : str
        Why the condition fails or cannot be evaluated (empty when it holds
        or fails only because hinf_upper >= 1).
    """

    hinf: float
    holds: bool
    margin: float
    peak_hz: float
    norm: NormResult | None
    reason: str = ""

    @property
    def hinf_lower(self) -> float:
        """Evaluated lower bound of the norm (NaN when not computed)."""
        return self.norm.lower if self.norm is not None else float("nan")

    @property
    def hinf_upper(self) -> float:
        """Verified upper bound of the norm (== ``hinf``)."""
        return self.hinf

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the analyze contract keys first); non-finite values become null."""
        fin = lambda x: float(x) if np.isfinite(x) else None  # noqa: E731
        out = {"hinf": fin(self.hinf), "holds": self.holds, "margin": fin(self.margin), "peak_hz": fin(self.peak_hz),
               "hinf_lower": fin(self.hinf_lower), "hinf_upper": fin(self.hinf_upper)}
        if self.norm is not None:
            out.update(grid_hinf=fin(self.norm.grid_value), grid_consistent=self.norm.grid_consistent)
        out["reason"] = self.reason or (f"||E||_inf <= {self.hinf:.10g} < 1 (certified upper bound)" if self.holds
                                        else "")                  # always present: the JSON contract
        return out


def convergence(law: LearningLaw, plant: Any, *, grid_points: int = 1000) -> Convergence:
    """Certified convergence verdict of ``law`` on ``plant`` (Bristow et al. 2006, eq. 6).

    The verdict is decided on the verified upper bound of the norm
    (:func:`ilc_analysis.norms.certified.linf_norm`).  It fails closed (``holds =
    False`` with a ``reason``) when the methods disagree: the upper bound
    could not be verified, the grid cross-check exceeds it, or AB13DD lies
    outside the verified interval.  An unstable (or marginally stable) plant
    has no finite H-infinity norm: then ``hinf = inf`` and ``reason`` names
    the offending pole.  ``grid_points`` sizes the grid cross-check only;
    the upper bound does not depend on it.
    """
    plant = plant_argument(law, plant)
    stable = stability_verdict(plant)
    n = linf_norm(error_operator(law, plant), grid_points=grid_points)
    if not stable.holds:
        return Convergence(float("inf"), False, float("-inf"), float("nan"), n, f"plant not stable: {stable.reason}")
    learner = learner_stability(law)
    if learner is not None and not learner.holds:
        # The norm on the unit circle bounds the trial map only for a stable E: an unstable L's lifted
        # trial map grows with N whatever the circle says (review finding: certified "0.998" at 1e65).
        return Convergence(float("inf"), False, float("-inf"), float("nan"), n,
                           f"fails closed: learning filter not stable: {learner.reason}")
    why = n.disagreement
    if why:
        return Convergence(n.upper, False, 1.0 - n.upper, n.peak_hz, n, f"fails closed: {why}")
    holds = bool(n.upper < 1.0)
    why = "" if holds else (f"||Q(1 - zLP)||_inf >= {n.lower:.10g} (evaluated at {n.peak_hz:.6g} Hz) "
                            f"with verified upper bound {n.upper:.10g}: not < 1")
    return Convergence(n.upper, holds, 1.0 - n.upper, n.peak_hz, n, why)


def learner_stability(law: Any) -> Any:
    """Stability verdict of the law's own causal dynamics: L's causal part (filter laws), or the nominal
    plant the gradient and norm-optimal updates apply (None when the law has neither)."""
    causal = getattr(getattr(law, "k", None), "causal", None)
    if causal is None:
        causal = getattr(getattr(law, "nominal", None), "system", None)
    return None if causal is None else stability_verdict(causal)


def simulate_trials(law: LearningLaw, plant: Any, d: NDArray[np.float64], n_trials: int) -> NDArray[np.float64]:
    """Errors e^0..e^n of the lifted linear loop e = P v + d, v^0 = 0.

    ``d`` holds the error record of a trial: ``law.k.advance`` samples more
    than the input (the error is recorded past the last input).
    """
    pf = lti_filter(plant)
    d = np.asarray(d, float)
    m = law.k.advance
    n = d.shape[-1] - m
    v = np.zeros(d.shape[:-1] + (n,))
    out = np.empty((n_trials + 1,) + d.shape)
    pad = np.zeros(d.shape[:-1] + (m,))
    for j in range(n_trials + 1):
        e = pf.apply(np.concatenate([v, pad], axis=-1)) + d
        out[j] = e
        if not np.all(np.isfinite(e)):
            out[j:] = np.nan
            break
        v = law.update(v, e)
    return out


def converged_error_spectrum(law: LearningLaw, plant: Any, d: NDArray[np.float64]) -> NDArray[np.float64]:
    """e_inf = (1 - Q) / (1 - E) d' evaluated by FFT (periodic extension).

    The frequency-domain fixed point of the recursion; :mod:`ilc_analysis.ilc.lifted`
    gives the exact finite-trial value.
    """
    d = np.asarray(d, float)
    n = d.shape[-1]
    dt = Advanced.of(plant).dt_s
    w = 2 * np.pi * np.fft.rfftfreq(n, dt)
    q = law.q.freqresp(w)
    kp = law.k.freqresp(w) * Advanced.of(plant).freqresp(w)
    e_op = q * (1.0 + law.sign * kp)
    h = (1.0 - q) / (1.0 - e_op)
    return np.fft.irfft(h * np.fft.rfft(d, axis=-1), n=n, axis=-1)


def default_law(ilc_type: str, plant_nominal: Lti, *, order: int, cutoff_hz: float, zero_phase: bool = False,
                variant: str = "derived") -> LearningLaw:
    """Shortcut: Butterworth Q of (order, cutoff) and plant-inversion L."""
    dt = plant_nominal.dt_s
    assert dt is not None
    return make_law(ilc_type, plant_nominal, robust_filter(order, cutoff_hz, dt, zero_phase=zero_phase),
                    variant=variant)

