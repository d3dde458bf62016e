"""The three convergence notions of an ILC law side by side, each named for what it bounds.

For a law v^{j+1} = Q (S v^j + B e^j) on a plant e = G v + d (lifted, trial
length N, error recorded ``advance`` samples past the last input):

* frequency-domain sufficient condition: ||E||_inf < 1 on the infinite-trial
  symbol E (certified interval, :func:`ilc_analysis.ilc.convergence.convergence`);
* monotone convergence **of the input**: sigma_max(M_v) < 1 with
  M_v = Q (S + B G) (||v_{j+1} - v_inf|| <= sigma ||v_j - v_inf||);
* monotone convergence **of the error**: sigma_max(M_e) < 1 with
  M_e = G M_v G^{-1} (||e_{j+1} - e_inf|| <= sigma ||e_j - e_inf||);
  when S = I and Q commutes with G (Q causal or 1, G lower-triangular
  Toeplitz: rel.deg(P) >= advance) M_e = Q (I + G B) exactly, matrix-free;
* asymptotic convergence: rho(M_v) = rho(M_e) < 1.

Decisions are taken on certified upper bounds (fail closed): sigma_max by a
dense SVD for N <= ``DENSE_MAX_N`` (backward stable), else by the
frequency-domain upper bound where it bounds the lifted matrix (a causal
LTI law with causal Q: M = T_N(E), so sigma_max(T_N(E)) <= ||E||_inf);
otherwise the matrix-free estimate (a Rayleigh-Ritz lower bound) is
reported and the verdict fails closed.

References
----------
Bristow, Tharayil and Alleyne, IEEE Control Systems Magazine 26 (2006),
eqs. (6)-(9); Owens, Iterative Learning Control (Springer, 2016).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from ilc_analysis.ilc.convergence import LearningLaw, convergence, lti_filter
from ilc_analysis.ilc.laws import relative_degree
from ilc_analysis.ilc.lifted import _sigma_max, lifted_analysis, lifted_operator
from ilc_analysis.systems.lti import as_lti
from ilc_analysis.arguments import bounded_int
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.results import ShortRepr

__all__ = ["DENSE_MAX_N", "MAX_TRIAL_SAMPLES", "FrequencyCondition", "LiftedVerdicts", "LawVerdicts", "WorstCase",
           "worst_case",
           "frequency_condition", "error_domain_operator", "lifted_verdicts", "law_verdicts", "set_lifted_verdicts"]

#: Largest N whose lifted matrices are formed densely for a certified SVD (dense SVD and eigenvalues well under a second).
DENSE_MAX_N = 400
#: Largest trial length of the lifted analysis (1e5 samples: 100 s at 1 kHz).
MAX_TRIAL_SAMPLES = 100_000
#: Relative slack added to a dense singular value: LAPACK's SVD is backward stable (error <= ~N eps ||M||,
#: 1e-13 at N = 400) and each mat-vec through sections rounds at ~1e-15 relative; 1e-10 covers both.
DENSE_SLACK = 1e-10
#: Restarts of ARPACK for the optimisation laws above DENSE_MAX_N.
ARNOLDI_MAXITER = 30


def _fin(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


@dataclass(frozen=True, repr=False)
class FrequencyCondition(ShortRepr):
    """||E||_inf < 1 on the infinite-trial symbol, decided on the certified upper bound."""

    hinf_lower: float
    hinf_upper: float
    holds: bool
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"hinf_lower": _fin(self.hinf_lower), "hinf_upper": _fin(self.hinf_upper), "holds": self.holds,
                "reason": self.reason}


def frequency_condition(law: Any, plant: Any) -> FrequencyCondition:
    """Certified ||E||_inf of ``law`` on ``plant`` (fails closed, see :func:`ilc_analysis.ilc.convergence.convergence`)."""
    c = convergence(law, plant)
    why = c.reason or f"||E||_inf <= {c.hinf_upper:.10g} < 1 (certified upper bound)"
    return FrequencyCondition(c.hinf_lower, c.hinf_upper, c.holds, why)


@dataclass(frozen=True, repr=False)
class WorstCase(ShortRepr):
    """The frequency condition of one law on several plants, and the worst of them.

    Attributes
    ----------
    labels : tuple of str
        Name of each plant (e.g. ``"alpha = 1.5"``).
    conditions : tuple of FrequencyCondition
        The certified condition on each plant.
    worst : int
        Index of the plant with the largest verified upper end (an unstable plant is worst).
    """

    labels: tuple[str, ...]
    conditions: tuple[FrequencyCondition, ...]
    worst: int

    @property
    def holds(self) -> bool:
        """The condition holds on every plant (each decided on its verified upper end)."""
        return all(c.holds for c in self.conditions)

    @property
    def hinf_upper(self) -> float:
        """The worst plant's verified upper end of ||E||_inf."""
        return self.conditions[self.worst].hinf_upper

    @property
    def worst_label(self) -> str:
        """The worst plant's label."""
        return self.labels[self.worst]

    def _summary_items(self) -> list[tuple[str, Any]]:
        return [("plants", len(self.labels)), ("worst_label", self.worst_label), ("hinf_upper", self.hinf_upper),
                ("holds", self.holds)]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"holds": self.holds, "worst": self.worst_label, "hinf_upper": _fin(self.hinf_upper),
                "plants": {k: c.to_dict() for k, c in zip(self.labels, self.conditions)}}


