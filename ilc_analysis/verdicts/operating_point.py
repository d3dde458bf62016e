"""Every verdict of one operating point, cheap enough to sweep.

An operating point (:class:`PointParams`) is one joint's PD gains, the
sampling period, the DOB and robust filters, the ILC type and the plant
perturbations (inertia ratio, computation delay).  Its verdicts are

* the lemma's conclusions for G_bar and Gr_bar (impulse invariance):
  finite zeros, relative degree (1 and 0) and minimum phase, from the
  closed form of :func:`ilc_analysis.systems.second_order.impulse_invariant_pair`
  (vectorized over a batch of points);
* DOB properness of the filters of (5) (:func:`ilc_analysis.dob.observer.dob_filters`)
  and internal stability of the sampled PD + DOB loop with the inertia
  ratio and delay (:meth:`ilc_analysis.dob.sampled_loop.SampledLoop.stability`);
* the ILC condition ||Q (1 - z L P)||_inf < 1 with the derived law
  (:func:`ilc_analysis.ilc.convergence.make_law`, ``variant`` from the configuration)
  certified by AB13DD (:func:`certified_convergence`: the certified value of
  :func:`ilc_analysis.ilc.convergence.convergence`, with a coarser diagnostic grid)
  against the nominal
  plant P_nom (impulse-invariant G or Gr) and against the sampled plant the
  controller really drives (:func:`ilc_analysis.dob.sampled_loop.sampled_loop`, input
  ``u_ilc`` or ``r``).  On the sampled plant the condition also requires
  the sampled loop to be stable: a norm on the unit circle says nothing of a
  trial that diverges within itself.

This is the one implementation used by ``ctilc sweep`` and by the
property-based tests.  Points that cannot be built (a cutoff at or above
Nyquist, an improper DOB, a plant inversion of a non-minimum-phase
nominal plant) fail the affected verdicts with the reason, instead of
raising: a sweep maps them.

Cost
----
Building blocks that repeat across a sweep (DOB filters and their
discretization, robust filter, learning law, sampled loop and its
stability, the nominal verdict) are memoized per process with
:func:`functools.lru_cache` on tuples of plain floats (every cached object
is frozen).  A point that shares nothing with earlier ones costs about
8.4 ms of one core (measured on the 3000 random points of
benchmarks/sweep_throughput.py, single-threaded BLAS; a multi-threaded
BLAS makes these small problems several times slower): about two thirds
in the two certified norms (level tests, scalar refinements, AB13DD, the
grid cross-check), a fifth in building the law (robust filter, plant
inversion), a tenth in the sampled loop.  On a grid where laws and loops
repeat, about 3.3 ms.  Fast paths took the random point from ~11 ms to ~8.4 ms
and compute the same numbers bit for bit
(tests/test_sweep_fast_paths.py): the sweep tables before and after are
identical.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.dob.observer import MAX_ORDER, design_q, dob_filters
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import Convergence, LearningLaw, convergence, make_law
from ilc_analysis.ilc.filters import robust_filter
from ilc_analysis.systems.pd_loops import PdGains, loop_G, loop_Gr
from ilc_analysis.systems.properties import DEFAULT_TOL, Verdict
from ilc_analysis.dob.sampled_loop import DOB_METHODS, discretize_dob, sampled_loop_ss
from ilc_analysis.systems.second_order import impulse_invariant_pair
from ilc_analysis.arguments import deprecated_alias, nonneg_int, positive_float, positive_int
from ilc_analysis.results import ShortRepr

__all__ = [
    "ILC_TYPES", "CHECKS", "PointParams", "LemmaVerdict", "DobVerdict", "IlcVerdict", "PointVerdicts",
    "lemma_verdicts", "dob_verdict", "ilc_verdicts", "certified_convergence", "evaluate_point", "evaluate_points",
    "clear_caches", "GRID_POINTS",
]

ILC_TYPES = ("control", "command")
#: Names of the pass/fail checks, in the order failures are reported.
CHECKS = ("G.minimum_phase", "G.relative_degree", "Gr.minimum_phase", "Gr.relative_degree",
          "dob.proper", "dob.discrete_stable", "ilc.nominal", "ilc.sampled")
_CACHE_SIZE = 4096
#: Frequencies of the grid cross-check of each certified norm (diagnostic only).
GRID_POINTS = 128


@dataclass(frozen=True)
class PointParams:
    """One operating point of one joint (SI units).

    Attributes
    ----------
    kp, kd : float
        PD gains (1/s^2, 1/s), > 0.
    dt_s : float
        Sampling period T in s.
    dob_order : int
        Butterworth order of Q_DOB, 1..MAX_ORDER (order 1 is improper by design).
    dob_cutoff_hz : float
        Q_DOB cutoff in Hz.
    robust_order : int
        Butterworth order of the robust filter Q of the ILC.
    robust_cutoff_hz : float
        Robust filter cutoff in Hz.
    zero_phase : bool
        Forward-backward robust filter.
    delay_samples : int
        Computation delay of the controller in samples.
    inertia_ratio : float
        alpha = M_true / M_nominal.
    ilc_type : {"control", "command"}
        The ILC input: u_ILC (plant G) or r (plant Gr).
    dob_method : {"tustin", "zoh"}
        Discretization of the DOB.
    learning : {"derived", "printed"}
        Learning law variant (:func:`ilc_analysis.ilc.convergence.make_law`).
    """

    kp: float
    kd: float
    dt_s: float
    dob_order: int
    dob_cutoff_hz: float
    robust_order: int
    robust_cutoff_hz: float
    zero_phase: bool = False
    delay_samples: int = 0
    inertia_ratio: float = 1.0
    ilc_type: str = "control"
    dob_method: str = "tustin"
    learning: str = "derived"

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "dt_s", "dob_cutoff_hz", "robust_cutoff_hz", "inertia_ratio"):
            object.__setattr__(self, name, positive_float(name, getattr(self, name)))
        for name in ("dob_order", "robust_order"):
            object.__setattr__(self, name, positive_int(name, getattr(self, name)))
        if self.dob_order > MAX_ORDER:
            raise InvalidParameter(f"dob_order: expected an integer in [1, {MAX_ORDER}], got {self.dob_order}")
        object.__setattr__(self, "delay_samples", nonneg_int("delay_samples", self.delay_samples))
        if not isinstance(self.zero_phase, (bool, np.bool_)):
            raise InvalidParameter(f"zero_phase: expected a bool, got {self.zero_phase!r}")
        object.__setattr__(self, "zero_phase", bool(self.zero_phase))
        for name, allowed in (("ilc_type", ILC_TYPES), ("dob_method", DOB_METHODS),
                              ("learning", ("derived", "printed"))):
            if getattr(self, name) not in allowed:
                raise InvalidParameter(f"{name}: expected one of {list(allowed)}, got {getattr(self, name)!r}")

    @property
    def zeta(self) -> float:
        """Damping ratio kd / (2 sqrt(kp))."""
        return self.kd / (2.0 * math.sqrt(self.kp))

    @property
    def wn_T(self) -> float:  # noqa: N802 - the paper's symbol
        """Normalized natural frequency sqrt(kp) T (dimensionless)."""
        return math.sqrt(self.kp) * self.dt_s

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; the sweep's key names (``T_s`` for ``dt_s``), zeta and wn_T included."""
        return {"kp": self.kp, "kd": self.kd, "zeta": self.zeta, "wn_T": self.wn_T, "T_s": self.dt_s,
                "dob_order": self.dob_order, "dob_cutoff_hz": self.dob_cutoff_hz,
                "robust_order": self.robust_order, "robust_cutoff_hz": self.robust_cutoff_hz,
                "zero_phase": self.zero_phase, "delay_samples": self.delay_samples,
                "inertia_ratio": self.inertia_ratio, "ilc_type": self.ilc_type,
                "dob_method": self.dob_method, "learning": self.learning}


