"""How the coupled arm converges: certified bounds of ||E^j||_inf for the trial-to-trial operator E.

For the coupled arm the trial-to-trial operator of the error (and of the
input) is the LTI MIMO system ``E = Q (I - z L P_W)`` of
:mod:`ilc_analysis.ilc.coupled` (W frozen at a coupling sample): e^{k+j} - e_inf
= E^j (e^k - e_inf) on the infinite horizon, and on a finite trial its
lifted matrix is the causal block-Toeplitz truncation, whose powers are the
truncations of the powers (block lower-triangular Toeplitz matrices
multiply as their symbols), so ``sigma_max(T_N(E)^j) <= ||E^j||_inf``.

* ``||E||_inf < 1`` is the sufficient condition for MONOTONE convergence
  (every trial reduces the error norm) -- the coupled condition ``analyze``
  has always reported.
* ``||E^j||_inf < 1`` for some j still proves convergence: ``||E^{jm+i}||
  <= ||E^j||^m ||E^i|| -> 0``, and the error norm after j trials is below
  the one before them.  Over the first j trials it may grow, by at most the
  largest ``||E^i||_inf`` (i < j).

Each ``||E^j||_inf`` is certified like every other norm here (the
realization of E^j is the series connection of j copies of E, its norm
bracketed by :func:`ilc_analysis.ilc.coupled.mimo_interval`: a level-gamma pencil
test, not AB13DD alone), worst case over the coupling samples.  The first j
with a certified upper bound below 1 is ``monotone_from_trial``; the largest
bound before it is ``peak_growth``; ``converges`` is whether such a j <=
:data:`MAX_POWER` exists.  A fail-closed condition (an unstable sampled loop,
an unstable learning filter, a law that is not a filter) gives
``converges = False``.

Cost: the realization of E^j has j times the states of E (60 on the paper's
arm), and a certified interval is cubic in it (~0.7 s for j = 3, mostly
AB13DD's starting value).  Per power only the likely worst sample (the
worst of the power before) gets the full interval; every other sample is
screened by ONE level test at the running maximum (:func:`certified_below`:
certified below it, so it cannot be the worst) and gets its own interval
only when the screen fails.  The powers stop at the first certified bound
below 1, or at the first j whose realization would exceed :data:`MAX_STATES`
states.  Before each power, the spectral radius of E(e^{jwT}) of the worst
sample so far is evaluated on a grid: above 1 at some frequency,
||E^j||_inf >= rho^j for every j, so that frozen-W arm does not converge and
no further power is computed.

References
----------
Bristow, Tharayil and Alleyne, IEEE Control Systems Magazine 26(3), 2006,
sections on monotone and asymptotic convergence (transient growth of
non-normal trial-to-trial operators).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.linalg as sla

from ilc_analysis.ilc.coupled import CoupledCondition, coupled_error_operator, mimo_interval
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import LearningLaw
from ilc_analysis.norms.kernels import SigmaEvaluator, level_pencil, pencil_eigvals
from ilc_analysis.norms.certified import CIRCLE_TOL
from ilc_analysis.dob.sampled_loop import LoopFactor

__all__ = ["MAX_POWER", "MAX_STATES", "CoupledTransient", "coupled_transient", "power_intervals", "certified_below",
           "spectral_radius_peak"]

#: Largest power j evaluated.
MAX_POWER = 10
#: Largest realization of E^j certified (states): bounds the cost (cubic in it) of an arm that converges slowly.
MAX_STATES = 360
#: Frequencies of the spectral-radius screen (uniform on [0, Nyquist]).
RHO_GRID = 1000


def _fin(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


@dataclass(frozen=True)
class CoupledTransient:
    """How the coupled arm of one ILC type converges (module docstring).

    Attributes
    ----------
    kind : str
    transient : tuple of float
        Certified upper bounds of ||E^j||_inf, j = 1..J, worst case over the coupling samples.
    transient_lower : tuple of float
        The matching lower ends.
    monotone_from_trial : int or None
        Smallest j with ``transient[j-1] < 1`` (None: none up to :data:`MAX_POWER`).
    peak_growth : float or None
        Largest bound before it (the factor the error can grow by); None when j = 1 or none.
    converges : bool
        ``monotone_from_trial`` exists.
    n_samples : int
        Coupling samples evaluated.
    reason : str
    worst_time_s : tuple of float
        Per j, the trajectory time of the worst sample (s).
    """

    kind: str
    transient: tuple[float, ...]
    transient_lower: tuple[float, ...]
    monotone_from_trial: int | None
    peak_growth: float | None
    converges: bool
    n_samples: int
    reason: str = ""
    worst_time_s: tuple[float, ...] = ()

    @property
    def monotone(self) -> bool:
        """||E||_inf < 1 (certified): every trial reduces the error."""
        return self.monotone_from_trial == 1

    def sentence(self) -> str:
        """In words, e.g. ``converges; the error can grow by up to 29 % in the first trial; monotone from trial 3``."""
        if not self.converges:
            tail = f": {self.reason}" if self.reason else ""
            return (f"convergence not certified (||E^j||_inf >= 1 for every j <= {len(self.transient)}){tail}"
                    if self.transient and not self.reason else f"convergence not certified{tail}")
        if self.monotone:
            return "converges monotonically (||E||_inf < 1: every trial reduces the error)"
        j = int(np.argmax(self.transient[:self.monotone_from_trial - 1])) + 1
        when = "in the first trial" if j == 1 else f"over the first {j} trials"
        return (f"converges; the error can grow by up to {100 * (self.peak_growth - 1):.0f} % {when}; "
                f"monotone from trial {self.monotone_from_trial}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (non-finite values become null)."""
        out = {"transient": [_fin(x) for x in self.transient],
               "transient_lower": [_fin(x) for x in self.transient_lower],
               "monotone_from_trial": self.monotone_from_trial,
               "peak_growth": None if self.peak_growth is None else _fin(self.peak_growth),
               "converges": self.converges, "monotone": self.monotone, "sentence": self.sentence(),
               "transient_samples": self.n_samples,
               "transient_worst_time_s": list(self.worst_time_s)}
        if self.reason:
            out["transient_reason"] = self.reason
        return out