def worst_case(law: Any, plants: Sequence[Any], *, labels: Sequence[str] | None = None) -> WorstCase:
    """The certified frequency condition of ``law`` on every plant of ``plants``, and the worst one.

    Parameters
    ----------
    law : LearningLaw, GradientLaw or NormOptimalLaw
        Any law of :mod:`ilc_analysis.ilc`.
    plants : sequence of Lti or convertible (python-control, scipy.signal)
        The plants the law may meet, e.g. the sampled loop at several inertia ratios
        (:func:`ilc_analysis.dob.sampled_loop.sampled_loop` with ``alpha=...``).
    labels : sequence of str, keyword-only, optional
        One name per plant (default ``"plant 1"``, ...).

    Returns
    -------
    WorstCase

    Examples
    --------
    >>> from ilc_analysis import PdGains, design_q, discretize_dob, make_law, robust_filter, sampled_loop
    >>> from ilc_analysis import impulse_invariant, loop_G
    >>> g, dt = PdGains(3600, 120), 1e-3
    >>> dob = discretize_dob(design_q(2, 15.0), dt_s=dt)
    >>> law = make_law("control", impulse_invariant(loop_G(g), dt), robust_filter(2, 20.0, dt))
    >>> ratios = (0.8, 1.0, 1.5)
    >>> wc = worst_case(law, [sampled_loop(g, dob, dt_s=dt, alpha=a) for a in ratios],
    ...                 labels=[f"alpha = {a:g}" for a in ratios])
    >>> wc.holds, wc.worst_label
    (True, 'alpha = 1.5')
    """
    systems = [as_lti(p) for p in plants]
    if not systems:
        raise InvalidParameter("plants: expected at least one plant, got none")
    names = tuple(f"plant {i + 1}" for i in range(len(systems))) if labels is None else tuple(map(str, labels))
    if len(names) != len(systems):
        raise InvalidParameter(f"labels: expected one label per plant ({len(systems)}), got {len(names)}")
    conds = tuple(frequency_condition(law, p) for p in systems)
    uppers = [c.hinf_upper if np.isfinite(c.hinf_upper) else np.inf for c in conds]
    return WorstCase(names, conds, int(np.argmax(uppers)))


def _plant_g(plant: Any, m: int, n: int) -> spla.LinearOperator:
    """G_t: rows m..m+N-1 of the lifted plant (N x N)."""
    pf = lti_filter(plant)

    def mat(x):
        v = np.asarray(x, float).reshape(n, -1).T
        return pf.apply(np.concatenate([v, np.zeros((v.shape[0], m))], axis=1))[:, m:].T

    def rmat(y):
        w = np.asarray(y, float).reshape(n, -1).T
        return pf.apply_transpose(np.concatenate([np.zeros((w.shape[0], m)), w], axis=1))[:, :n].T

    return spla.LinearOperator((n, n), matvec=lambda x: mat(x)[:, 0], rmatvec=lambda y: rmat(y)[:, 0],
                               matmat=mat, rmatmat=rmat, dtype=np.float64)


def _commutes(law: Any, plant: Any) -> bool:
    return (not law.q.zero_phase) and (not law.has_state_weight) and relative_degree(plant) >= law.advance