#: What a point that cannot be built or analysed raises (domain errors are ValueErrors;
#: SLICOT's are ArithmeticErrors): recorded as the reason of a failed verdict.
_NUMERIC_ERRORS = (ValueError, ArithmeticError, np.linalg.LinAlgError)


def _describe(exc: Exception) -> str:
    return str(exc) if isinstance(exc, InvalidParameter) else f"{type(exc).__name__}: {exc}"


def _finite_or_none(x: float) -> float | None:
    """JSON has no NaN: an undefined number is null."""
    return None if math.isnan(x) else x


# ------------------------------------------------------------------ lemma
@dataclass(frozen=True, repr=False)
class LemmaVerdict(ShortRepr):
    """The lemma's conclusions for G_bar and Gr_bar at one (kp, kd, T).

    Attributes
    ----------
    g_minimum_phase, gr_minimum_phase : bool
        Every finite zero strictly inside the unit circle (by DEFAULT_TOL).
    g_relative_degree, gr_relative_degree : int
        Poles minus finite zeros; -1 when the system is identically zero
        (its gain underflowed: relative degree undefined).
    gr_zero : float
        The non-trivial zero z0 of Gr_bar (the other zero, and G_bar's only
        one, is z = 0).
    stable : bool
        Both poles exp(p_i T) inside the unit circle.
    critically_damped : bool
        kd^2 == 4 kp within a relative 1e-9.
    """

    g_minimum_phase: bool
    g_relative_degree: int
    gr_minimum_phase: bool
    gr_relative_degree: int
    gr_zero: float
    stable: bool
    critically_damped: bool

    @property
    def holds(self) -> bool:
        """The lemma's conclusion: both minimum phase, relative degrees 1 and 0."""
        return (self.g_minimum_phase and self.gr_minimum_phase and self.g_relative_degree == 1
                and self.gr_relative_degree == 0)

    def to_dict(self) -> dict[str, Any]:
        """``{"G": {...}, "Gr": {...}}`` with zeros as ``[re, im]`` pairs."""
        g_zeros = [[0.0, 0.0]] if self.g_relative_degree == 1 else []
        gr_zeros = [[0.0, 0.0], [self.gr_zero, 0.0]] if self.gr_relative_degree == 0 else []
        return {"G": {"minimum_phase": self.g_minimum_phase, "relative_degree": self.g_relative_degree,
                      "zeros": g_zeros, "stable": self.stable},
                "Gr": {"minimum_phase": self.gr_minimum_phase, "relative_degree": self.gr_relative_degree,
                       "zeros": gr_zeros, "zero": _finite_or_none(self.gr_zero), "stable": self.stable},
                "critically_damped": self.critically_damped}