def power_intervals(system: Any, powers: int) -> list[tuple[float, float]]:
    """Certified (lower, upper) of ||system^j||_inf for j = 1..powers (series realizations)."""
    out, p = [], system
    for j in range(1, powers + 1):
        if j > 1:
            p = p * system
        lo, hi, _ = mimo_interval(p)
        out.append((lo, hi))
    return out


def _unique(couplings: Any, times_s: Any) -> tuple[list[np.ndarray], list[float]]:
    seen: dict[bytes, tuple[np.ndarray, float]] = {}
    ws = np.asarray(couplings, dtype=np.float64)
    ts = np.arange(len(ws), dtype=float) if times_s is None else np.asarray(times_s, dtype=np.float64)
    for w, t in zip(ws, ts):
        seen.setdefault(w.tobytes(), (w, float(t)))
    return [w for w, _ in seen.values()], [t for _, t in seen.values()]


def spectral_radius_peak(system: Any, *, n: int = RHO_GRID) -> tuple[float, float]:
    """(max over a uniform grid of the spectral radius of E(e^{jwT}), its frequency in Hz).

    ``||E^j||_inf >= rho(E(e^{jwT}))^j`` at every frequency, so a radius above 1 proves that no
    power is below 1 (the frozen-W recursion grows without bound at that frequency).
    """
    a, b, c, d = (np.atleast_2d(np.asarray(x, dtype=np.float64)) for x in (system.A, system.B, system.C, system.D))
    w = np.linspace(0.0, np.pi / system.dt, n)
    resp = SigmaEvaluator(a, b, c, d, system.dt).response(w)
    rho = np.max(np.abs(np.linalg.eigvals(resp)), axis=1)
    i = int(np.argmax(rho))
    return float(rho[i]), float(w[i] / (2 * np.pi))


def _failed(kind: str, reason: str, n: int) -> CoupledTransient:
    return CoupledTransient(kind, (float("inf"),), (float("inf"),), None, None, False, n, reason)


def certified_below(system: Any, gamma: float) -> bool:
    """True when ||system||_inf < gamma is certified by one level test (stable discrete ``system``).

    The level-gamma pencil of :mod:`ilc_analysis.norms.certified` has no eigenvalue within
    ``CIRCLE_TOL`` of the unit circle and sigma_max < gamma at z = 1: then, by
    continuity, sigma_max < gamma at every frequency (the theorem behind every
    certified upper bound here).  One pencil, no bisection: it screens coupling
    samples that cannot be the worst.
    """
    a, b, c, d = (np.atleast_2d(np.asarray(x, dtype=np.float64)) for x in (system.A, system.B, system.C, system.D))
    ab, (scale, _) = sla.matrix_balance(a, permute=False, separate=True)
    a, b, c = ab, b / scale[:, None], c * scale[None, :]
    e, f = level_pencil(a, b, c / gamma, d / gamma, True)
    alpha, beta = pencil_eigvals(f, e)
    fin = np.abs(beta) > 1e-14 * np.maximum(np.abs(alpha), 1e-300)
    lam = alpha[fin] / beta[fin]
    dist = np.abs(np.abs(lam) - 1.0) / np.maximum(np.abs(lam), 1.0)
    if np.any(dist <= CIRCLE_TOL):
        return False
    h1 = c @ np.linalg.solve(np.eye(a.shape[0]) - a, b) + d             # H(z = 1)
    return bool(np.linalg.norm(h1, 2) < gamma)