def error_domain_operator(law: Any, plant: Any, n: int) -> spla.LinearOperator | None:
    """M_e = Q (I + G B) matrix-free when it is exact (see the module docstring), else None."""
    if not _commutes(law, plant):
        return None
    g = _plant_g(plant, law.advance, n)

    def mat(x):
        e = np.asarray(x, float).reshape(n, -1).T
        return law.q.apply(e + g.matmat(law.learn(e).T).T).T

    def rmat(y):
        w = law.q.apply_transpose(np.asarray(y, float).reshape(n, -1).T)
        return (w + law.learn_transpose(g.rmatmat(w.T).T)).T

    return spla.LinearOperator((n, n), matvec=lambda x: mat(x)[:, 0], rmatvec=lambda y: rmat(y)[:, 0],
                               matmat=mat, rmatmat=rmat, dtype=np.float64)


def _dense_error_matrix(law: Any, plant: Any, mv: NDArray[np.float64]) -> tuple[NDArray[np.float64] | None, str]:
    n = mv.shape[0]
    op = error_domain_operator(law, plant, n)
    if op is not None:
        return op.matmat(np.eye(n)), ""
    g = _plant_g(plant, law.advance, n).matmat(np.eye(n))
    if relative_degree(plant) != law.advance or not np.all(np.abs(np.diag(g)) > 0):
        return None, (f"error-domain operator undefined: the lifted plant G (rows advance = {law.advance}..) is "
                      f"singular (plant relative degree {relative_degree(plant)})")
    return g @ mv @ sla.solve_triangular(g, np.eye(n), lower=True), ""