def lemma_verdicts(kp: Any, kd: Any, dt_s: Any, *, tol: float = DEFAULT_TOL) -> list[LemmaVerdict]:
    """Lemma verdicts for arrays of gains and periods (broadcast), one per point.

    Uses the closed form of :func:`~ilc_analysis.systems.second_order.impulse_invariant_pair`:
    G_bar = T phi z / ((z - a1)(z - a2)) and Gr_bar = T z (kd z - c) / ((z - a1)(z - a2)),
    so the relative degrees are 1 and 0 whenever the gains T phi and T kd
    are non-zero, and the zeros are {0} and {0, z0}.

    Parameters
    ----------
    kp, kd : array_like
        PD gains (> 0).
    dt_s : array_like
        Sampling periods in s (> 0).
    tol : float, keyword-only
        Boundary tolerance on |z|.

    Returns
    -------
    list of LemmaVerdict
        Flattened in C order of the broadcast shape.

    References
    ----------
    The paper's Appendix (Lemma, eq. 10).

    Examples
    --------
    >>> v = lemma_verdicts([3600.0], [120.0], 1e-3)[0]
    >>> v.holds, round(v.gr_zero, 9)     # (10): e^{-0.06} (1 + 0.03)
    (True, 0.97001747)
    """
    pair = impulse_invariant_pair(kp, kd, dt_s, tol=tol)
    shape = np.shape(pair.gr_zero)
    flat = {name: np.ravel(getattr(pair, name)) for name in
            ("g_gain", "gr_zero", "gr_gain", "g_min_phase", "gr_min_phase", "stable", "critically_damped")}
    out = []
    for i in range(int(np.prod(shape, dtype=int))):
        g_rd = 1 if flat["g_gain"][i] != 0.0 else -1
        gr_rd = 0 if flat["gr_gain"][i] != 0.0 else -1
        out.append(LemmaVerdict(bool(flat["g_min_phase"][i]), g_rd, bool(flat["gr_min_phase"][i]), gr_rd,
                                float(flat["gr_zero"][i]), bool(flat["stable"][i]),
                                bool(flat["critically_damped"][i])))
    return out