def _worst_power(powers: list[Any], rank: list[int]) -> tuple[float, float, int]:
    """(lower, upper, worst sample) of max_s ||powers[s]||_inf: the first of ``rank`` (the likely worst)
    in full, the others screened by :func:`certified_below` against the running max."""
    lo, hi, _ = mimo_interval(powers[rank[0]])
    worst = rank[0]
    for s in rank[1:]:
        if np.isfinite(hi) and certified_below(powers[s], hi):
            continue
        lo_s, hi_s, _ = mimo_interval(powers[s])
        lo = max(lo, lo_s)
        if hi_s > hi:
            hi, worst = hi_s, s
    return float(lo), float(hi), worst


def _from_condition(condition: CoupledCondition, couplings: Any, ws: list[np.ndarray]) -> tuple:
    """j = 1 from the coupled condition itself (the same intervals): (lower, upper, worst, rank by upper)."""
    by_key = {np.asarray(w).tobytes(): float(u) for w, u in zip(np.asarray(couplings, dtype=np.float64),
                                                                condition.per_sample_upper)}
    upper = [by_key[w.tobytes()] for w in ws]
    rank = sorted(range(len(ws)), key=lambda s: -upper[s])
    return float(condition.hinf_lower), float(condition.hinf_upper), rank[0], rank


def coupled_transient(laws: Sequence[LearningLaw], factors: Sequence[LoopFactor], couplings: Any, *,
                      times_s: Any = None, condition: CoupledCondition | None = None,
                      max_power: int = MAX_POWER) -> CoupledTransient:
    """The transient of the coupled arm, worst case over ``couplings`` (module docstring).

    Parameters
    ----------
    laws : sequence of LearningLaw
        One filter law per joint (one ILC type).
    factors : sequence of LoopFactor
        The joints' sampled loops.
    couplings : array_like, shape (n, J, J)
        W = M^-1 M0 at the coupling samples.
    times_s : array_like, shape (n,), keyword-only, optional
        Trajectory time of each sample (s), reported for the worst one.
    condition : CoupledCondition, keyword-only, optional
        The coupled condition of the same inputs: its intervals are j = 1 and its
        fail-closed reasons are reused.
    max_power : int, keyword-only
        Largest j (1..10).
    """
    if not 1 <= int(max_power) <= MAX_POWER:
        raise InvalidParameter(f"max_power: expected an integer in [1, {MAX_POWER}], got {max_power!r}")
    kind = laws[0].ilc_type
    ws, ts = _unique(couplings, times_s)
    if condition is not None and (condition.reason or not np.isfinite(condition.hinf_upper)):
        return _failed(kind, condition.reason or "the coupled condition failed closed", len(ws))
    systems = [coupled_error_operator(laws, factors, w) for w in ws]
    powers, rank = list(systems), list(range(len(ws)))
    uppers, lowers, worst_t = [], [], []
    radius: dict[int, tuple[float, float]] = {}
    for j in range(1, int(max_power) + 1):
        if j > 1:                                # before a power: the worst sample's spectral radius
            s = rank[0]
            r, f = radius.setdefault(s, spectral_radius_peak(systems[s]))
            if r > 1.0 + 1e-6:                   # evaluated far above roundoff: no power can be below 1
                return CoupledTransient(kind, tuple(uppers), tuple(lowers), None, None, False, len(ws),
                                        f"diverges: spectral radius of E = {r:.4g} > 1 at {f:.3g} Hz (W at t = "
                                        f"{ts[s]:g} s), so ||E^j||_inf >= {r:.4g}^j for every j", tuple(worst_t))
        if j > 1 and j * systems[0].nstates > MAX_STATES:
            return CoupledTransient(kind, tuple(uppers), tuple(lowers), None, None, False, len(ws),
                                    f"not certified up to j = {j - 1} (E^{j} would have {j * systems[0].nstates} "
                                    f"states, above the {MAX_STATES} certified here)", tuple(worst_t))
        if j > 1:
            powers = [p * e for p, e in zip(powers, systems)]
        if j == 1 and condition is not None and len(condition.per_sample_upper) == len(np.asarray(couplings)):
            lo, hi, worst, rank = _from_condition(condition, couplings, ws)
        else:
            lo, hi, worst = _worst_power(powers, rank)
        rank = [worst] + [s for s in rank if s != worst]
        lowers.append(lo)
        uppers.append(hi)
        worst_t.append(ts[worst])
        if not np.isfinite(hi):
            return CoupledTransient(kind, tuple(uppers), tuple(lowers), None, None, False, len(ws),
                                    f"||E^{j}||_inf not certified (the level test failed closed)",
                                    tuple(worst_t))
        if hi < 1.0:
            peak = max(uppers[:-1]) if j > 1 else None
            return CoupledTransient(kind, tuple(uppers), tuple(lowers), j, peak, True, len(ws), "", tuple(worst_t))
    return CoupledTransient(kind, tuple(uppers), tuple(lowers), None, None, False, len(ws), "", tuple(worst_t))