@dataclass(frozen=True, repr=False)
class LiftedVerdicts(ShortRepr):
    """Finite-trial verdicts for trial length N (see the module docstring).

    ``sigma_max_*`` are the computed values (dense SVD, or a matrix-free
    Rayleigh-Ritz lower bound), ``sigma_max_*_upper`` the certified upper
    bounds the verdicts are decided on (inf when none is available).
    """

    n: int
    sigma_max_error: float
    sigma_max_error_upper: float
    sigma_max_input: float
    sigma_max_input_upper: float
    rho: float
    rho_method: str
    monotone_error: bool
    monotone_input: bool
    asymptotic: bool
    reasons: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the ``ctilc ilc`` contract keys first)."""
        return {"N": self.n, "sigma_max_error": _fin(self.sigma_max_error),
                "sigma_max_input": _fin(self.sigma_max_input), "rho": _fin(self.rho),
                "monotone_error": self.monotone_error, "monotone_input": self.monotone_input,
                "asymptotic": self.asymptotic, "sigma_max_error_upper": _fin(self.sigma_max_error_upper),
                "sigma_max_input_upper": _fin(self.sigma_max_input_upper), "rho_method": self.rho_method,
                "reasons": list(self.reasons)}


def _est(value: float) -> str:
    """An estimate for a reason text: the number, or why there is none (no 'nan' in a sentence)."""
    if np.isfinite(value):
        return f"{value:.10g}"
    return "beyond the float range" if value == np.inf else "not computed"


def _verdict(name: str, what: str, value: float, upper: float) -> tuple[bool, str]:
    if upper < 1.0:
        return True, f"{name}: {what} <= {upper:.10g} < 1 (certified)"
    if np.isfinite(upper):
        return False, f"{name}: {what} upper bound {upper:.10g} >= 1 (computed {_est(value)})"
    return False, f"{name}: fails closed: no certified upper bound of {what} at this N (estimate {_est(value)})"


def _rho_reason(rho: float, rho_upper: float, how: str, asym: bool) -> str:
    """The asymptotic verdict's reason: on what it was decided (review finding: an uncertified estimate
    below 1 was printed as ">= 1")."""
    if not np.isfinite(rho_upper):
        return (f"asymptotic: fails closed: no certified upper bound of rho(M) at this N "
                f"(estimate {_est(rho)}, {how})")
    if how == "arnoldi" or how.startswith("upper"):          # decided on a bound, rho itself only estimated
        return f"asymptotic: rho(M) <= {rho_upper:.10g} {'<' if asym else '>='} 1 (estimate {_est(rho)}, {how})"
    return f"asymptotic: rho(M) = {_est(rho)} {'<' if asym else '>='} 1; {how}"    # exact (diagonal, dense)


def _dense(law: Any, plant: Any, n: int) -> tuple[float, float, float, float, float, str, list[str]]:
    mv = lifted_operator(law, plant, n).matmat(np.eye(n))
    s_in = float(np.linalg.svd(mv, compute_uv=False)[0])
    me, why = _dense_error_matrix(law, plant, mv)
    s_err = float(np.linalg.svd(me, compute_uv=False)[0]) if me is not None else float("nan")
    if np.allclose(np.triu(mv, 1), 0.0, atol=1e-14 * max(1.0, s_in)):
        rho, how = float(np.max(np.abs(np.diag(mv)))), "diagonal (lower-triangular M)"
    else:
        rho, how = float(np.max(np.abs(np.linalg.eigvals(mv)))), "dense eigenvalues"
    up = lambda s: s * (1 + DENSE_SLACK) + DENSE_SLACK if np.isfinite(s) else float("inf")  # noqa: E731
    return s_err, up(s_err), s_in, up(s_in), rho, how, [why] if why else []


def _matrix_free_input(law: Any, plant: Any, n: int, seed: int) -> tuple[float, float, str]:
    """sigma_max and rho of M_v without forming it (ARPACK capped for the optimisation laws,
    whose every mat-vec is an inner solve)."""
    if isinstance(law, LearningLaw):
        la = lifted_analysis(law, plant, n, seed=seed)
        return la.sigma_max, la.spectral_radius, la.rho_method
    rng = np.random.default_rng(seed)
    op = lifted_operator(law, plant, n)
    smax = _sigma_max(op, law, plant, rng)
    try:
        vals = spla.eigs(op, k=1, which="LM", v0=rng.standard_normal(n), return_eigenvectors=False, tol=1e-10,
                         ncv=min(n, 30), maxiter=ARNOLDI_MAXITER)
        return smax, float(np.max(np.abs(vals))), "arnoldi"
    except spla.ArpackNoConvergence:
        return smax, smax, "upper bound (sigma_max); arnoldi did not converge"


def lifted_verdicts(law: Any, plant: Any, n: int, *, seed: int = 0) -> LiftedVerdicts:
    """sigma_max on the error and on the input, and rho, of ``law`` on ``plant`` for trial length ``n``.

    Parameters
    ----------
    law : LearningLaw, GradientLaw or NormOptimalLaw
    plant : Lti or convertible
        Discrete plant from v to y (the true plant; the law holds its nominal).
    n : int
        Trial length in samples, in [2, ``MAX_TRIAL_SAMPLES``].
    seed : int, keyword-only
        Seed of the random start vectors (reproducible).
    """
    n = bounded_int("trial_samples", n, 2, MAX_TRIAL_SAMPLES)
    plant = as_lti(plant)
    reasons: list[str] = []
    if n <= DENSE_MAX_N:
        s_err, u_err, s_in, u_in, rho, how, reasons = _dense(law, plant, n)
        rho_upper = rho * (1 + DENSE_SLACK) if how.startswith("diagonal") else rho
    else:
        s_in, rho, how = _matrix_free_input(law, plant, n, seed)
        op = error_domain_operator(law, plant, n)
        s_err = (_sigma_max(op, law, plant, np.random.default_rng(seed)) if op is not None else float("nan"))
        if op is None:
            reasons.append("error-domain operator not formed matrix-free for this law/filter at this N")
        bound = float("inf")
        if isinstance(law, LearningLaw) and _commutes(law, plant):
            bound = convergence(law, plant).hinf_upper      # M = T_N(E): sigma_max <= ||E||_inf
        u_in = bound if np.isfinite(bound) else float("inf")
        u_err = bound if (np.isfinite(bound) and op is not None) else float("inf")
        # An Arnoldi eigenvalue is an estimate, not a bound: decided on rho <= sigma_max(M_v) <= u_in
        # (certified) instead, so it fails closed without a certified sigma bound.
        rho_upper = rho if how == "diagonal" else u_in
    mon_e, r_e = _verdict("monotone_error", "sigma_max(M_e)", s_err, u_err)
    mon_i, r_i = _verdict("monotone_input", "sigma_max(M_v)", s_in, u_in)
    asym = bool(rho_upper < 1.0)
    r_a = _rho_reason(rho, rho_upper, how, asym)
    return LiftedVerdicts(n, s_err, u_err, s_in, u_in, rho, how, mon_e, mon_i, asym, tuple(reasons + [r_e, r_i, r_a]))


@dataclass(frozen=True, repr=False)
class LawVerdicts(ShortRepr):
    """Every verdict of one law on one plant for one trial length."""

    law: dict[str, Any]
    frequency_condition: FrequencyCondition
    lifted: LiftedVerdicts
    plant: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``frequency_condition``, ``lifted``, ``law``, ``plant``."""
        return {"frequency_condition": self.frequency_condition.to_dict(), "lifted": self.lifted.to_dict(),
                "law": self.law, "plant": self.plant}