# -------------------------------------------------------------------- DOB
@dataclass(frozen=True, repr=False)
class DobVerdict(ShortRepr):
    """DOB properness and discrete stability of the sampled PD + DOB loop.

    Attributes
    ----------
    proper : bool
        Both filters of (5) proper (Q_DOB of order >= 2).
    qs2_relative_degree, q1_relative_degree : int
        Relative degrees of Q s^2/(1-Q) and Q/(1-Q).
    discrete_stable : bool
        Every mode of the sampled loop (inertia ratio and delay included)
        strictly inside the unit circle; False when the loop cannot be built.
    spectral_radius : float
        Largest |mode| of the sampled loop (NaN when it cannot be built).
    reason : str
        Why ``discrete_stable`` holds or not.
    """

    proper: bool
    qs2_relative_degree: int
    q1_relative_degree: int
    discrete_stable: bool
    spectral_radius: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"proper": self.proper, "qs2_relative_degree": self.qs2_relative_degree,
                "q1_relative_degree": self.q1_relative_degree, "discrete_stable": self.discrete_stable,
                "spectral_radius": _finite_or_none(self.spectral_radius), "reason": self.reason}


@functools.lru_cache(maxsize=_CACHE_SIZE)
def _filters(order: int, cutoff_hz: float) -> Any:
    return dob_filters(design_q(order, cutoff_hz))


@functools.lru_cache(maxsize=_CACHE_SIZE)
def _discrete_dob(order: int, cutoff_hz: float, dt_s: float, method: str) -> Any:
    return discretize_dob(_filters(order, cutoff_hz), dt_s=dt_s, method=method)


@functools.lru_cache(maxsize=_CACHE_SIZE)
def _sampled(kp: float, kd: float, dob: tuple[int, float, float, str], alpha: float,
             delay: int) -> tuple[Any, Verdict, float]:
    """(SampledLoop or None, its stability verdict, spectral radius) of the closed sampled loop."""
    try:
        loop = sampled_loop_ss(PdGains(kp, kd), _discrete_dob(*dob), dt_s=dob[2], alpha=alpha, delay_samples=delay)
    except _NUMERIC_ERRORS as exc:
        return None, Verdict(False, f"sampled loop not built: {_describe(exc)}"), math.nan
    return loop, loop.stability(), loop.spectral_radius()


def _sampled_of(p: PointParams) -> tuple[Any, Verdict, float]:
    return _sampled(p.kp, p.kd, (p.dob_order, p.dob_cutoff_hz, p.dt_s, p.dob_method), p.inertia_ratio,
                    p.delay_samples)


def dob_verdict(params: PointParams) -> DobVerdict:
    """Properness of (5) and stability of the sampled loop at ``params``.

    Examples
    --------
    >>> p = PointParams(kp=3600.0, kd=120.0, dt_s=1e-3, dob_order=2, dob_cutoff_hz=15.0,
    ...                 robust_order=2, robust_cutoff_hz=20.0)
    >>> v = dob_verdict(p)
    >>> v.proper, v.qs2_relative_degree, v.q1_relative_degree, v.discrete_stable
    (True, 0, 2, True)
    """
    f = _filters(params.dob_order, params.dob_cutoff_hz)
    _, st, rho = _sampled_of(params)
    return DobVerdict(f.proper, f.qs2.relative_degree, f.q1.relative_degree, st.holds, rho, st.reason)


