"""ILC laws beyond plant inversion: P-type, PD-type, any LTI L, and gradient ILC.

Convention (textbook, Bristow et al. 2006): the plant P maps the learned
input v to the output y, e = r - y and

    v^{j+1} = Q (v^j + L e^j).

The toolkit's loop equations use the opposite sign of the error (e = P v + d
with the update v^{j+1} = Q (v^j - K e^j), see :mod:`ilc_analysis.ilc.convergence`); the
two agree term by term with K = L, so every law below is built in the
toolkit's form with ``sign = -1`` and its trial-to-trial operator is
Q (1 - L P) in both conventions.

* ``p``:   L = gamma z^m, m = relative degree of the nominal plant by default.
* ``pd``:  L e = gamma_p e(k+m) + gamma_d (e(k+m) - e(k+m-1)).
* ``lti``: L = z^m num(z)/den(z) (descending powers of z, scipy.signal).
* ``gradient``: v^{j+1} = Q (v^j + beta P_nom^T e^j), the lifted adjoint
  applied by time reversal (never a dense matrix).
* ``norm_optimal``: :mod:`ilc_analysis.ilc.norm_optimal`.

References
----------
Bristow, Tharayil and Alleyne, IEEE Control Systems Magazine 26 (2006);
Owens, Iterative Learning Control (Springer, 2016), ch. 7 (gradient ILC).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
import scipy.signal as sig
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.arguments import deprecated_alias
from ilc_analysis.ilc.convergence import LearningLaw, LtiFilter, ilc_type_arg, law_dict, lti_filter
from ilc_analysis.ilc.filters import RobustFilter
from ilc_analysis.systems.operators import Advanced, delay, inverse_zpk
from ilc_analysis.systems.lti import Lti, as_lti, from_zpk, series
from ilc_analysis.arguments import as_float, as_float_array, nonneg_int, positive_float
from ilc_analysis.results import ShortRepr

__all__ = ["LAW_NAMES", "ARM_LAWS", "frequency_terms", "relative_degree", "p_law", "pd_law", "lti_law", "LiftedNominal", "GradientLaw",
           "gradient_law", "paraconjugate", "symbol_magnitude", "update_joints"]

#: The laws the toolkit analyses (``ctilc ilc --law`` spells them with a hyphen).
LAW_NAMES = ("inversion", "p", "pd", "lti", "norm_optimal", "gradient")


#: Laws that run on the arm (``ilc.law``; ``norm-optimal`` is accepted for ``norm_optimal``).  The gradient and
#: norm-optimal laws are not LTI filters K = z^m H: the coupled six-joint condition of
#: :mod:`ilc_analysis.ilc.coupled` is not evaluated for them (it fails closed in ``analyze``), while the run's
#: validation needs only their ``update`` and applies unchanged.
ARM_LAWS = LAW_NAMES


def frequency_terms(law: Any, w_rad_s: Any) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """(s, b) with the law's infinite-trial symbol E = Q (s + b P) on a plant P at ``w_rad_s``.

    For a filter law K = z^m H: s = 1, b = sign K(e^{jwT}); the gradient and norm-optimal laws
    give theirs (their symbol is the Toeplitz limit of the lifted update, see ``error_symbol``).
    """
    w = np.asarray(w_rad_s, float)
    if hasattr(law, "frequency_terms"):
        return law.frequency_terms(w)
    b = law.sign * np.asarray(law.k.freqresp(w), complex)
    return np.ones_like(b), b


def relative_degree(system: Any) -> int:
    """Poles minus finite zeros of a discrete system (zeros from the Rosenbrock pencil)."""
    sys = as_lti(system)
    return int(sys.poles().size - sys.zeros().size)


def _static(gain: float, dt_s: float) -> Lti:
    return Lti(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[gain]], dt_s, "gain", "static")


def _advance_of(plant_nominal: Any, advance: int | None) -> int:
    return relative_degree(plant_nominal) if advance is None else nonneg_int("advance", advance)


def _learning_law(name: str, k: Advanced, q: RobustFilter, ilc_type: str | None,
                  params: dict[str, Any]) -> LearningLaw:
    return LearningLaw(ilc_type, q, k, lti_filter(k.causal), -1.0, name, tuple(params.items()))


def p_law(plant_nominal: Any, q: RobustFilter, *, gain: float, advance: int | None = None,
          ilc_type: str | None = None, kind: str | None = None) -> LearningLaw:
    """P-type ILC, L = gamma z^m.

    Parameters
    ----------
    plant_nominal : Lti or convertible
        Discrete nominal plant (only its relative degree is used, as the default m).
    q : RobustFilter
        Robust filter (:func:`~ilc_analysis.ilc.filters.unit_filter` for Q = 1).
    gain : float, keyword-only
        Learning gain gamma (any finite real).
    advance : int or None, keyword-only
        m >= 0; default the relative degree of ``plant_nominal``.
    ilc_type : {"control", "command"} or None, keyword-only
        Which input the law learns (u_ILC or r); None for a plain SISO plant.
    kind : str, keyword-only
        Deprecated name of ``ilc_type`` (``"siso"`` meant None).

    Returns
    -------
    LearningLaw

    Examples
    --------
    >>> from ilc_analysis import from_zpk, unit_filter
    >>> law = p_law(from_zpk([], [0.5], 0.5, dt_s=1e-3), unit_filter(1e-3), gain=0.8)
    >>> law.name, law.advance, law.ilc_type
    ('p', 1, None)
    """
    g = as_float("gain", gain)
    m = _advance_of(plant_nominal, advance)
    return _learning_law("p", Advanced(_static(g, q.dt_s), m), q, ilc_type_arg(ilc_type, kind), {"gain": g})


def pd_law(plant_nominal: Any, q: RobustFilter, *, gain: float, gain_d: float, advance: int | None = None,
           ilc_type: str | None = None, kind: str | None = None) -> LearningLaw:
    """PD-type ILC, L e = gamma_p e(k+m) + gamma_d (e(k+m) - e(k+m-1)),
    i.e. L = z^m ((gamma_p + gamma_d) - gamma_d z^-1).

    Parameters
    ----------
    plant_nominal : Lti or convertible
        Discrete nominal plant (only its relative degree is used, as the default m).
    q : RobustFilter
        Robust filter.
    gain, gain_d : float, keyword-only
        gamma_p and gamma_d (finite reals).
    advance : int or None, keyword-only
        m >= 0; default the relative degree of ``plant_nominal``.
    ilc_type : {"control", "command"} or None, keyword-only
        Which input the law learns (u_ILC or r); None for a plain SISO plant.
    kind : str, keyword-only
        Deprecated name of ``ilc_type`` (``"siso"`` meant None).

    Returns
    -------
    LearningLaw
    """
    gp, gd = as_float("gain", gain), as_float("gain_d", gain_d)
    m = _advance_of(plant_nominal, advance)
    h = Lti([[0.0]], [[1.0]], [[-gd]], [[gp + gd]], q.dt_s, "PD", "pd")       # (gp + gd) - gd z^-1
    return _learning_law("pd", Advanced(h, m), q, ilc_type_arg(ilc_type, kind), {"gain": gp, "gain_d": gd})


def lti_law(q: RobustFilter, *, num: Any, den: Any, advance: int = 0, ilc_type: str | None = None,
            kind: str | None = None) -> LearningLaw:
    """Any discrete L = z^m num(z)/den(z), coefficients in descending powers of z.

    ``num/den`` must be proper (deg num <= deg den) with den[0] != 0; the
    advance m makes L non-causal (applied offline to the whole trial).

    Parameters
    ----------
    q : RobustFilter
        Robust filter (its ``dt_s`` is L's sampling period).
    num, den : sequence of float, keyword-only
        Coefficients of L's causal part in descending powers of z.
    advance : int, keyword-only
        m >= 0.
    ilc_type : {"control", "command"} or None, keyword-only
        Which input the law learns (u_ILC or r); None for a plain SISO plant.
    kind : str, keyword-only
        Deprecated name of ``ilc_type`` (``"siso"`` meant None).

    Returns
    -------
    LearningLaw
    """
    h = tf_to_lti("l_num", num, "l_den", den, q.dt_s)
    m = nonneg_int("advance", advance)
    return _learning_law("lti", Advanced(h, m), q, ilc_type_arg(ilc_type, kind),
                         {"l_num": [float(x) for x in np.atleast_1d(num)], "l_den": [float(x) for x in np.atleast_1d(den)]})


def tf_to_lti(num_name: str, num: Any, den_name: str, den: Any, dt_s: float) -> Lti:
    """A proper discrete transfer function from coefficient lists (descending powers of z), via zpk."""
    b = np.trim_zeros(np.atleast_1d(as_float_array(num_name, num)).astype(float), "f")
    a_given = np.atleast_1d(as_float_array(den_name, den)).astype(float)
    if a_given.size and a_given[0] == 0.0 and np.any(a_given):
        # a padded numerator is the usual convention, a padded denominator a typo (review finding)
        raise InvalidParameter(f"{den_name}: expected a non-zero leading coefficient (descending powers of z), "
                               f"got {a_given.tolist()}")
    a = np.trim_zeros(a_given, "f")
    if a.size == 0:
        raise InvalidParameter(f"{den_name}: expected a non-zero denominator, got all zeros")
    if b.size == 0:
        raise InvalidParameter(f"{num_name}: expected a non-zero numerator, got all zeros")
    if b.size > a.size:
        raise InvalidParameter(f"{num_name}: expected a proper transfer function (deg num <= deg den = {a.size - 1}), "
                               f"got degree {b.size - 1}")
    sys = from_zpk(np.roots(b), np.roots(a), b[0] / a[0], dt_s=dt_s, label="tf", method="tf")
    _check_realization(num_name, den_name, b, a, sys)
    return sys


#: Largest relative difference allowed between the impulse response of the zpk realization and the
#: coefficients' own recursion (scipy.signal.lfilter): beyond it the roots lost half the float64 digits.
REALIZATION_RTOL = 1e-8


def _check_realization(num_name: str, den_name: str, b: NDArray[np.float64], a: NDArray[np.float64],
                       sys: Lti) -> None:
    """Refuse coefficients whose roots do not reproduce them: np.roots of clustered or many roots (an FIR
    of 64 taps: 2e-3 relative; (z - 0.9)^20) would silently make another filter than the one given."""
    n = max(4 * a.size, 64)
    impulse = np.zeros(n)
    impulse[0] = 1.0
    ref = sig.lfilter(np.r_[np.zeros(a.size - b.size), b], a, impulse)
    got = lti_filter(sys).apply(impulse)
    err = float(np.max(np.abs(got - ref)) / max(float(np.max(np.abs(ref))), 1e-300))
    if not err <= REALIZATION_RTOL:
        got = f"{err:.2e}" if np.isfinite(err) else "a realization that is not finite"
        raise InvalidParameter(
            f"{num_name}: expected coefficients (with {den_name}) whose zeros and poles reproduce them (impulse "
            f"response within {REALIZATION_RTOL:g} relative), got {got}: ill-conditioned roots (many or "
            f"clustered) or coefficients near the float limits")


@dataclass(frozen=True)
class LiftedNominal:
    """The lifted nominal plant G (N x N): rows ``m..m+N-1`` of the lifted P_nom.

    G is lower-triangular Toeplitz with first column the Markov parameters
    h_m, h_{m+1}, ... of P_nom (m = its relative degree).  G and G^T are
    applied by second-order sections (forward, and in reversed time), built
    once at construction (``sections``): every G and G^T of the laws' updates
    uses the same sections, so the results are bit-for-bit those of building
    them per call (tests/test_law_filter_cache.py).
    """

    system: Lti
    advance: int
    sections: LtiFilter = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "sections", lti_filter(self.system))

    @classmethod
    def of(cls, plant_nominal: Any) -> "LiftedNominal":
        """Wrap a discrete nominal plant."""
        sys = as_lti(plant_nominal)
        if not sys.is_discrete:
            raise InvalidParameter("plant_nominal: expected a discrete-time system, got a continuous one")
        return cls(sys, relative_degree(sys))

    def g(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """G x along the last axis."""
        x = np.asarray(x, float)
        m = self.advance
        y = self.sections.apply(np.concatenate([x, np.zeros(x.shape[:-1] + (m,))], axis=-1))
        return y[..., m:]

    def gt(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """G^T y along the last axis (the adjoint: the filter in reversed time)."""
        y = np.asarray(y, float)
        m = self.advance
        x = self.sections.apply_transpose(np.concatenate([np.zeros(y.shape[:-1] + (m,)), y], axis=-1))
        return x[..., :y.shape[-1]]


def _shifted(e: NDArray[np.float64], m: int, n: int) -> NDArray[np.float64]:
    """e[m:m+n] from a record of n + m samples, or of n samples (zero past the end)."""
    e = np.asarray(e, float)
    if e.shape[-1] == n + m:
        return e[..., m:]
    if e.shape[-1] == n:
        return np.concatenate([e[..., m:], np.zeros(e.shape[:-1] + (m,))], axis=-1)
    raise InvalidParameter(f"e: expected {n} or {n + m} samples, got {e.shape[-1]}")


@dataclass(frozen=True, repr=False)
class GradientLaw(ShortRepr):
    """Gradient ILC v^{j+1} = Q (v^j + beta G^T e^j) (textbook sign; toolkit form ``- beta G^T e``).

    Attributes
    ----------
    ilc_type : {"control", "command"} or None
        Which input the law learns (None: a plain SISO plant).
    q : RobustFilter
    nominal : LiftedNominal
    beta : float
        Step size (> 0); monotone on the nominal plant iff beta ||P_nom||_inf^2 < 2.
    """

    ilc_type: str | None
    q: RobustFilter
    nominal: LiftedNominal
    beta: float
    name: str = "gradient"

    def __post_init__(self) -> None:
        object.__setattr__(self, "ilc_type", ilc_type_arg(self.ilc_type))

    kind = deprecated_alias("kind", "ilc_type")

    @property
    def advance(self) -> int:
        """Samples the error is recorded past the last input (relative degree of P_nom)."""
        return self.nominal.advance

    @property
    def has_state_weight(self) -> bool:
        """False: the update is v + (a term in e only) before Q."""
        return False

    def learn(self, es: NDArray[np.float64]) -> NDArray[np.float64]:
        """The e -> v part before Q on the advanced error: -beta G^T e."""
        return -self.beta * self.nominal.gt(es)

    def learn_transpose(self, w: NDArray[np.float64]) -> NDArray[np.float64]:
        """Transpose of :meth:`learn`."""
        return -self.beta * self.nominal.g(w)

    def update(self, v: NDArray[np.float64], e: NDArray[np.float64]) -> NDArray[np.float64]:
        """The next trial's input (``e`` of n or n + advance samples)."""
        return self.q.apply(self.update_before_q(v, e))

    def update_before_q(self, v: NDArray[np.float64], e: NDArray[np.float64]) -> NDArray[np.float64]:
        """The argument of Q in :meth:`update`: v - beta G^T e."""
        v = np.asarray(v, float)
        return v + self.learn(_shifted(e, self.advance, v.shape[-1]))

    def update_transpose(self, w: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Adjoint of (v, e) -> update(v, e), e of n + advance samples."""
        qt = self.q.apply_transpose(np.asarray(w, float))
        de = self.learn_transpose(qt)
        return qt, np.concatenate([np.zeros(de.shape[:-1] + (self.advance,)), de], axis=-1)

    def error_symbol(self, plant: Any) -> Lti:
        """A causal system with |Q (1 - beta P_nom(1/z) P(z))| on the unit circle."""
        one = Advanced.of(delay(0, self.q.dt_s))
        inner = one.minus(Advanced.of(plant).then(paraconjugate(self.nominal.system).scaled(self.beta)))
        return series(inner.causal, self.q.magnitude_equivalent())

    def frequency_terms(self, w_rad_s: NDArray[np.float64]) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """(s, b) of the infinite-trial symbol E = Q (s + b P): s = 1, b = -beta conj(P_nom) (toolkit sign)."""
        pn = np.asarray(self.nominal.system.freqresp(w_rad_s), complex)
        return np.ones_like(pn), -self.beta * np.conj(pn)

    def to_dict(self) -> dict[str, Any]:
        """The law and its robust filter, JSON-ready."""
        return law_dict(self.name, {"beta": self.beta}, self.q, self.advance, self.ilc_type)


def gradient_law(plant_nominal: Any, q: RobustFilter, *, beta: float, ilc_type: str | None = None,
                 kind: str | None = None) -> GradientLaw:
    """Gradient ILC with step ``beta`` > 0 on the lifted nominal plant.

    Parameters
    ----------
    plant_nominal : Lti or convertible
        Discrete nominal plant P_nom (its transpose G^T is applied to the error).
    q : RobustFilter
        Robust filter.
    beta : float, keyword-only
        Step size > 0; monotone on the nominal plant iff beta ||P_nom||_inf^2 < 2.
    ilc_type : {"control", "command"} or None, keyword-only
        Which input the law learns (u_ILC or r); None for a plain SISO plant.
    kind : str, keyword-only
        Deprecated name of ``ilc_type`` (``"siso"`` meant None).

    Returns
    -------
    GradientLaw
    """
    return GradientLaw(ilc_type_arg(ilc_type, kind), q, LiftedNominal.of(plant_nominal), positive_float("beta", beta))


def paraconjugate(system: Any) -> Advanced:
    """P(1/z) as z^a times a proper (generally unstable) causal system.

    For P = k prod(z - z_i)/prod(z - p_i) with n_z zeros and n_p poles,
    P(1/z) = k prod(-z_i)/prod(-p_i) z^{n_p - n_z} prod'(z - 1/z_i)/prod'(z - 1/p_i)
    over the non-zero roots; on the unit circle P(1/z) = conj(P(z)).
    """
    sys = as_lti(system)
    z, p, k = sys.zpk()
    zn, pn = z[np.abs(z) > 0], p[np.abs(p) > 0]
    gain = float(np.real(k * np.prod(-zn) / np.prod(-pn)))
    adv = p.size - z.size
    extra = max(0, zn.size - pn.size)
    poles = np.concatenate([1.0 / pn, np.zeros(extra)])
    # unit gain first, scaled in state space after: a small gain (T^2-sized) would trip scipy's tf normalisation
    causal = from_zpk(1.0 / zn, poles, 1.0, dt_s=sys.dt_s, label="P~", method="paraconjugate")
    return Advanced(causal, adv + extra).scaled(gain)


def symbol_magnitude(numerator: Advanced, denominator: Advanced, q: RobustFilter) -> Lti:
    """A causal system with |Q N / D| on the unit circle (advances dropped: |z^m| = 1)."""
    d = denominator.causal
    inv = inverse_zpk(d.zeros(), d.poles(), d.gain(), dt_s=d.dt_s)
    return series(series(numerator.causal, inv.causal), q.magnitude_equivalent())


def _q_key(q: RobustFilter) -> tuple[Any, ...] | None:
    """What :meth:`RobustFilter.apply` depends on (None: not a plain RobustFilter, never grouped)."""
    if type(q) is not RobustFilter:
        return None
    return (q.zero_phase, q.sos.shape, np.ascontiguousarray(q.sos, dtype=float).tobytes())


def update_joints(laws: Sequence[Any], v: NDArray[np.float64], e: NDArray[np.float64]) -> NDArray[np.float64]:
    """``column_stack([laws[i].update(v[:, i], e[:, i])])``, with one Q pass over all joints sharing a Q.

    Parameters
    ----------
    laws : sequence of laws (one per joint) with ``update_before_q`` and ``q``
    v : ndarray (n, joints)
        This trial's input per joint.
    e : ndarray (n or n + advance, joints)
        This trial's error per joint.

    Returns
    -------
    ndarray (n, joints)
        Bit-for-bit the per-column updates: ``sosfilt`` along the last axis of a (joints, n) array runs the
        same recursion on every row as on that row alone (same operations in the same order; checked with
        ``np.array_equal`` in tests/test_law_filter_cache.py), so grouping changes no rounding.
    """
    v, e = np.asarray(v, float), np.asarray(e, float)
    if v.ndim != 2 or e.ndim != 2 or v.shape[1] != len(laws) or e.shape[1] != len(laws):
        raise InvalidParameter(f"v, e: expected (samples, {len(laws)}) arrays (one column per law), "
                               f"got {v.shape} and {e.shape}")
    out = np.empty_like(v)
    groups: dict[Any, list[int]] = {}
    for i, law in enumerate(laws):
        key = _q_key(law.q)
        groups.setdefault(key if key is not None else ("single", i), []).append(i)
    for idx in groups.values():
        pre = np.stack([laws[i].update_before_q(v[:, i], e[:, i]) for i in idx])
        out[:, idx] = laws[idx[0]].q.apply(pre).T
    return out