def law_verdicts(law: Any, plant: Any, n: int, *, plant_label: str = "plant", seed: int = 0) -> LawVerdicts:
    """Frequency-domain, monotone (error and input) and asymptotic verdicts of ``law`` on ``plant``."""
    return LawVerdicts(law.to_dict(), frequency_condition(law, plant), lifted_verdicts(law, plant, n, seed=seed),
                       plant_label)


#: Power iterations on M^T M for the cheap Rayleigh lower bounds of :func:`set_lifted_verdicts` (a lower bound
#: after any number of steps; 4 from the windowed sinusoid at the certified peak reach ~1e-3 of sigma_max here).
CHEAP_POWER_STEPS = 4
#: Trial length on which the lifted diagonal is read (> 2 (advance + 1) for every advance <= 50).
DIAGONAL_N = 128
#: Relative slack on a lifted diagonal read from one mat-vec (O(N) sections round at ~1e-15 relative).
DIAGONAL_SLACK = 1e-12


def _rayleigh(op: spla.LinearOperator, x: NDArray[np.float64], steps: int) -> float:
    """max ||M x_k|| / ||x_k|| over a few power steps on M^T M: a lower bound of sigma_max(M)."""
    best = 0.0
    for step in range(steps):
        nx = float(np.linalg.norm(x))
        if not nx > 0:
            break
        y = op.matvec(x / nx)
        best = max(best, float(np.linalg.norm(y)))
        if step + 1 < steps:
            x = op.rmatvec(y)
    return best


def _short_diagonal(law: Any, plant: Any, n: int) -> NDArray[np.float64] | None:
    """The diagonal of the lifted M (n x n, formed densely: n <= DIAGONAL_N) when M is lower
    triangular, else None.  The plant acts through its Markov parameters (h_0 = D, h_k = C A^{k-1} B)."""
    m = law.advance
    h = np.zeros(n + m)
    h[0] = plant.d[0, 0]
    x = plant.b[:, 0].copy()
    for k in range(1, n + m):
        h[k] = plant.c[0] @ x
        x = plant.a @ x
    e = sla.toeplitz(h, np.zeros(n))                     # (n + m) x n: column j = P e_j
    mat = law.update(np.eye(n), e.T).T                    # column j = M e_j
    scale = float(np.max(np.abs(mat))) + 1e-300
    if np.any(np.abs(np.triu(mat, 1)) > 1e-12 * scale):   # 1e-12: rounding of the sections, ~1e-15 relative
        return None
    return np.diag(mat).copy()


def _window_sine(n: int, dt_s: float, peak_hz: float) -> NDArray[np.float64]:
    k = np.arange(n)
    f = peak_hz if np.isfinite(peak_hz) else 0.0
    return np.sin(np.pi * (k + 1) / (n + 1)) * np.cos(2 * np.pi * f * dt_s * k)