# -------------------------------------------------------------------- ILC
@dataclass(frozen=True, repr=False)
class IlcVerdict(ShortRepr):
    """The ILC condition ||Q (1 - z L P)||_inf < 1 against one plant.

    Attributes
    ----------
    plant : {"nominal", "sampled"}
    holds : bool
        Certified norm < 1 (and, for the sampled plant, the loop stable).
    hinf : float
        Certified norm (AB13DD); NaN when the law or plant cannot be built.
    peak_hz : float
        Frequency of the peak in Hz.
    grid_consistent : bool
        The grid cross-check never exceeds the certified value.
    reason : str
        One line: the decisive fact.
    """

    plant: str
    holds: bool
    hinf: float
    peak_hz: float
    grid_consistent: bool
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (numbers that could not be computed are None)."""
        return {"holds": self.holds, "hinf": _finite_or_none(self.hinf), "peak_hz": _finite_or_none(self.peak_hz),
                "grid_consistent": self.grid_consistent, "reason": self.reason}


def _failed(plant: str, reason: str) -> IlcVerdict:
    return IlcVerdict(plant, False, math.nan, math.nan, False, reason)


def _law_key(p: PointParams) -> tuple:
    return (p.ilc_type, p.kp, p.kd, p.dt_s, p.robust_order, p.robust_cutoff_hz, p.zero_phase, p.learning)


@functools.lru_cache(maxsize=_CACHE_SIZE)
def _robust(order: int, cutoff_hz: float, dt_s: float, zero_phase: bool) -> Any:
    """The robust filter Q (frozen): on a grid, laws at other gains share it."""
    return robust_filter(order, cutoff_hz, dt_s, zero_phase=zero_phase)


@functools.lru_cache(maxsize=_CACHE_SIZE)
def _law(kind: str, kp: float, kd: float, dt_s: float, order: int, cutoff_hz: float, zero_phase: bool,
         learning: str) -> tuple[Any, Any]:
    """(nominal plant, law), or (None, reason) when the law cannot be built."""
    gains = PdGains(kp, kd)
    p_nom = impulse_invariant(loop_G(gains) if kind == "control" else loop_Gr(gains), dt_s)
    try:
        q = _robust(order, cutoff_hz, dt_s, zero_phase)
        return p_nom, make_law(kind, p_nom, q, variant=learning)
    except _NUMERIC_ERRORS as exc:
        return None, f"law not built: {_describe(exc)}"


def certified_convergence(law: LearningLaw, plant: Any, *, grid_points: int = GRID_POINTS) -> Convergence:
    """:func:`ilc_analysis.ilc.convergence.convergence` with a coarser grid cross-check.

    The certified value (AB13DD on :func:`~ilc_analysis.ilc.convergence.error_operator`)
    is the same number; only the diagnostic grid is smaller
    (:data:`GRID_POINTS` frequencies instead of the default), which halves
    the cost of a point.
    """
    return convergence(law, plant, grid_points=grid_points)


def _convergence(plant_name: str, law: LearningLaw, plant: Any) -> IlcVerdict:
    try:
        c = certified_convergence(law, plant)
    except _NUMERIC_ERRORS as exc:
        return _failed(plant_name, f"norm not computed: {_describe(exc)}")
    word = "<" if c.holds else ">="
    return IlcVerdict(plant_name, c.holds, c.hinf, c.peak_hz, c.norm.grid_consistent,
                      f"||Q(1 - zLP)||_inf = {c.hinf:.6g} {word} 1 (peak at {c.peak_hz:.4g} Hz)")


@functools.lru_cache(maxsize=_CACHE_SIZE)
def _nominal(key: tuple) -> IlcVerdict:
    p_nom, law = _law(*key)
    return _failed("nominal", law) if p_nom is None else _convergence("nominal", law, p_nom)


def ilc_verdicts(params: PointParams) -> tuple[IlcVerdict, IlcVerdict]:
    """(nominal, sampled) ILC verdicts at ``params`` (module docstring).

    Examples
    --------
    >>> p = PointParams(kp=3600.0, kd=120.0, dt_s=1e-3, dob_order=2, dob_cutoff_hz=15.0,
    ...                 robust_order=2, robust_cutoff_hz=20.0)
    >>> nom, smp = ilc_verdicts(p)
    >>> nom.holds, nom.hinf < 1e-9, smp.holds, round(smp.hinf, 4)
    (True, True, True, 0.0747)
    """
    key = _law_key(params)
    nominal = _nominal(key)
    p_nom, law = _law(*key)
    if p_nom is None:
        return nominal, _failed("sampled", law)
    loop, st, _ = _sampled_of(params)
    if loop is None:
        return nominal, _failed("sampled", st.reason)
    if not st.holds:
        return nominal, _failed("sampled", f"sampled loop unstable: {st.reason}")
    plant = loop.lti("u_ilc" if params.ilc_type == "control" else "r")
    return nominal, _convergence("sampled", law, plant)


# ----------------------------------------------------------------- points
@dataclass(frozen=True, repr=False)
class PointVerdicts(ShortRepr):
    """Every verdict of one point.

    Attributes
    ----------
    params : PointParams
    lemma : LemmaVerdict
    dob : DobVerdict
    ilc_nominal, ilc_sampled : IlcVerdict
    """

    params: PointParams
    lemma: LemmaVerdict
    dob: DobVerdict
    ilc_nominal: IlcVerdict
    ilc_sampled: IlcVerdict

    @property
    def checks(self) -> dict[str, bool]:
        """``{check name: holds}`` in the order of :data:`CHECKS`."""
        lm = self.lemma
        return {"G.minimum_phase": lm.g_minimum_phase, "G.relative_degree": lm.g_relative_degree == 1,
                "Gr.minimum_phase": lm.gr_minimum_phase, "Gr.relative_degree": lm.gr_relative_degree == 0,
                "dob.proper": self.dob.proper, "dob.discrete_stable": self.dob.discrete_stable,
                "ilc.nominal": self.ilc_nominal.holds, "ilc.sampled": self.ilc_sampled.holds}

    @property
    def failed(self) -> tuple[str, ...]:
        """Names of the checks that fail, in the order of :data:`CHECKS`."""
        return tuple(k for k, ok in self.checks.items() if not ok)

    @property
    def holds(self) -> bool:
        """Every check holds."""
        return not self.failed

    passes = deprecated_alias("passes", "holds")

    def to_dict(self) -> dict[str, Any]:
        """Nested JSON-ready dict: the parameters, then ``G``, ``Gr``, ``dob``, ``ilc``, ``passes``, ``failed``."""
        out = self.params.to_dict()
        out.update(self.lemma.to_dict())
        out["dob"] = self.dob.to_dict()
        out["ilc"] = {"type": self.params.ilc_type, "nominal": self.ilc_nominal.to_dict(),
                      "sampled": self.ilc_sampled.to_dict()}
        out["passes"] = self.holds           # the JSON key of the sweep contract
        out["failed"] = list(self.failed)
        return out


def evaluate_points(params: Sequence[PointParams], *, tol: float = DEFAULT_TOL) -> list[PointVerdicts]:
    """Verdicts of many points; the lemma check runs vectorized over the batch.

    Parameters
    ----------
    params : sequence of PointParams
    tol : float, keyword-only
        Boundary tolerance of the lemma verdicts.

    Returns
    -------
    list of PointVerdicts
        In the order of ``params``.
    """
    if not params:
        return []
    kp = np.array([p.kp for p in params])
    kd = np.array([p.kd for p in params])
    dt = np.array([p.dt_s for p in params])
    try:
        lemmas = lemma_verdicts(kp, kd, dt, tol=tol)
    except InvalidParameter:          # an overflow somewhere: isolate it point by point
        lemmas = [_lemma_or_overflow(p, tol) for p in params]
    out = []
    for p, lm in zip(params, lemmas):
        nominal, sampled = ilc_verdicts(p)
        out.append(PointVerdicts(p, lm, dob_verdict(p), nominal, sampled))
    return out


def _lemma_or_overflow(p: PointParams, tol: float) -> LemmaVerdict:
    try:
        return lemma_verdicts(p.kp, p.kd, p.dt_s, tol=tol)[0]
    except InvalidParameter:
        return LemmaVerdict(False, -1, False, -1, math.nan, False, False)


def evaluate_point(params: PointParams, *, tol: float = DEFAULT_TOL) -> PointVerdicts:
    """Verdicts of one point (see :func:`evaluate_points`).

    Examples
    --------
    >>> p = PointParams(kp=3600.0, kd=120.0, dt_s=1e-3, dob_order=2, dob_cutoff_hz=15.0,
    ...                 robust_order=2, robust_cutoff_hz=20.0)
    >>> evaluate_point(p).holds
    True
    """
    return evaluate_points([params], tol=tol)[0]


def clear_caches() -> None:
    """Drop every memoized building block (for timing or memory)."""
    for fn in (_filters, _discrete_dob, _sampled, _robust, _law, _nominal):
        fn.cache_clear()