def set_lifted_verdicts(law: Any, plants: dict[float, Any], n: int, *, worst: float, hinf_upper: float,
                        peak_hz: float, seed: int = 0) -> tuple[LiftedVerdicts, str]:
    """Lifted verdicts over a plant set, cheap enough for ``analyze`` (a few O(N) mat-vecs per plant).

    Parameters
    ----------
    law : LearningLaw, GradientLaw or NormOptimalLaw
    plants : dict
        Inertia ratio -> discrete plant v -> q~ (the sampled loops of the set).
    n : int
        Input samples per trial (the trial run, minus the law's advance).
    worst : float, keyword-only
        The ratio of ``plants`` with the largest certified ||E||_inf.
    hinf_upper, peak_hz : float, keyword-only
        That certified upper bound (the maximum over the set) and the frequency of its peak.

    Returns
    -------
    (LiftedVerdicts, plant description)

    Notes
    -----
    A filter law with a causal Q whose advance does not exceed the plants' relative degree has
    M_v = M_e = T_N(E), lower-triangular Toeplitz: sigma_max <= ||E||_inf (certified, the maximum over
    the set) and rho = max |diag M| read exactly from the first and last columns, on every plant of the
    set; the reported sigma values are Rayleigh lower bounds at the worst plant.  Any other law or
    filter is evaluated at the worst plant only: densely for N <= ``DENSE_MAX_N`` (certified), else
    with a one-vector Rayleigh lower bound of sigma_max(M_v) and the verdicts failing closed (no certified bound;
    ``ctilc ilc --trial-samples N`` computes the full estimates, seconds to a minute at N = 4000).
    """
    n = bounded_int("trial_samples", n, 2, MAX_TRIAL_SAMPLES)
    plant_w = as_lti(plants[worst])
    if isinstance(law, LearningLaw) and all(_commutes(law, as_lti(p)) for p in plants.values()):
        # The diagonal of T_N(E) does not depend on N (interior: E's first Markov parameter; the last rows:
        # their distance to the trial's end), so it is read on a short trial of DIAGONAL_N samples.
        short = min(n, DIAGONAL_N)
        diags = [_short_diagonal(law, as_lti(p), short) for p in plants.values()]
        if all(d is not None for d in diags):
            rho = max(float(np.max(np.abs(d))) for d in diags)
            op = lifted_operator(law, plant_w, n)
            # no certified peak (e.g. an unstable L, failing closed): no start vector, no estimate (review:
            # a vacuous 0.0 was reported)
            s_low = (_rayleigh(op, _window_sine(n, plant_w.dt_s, peak_hz), CHEAP_POWER_STEPS)
                     if np.isfinite(peak_hz) and np.isfinite(hinf_upper) else float("nan"))
            mon, why = _verdict("monotone_error", "sigma_max(M_e) = sigma_max(M_v) <= ||E||_inf", s_low, hinf_upper)
            mon_i, why_i = _verdict("monotone_input", "sigma_max(M_v) <= ||E||_inf", s_low, hinf_upper)
            rho_up = rho * (1 + DIAGONAL_SLACK) + DIAGONAL_SLACK
            asym = bool(rho_up < 1.0)
            r_a = f"asymptotic: rho(M) = max |diag M| = {rho:.10g} (lower-triangular M) {'<' if asym else '>='} 1"
            lv = LiftedVerdicts(n, s_low, hinf_upper, s_low, hinf_upper, rho, "diagonal (lower-triangular M)",
                                mon, mon_i, asym, ("M_v = M_e = T_N(E): causal Q, advance <= relative degree; "
                                                   "sigma values are Rayleigh lower bounds", why, why_i, r_a))
            return lv, ("sampled PD + DOB loop at every inertia ratio evaluated (bounds: the worst case; "
                        f"sigma estimates at the worst ratio {worst:.6g})")
    where = f"sampled PD + DOB loop at the worst inertia ratio {worst:.6g} of the frequency condition"
    if n <= DENSE_MAX_N:
        return lifted_verdicts(law, plant_w, n, seed=seed), where
    op = lifted_operator(law, plant_w, n)
    rng = np.random.default_rng(seed)
    # one Rayleigh quotient only: a mat-vec of norm-optimal ILC is a PCG solve, and no verdict rests on it
    s_in = (_rayleigh(op, _window_sine(n, plant_w.dt_s, peak_hz) + 1e-3 * rng.standard_normal(n), 1)
            if np.isfinite(peak_hz) else float("nan"))
    no = f"fails closed: no certified bound for this law/filter at N = {n} > {DENSE_MAX_N} (dense limit)"
    lv = LiftedVerdicts(n, float("nan"), float("inf"), s_in, float("inf"), float("nan"), "not computed", False,
                        False, False, (f"monotone_error: {no}", f"monotone_input: {no} (Rayleigh lower bound "
                                       f"{_est(s_in)})", f"asymptotic: {no}; rho not computed in analyze"))
    return lv, where
