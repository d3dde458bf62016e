"""The disturbance observer: Q_DOB design, the filters of (5), continuous internal stability.

Signals and signs follow (1)-(5) of the paper, with the double dot that
OCR dropped from (3) restored:

    q~'' = -u_fb - u_DOB + u_ILC + d = u - u_DOB + d,     u = u_ILC - u_fb.

The DOB estimates d through the nominal inverse s^2 and the low-pass Q,
d^ = Q (s^2 q~ - (u - u_DOB)), and applies u_DOB = d^.  Solving for u_DOB
gives (5),

    u_DOB = F1 q~ - F2 u,   F1 = Q s^2 / (1 - Q),   F2 = Q / (1 - Q)

(:mod:`proofs.dob_properness` derives this with sympy).  For an all-pole
Q = D(0)/D(s) of order n with unit DC gain, D(s) - D(0) = s E(s) with
deg E = n - 1, so

    F1 = D(0) s / E(s)       relative degree n - 2: proper iff n >= 2,
    F2 = D(0) / (s E(s))     relative degree n: a pole at s = 0.

The pole of F2 at s = 0 is an integrator of u: realized alone it is only
marginally stable (a constant u ramps its state), so F2 must be run inside
the closed loop, which moves that mode to the poles of Q.  The s cancelled
in F1 is what makes F1 have zero DC gain (a constant q~ offset produces no
u_DOB).

Realization
-----------
Since Q/(1 - Q) = D(0)/(s E(s)), (5) factors as

    u_DOB = Q/(1-Q) (s^2 q~ - u) = G_E(s) (s q~ - eta),   eta = integral of u,
    G_E = s Q/(1-Q) = D(0)/E(s)   (stable, relative degree n - 1).

For n >= 2, G_E s is proper: with G_E = (A_E, B_E, C_E, 0),
s C_E (sI - A_E)^-1 B_E = C_E (sI - A_E)^-1 A_E B_E + C_E B_E.  So the DOB is
one 2-input system of order n (:func:`dob_state_space`),

    [xE; eta]' = [[A_E, -B_E], [0, 0]] [xE; eta] + [[A_E B_E, 0], [0, 1]] [q~; u],
    u_DOB      = [C_E, 0] [xE; eta] + [C_E B_E, 0] [q~; u],

in which the integrator of Q/(1 - Q) is realized once and structurally
(a zero row of the state matrix: its eigenvalue is exactly 0, and exactly
z = 1 after a Tustin or ZOH map, never 1 + roundoff).  Realizing F1 and F2
separately (as the paper's remark suggests) costs n - 1 extra states, the
roots of E, which stay as cancelled (unobservable) modes of the loop:
:func:`continuous_loop_modes` lists them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.signal as sig
from numpy.typing import NDArray

from ilc_analysis import paper
from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.systems.properties import CLUSTER_RADIUS, cluster_centroids, fmt_root
from ilc_analysis.systems.lti import Lti, from_zpk
from ilc_analysis.arguments import positive_float, positive_int
from ilc_analysis.results import ShortRepr

__all__ = [
    "MAX_ORDER", "QFilter", "design_q", "paper_q_filters", "FilterAnalysis", "DobFilters", "dob_filters",
    "DobStateSpace", "dob_state_space", "Mode", "classify_modes", "LoopModes", "continuous_loop_modes",
    "roots_to_pairs",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: Largest Butterworth order accepted.  The slowest root of E (a pole of
#: both filters) moves towards the imaginary axis super-exponentially: real
#: part -2.6e-3 wc at n = 10, -4.5e-4 wc at n = 11, -5.8e-5 wc at n = 12,
#: -3.2e-8 wc at n = 15 (mpmath, 80 digits).  Beyond 10 the filters ring for
#: thousands of cutoff periods (no usable DOB), and boundary tests on their
#: poles would hinge on rounding.
MAX_ORDER = 10

#: Relative rank tolerance of the PBH tests, applied after scaling time by
#: the largest |eigenvalue|, balancing A and normalizing the columns of B
#: and rows of C (PBH ranks are invariant under all three).  On the paper's
#: loops a hidden mode then gives a smallest singular value ratio of
#: 1e-15..1e-16 and a controllable/observable one 2e-3 or more, so 1e-8
#: separates them with five decades either side.
PBH_RTOL = 1e-8


def roots_to_pairs(roots: Any) -> list[list[float]]:
    """Complex roots as JSON-ready ``[re, im]`` pairs."""
    return [[float(np.real(r)), float(np.imag(r))] for r in np.asarray(roots, dtype=np.complex128)]


# ---------------------------------------------------------------- Q design
@dataclass(frozen=True, repr=False)
class QFilter(ShortRepr):
    """An analog Butterworth low-pass Q_DOB(s) with unit DC gain.

    Attributes
    ----------
    order : int
        Filter order n (= relative degree: Q is all-pole).
    cutoff_hz : float
        -3 dB cutoff frequency in Hz.
    poles_normalized : ndarray of complex
        Poles divided by the cutoff in rad/s (on the unit circle).
    """

    order: int
    cutoff_hz: float
    poles_normalized: ComplexArray

    @property
    def cutoff_rad_s(self) -> float:
        """Cutoff in rad/s."""
        return 2.0 * np.pi * self.cutoff_hz

    @property
    def poles_rad_s(self) -> ComplexArray:
        """Poles of Q in rad/s."""
        return self.poles_normalized * self.cutoff_rad_s

    @property
    def relative_degree(self) -> int:
        """Relative degree of Q (all-pole: the order)."""
        return self.order

    def denominator_normalized(self) -> FloatArray:
        """Monic D(s/wc) coefficients, highest power first (D(0) = 1 for Butterworth)."""
        return np.real(np.poly(self.poles_normalized))

    def lti(self) -> Lti:
        """Q as a continuous :class:`Lti` (cascade of sections, no polynomial)."""
        p = self.poles_rad_s
        return from_zpk([], p, float(np.real(np.prod(-p))), label="Q_DOB", method="continuous")

    def freqresp(self, w_rad_s: Any) -> ComplexArray:
        """Q(j w) at angular frequencies ``w_rad_s`` (rad/s), as a product over poles."""
        jw = 1j * np.atleast_1d(np.asarray(w_rad_s, dtype=np.float64)) / self.cutoff_rad_s
        pn = self.poles_normalized
        return np.prod((-pn)[None, :] / (jw[:, None] - pn[None, :]), axis=1)

    def sensitivity(self, w_rad_s: Any) -> ComplexArray:
        """1 - Q(j w): the factor (6) puts on the disturbance (dimensionless)."""
        return 1.0 - self.freqresp(w_rad_s)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"order": self.order, "cutoff_hz": self.cutoff_hz, "relative_degree": self.relative_degree,
                "poles_rad_s": roots_to_pairs(self.poles_rad_s)}


def design_q(order: Any, cutoff_hz: Any) -> QFilter:
    """Analog Butterworth Q_DOB(s) of ``order`` and ``cutoff_hz`` (scipy.signal.butter).

    Parameters
    ----------
    order : int
        1 <= order <= :data:`MAX_ORDER`.
    cutoff_hz : float
        Cutoff (-3 dB) frequency in Hz, > 0.

    Returns
    -------
    QFilter

    References
    ----------
    Section IV of the paper: second order, cutoffs 15, 15, 8, 15, 30, 30 Hz.

    Examples
    --------
    >>> q = design_q(2, 15.0)
    >>> q.relative_degree, round(float(abs(q.freqresp([2 * 3.141592653589793 * 15.0])[0])) ** 2, 12)
    (2, 0.5)
    """
    n = positive_int("order", order)
    if n > MAX_ORDER:
        raise InvalidParameter(f"order: expected an integer in [1, {MAX_ORDER}], got {n}")
    fc = positive_float("cutoff_hz", cutoff_hz)
    _, p, _ = sig.butter(n, 1.0, btype="low", analog=True, output="zpk")
    return QFilter(order=n, cutoff_hz=fc, poles_normalized=np.sort_complex(np.asarray(p, dtype=np.complex128)))


def paper_q_filters() -> tuple[QFilter, ...]:
    """Q_DOB of the paper's six joints (order 2, cutoffs of Section IV)."""
    return tuple(design_q(paper.DOB_ORDER, f) for f in paper.DOB_CUTOFF_HZ)


# ------------------------------------------------------------ filters of (5)
@dataclass(frozen=True, repr=False)
class FilterAnalysis(ShortRepr):
    """One filter of (5) after cancelling common factors s.

    Attributes
    ----------
    name : str
        ``"Qs2_over_1mQ"`` or ``"Q_over_1mQ"``.
    relative_degree : int
        Poles minus zeros; negative means improper.
    poles_rad_s, zeros_rad_s : ndarray of complex
        After cancellation, in rad/s.
    gain : float
        zpk gain (units rad^n / s^n).
    cancelled_at_origin : int
        How many factors s cancelled between the numerator and 1 - Q.
    integrator : bool
        A pole at s = 0 remains.
    """

    name: str
    relative_degree: int
    poles_rad_s: ComplexArray
    zeros_rad_s: ComplexArray
    gain: float
    cancelled_at_origin: int
    integrator: bool

    @property
    def proper(self) -> bool:
        """relative degree >= 0."""
        return self.relative_degree >= 0

    def lti(self) -> Lti:
        """Minimal continuous realization (only for a proper filter)."""
        if not self.proper:
            raise InvalidParameter(f"{self.name}: expected a proper filter to realize, "
                                   f"got relative degree {self.relative_degree}")
        return from_zpk(self.zeros_rad_s, self.poles_rad_s, self.gain, label=self.name, method="continuous")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the ``ctilc dob`` contract keys first)."""
        return {"proper": self.proper, "relative_degree": self.relative_degree,
                "poles": roots_to_pairs(self.poles_rad_s), "zeros": roots_to_pairs(self.zeros_rad_s),
                "gain": self.gain, "cancelled_at_origin": self.cancelled_at_origin,
                "integrator": self.integrator}


@dataclass(frozen=True, repr=False)
class DobFilters(ShortRepr):
    """Q_DOB and the two filters of (5).

    Attributes
    ----------
    q : QFilter
    qs2 : FilterAnalysis
        Q s^2 / (1 - Q), driven by q~.
    q1 : FilterAnalysis
        Q / (1 - Q), driven by u = u_ILC - u_fb.
    """

    q: QFilter
    qs2: FilterAnalysis
    q1: FilterAnalysis

    @property
    def proper(self) -> bool:
        """Both filters proper (so (5) can be realized)."""
        return self.qs2.proper and self.q1.proper

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``order``, ``relative_degree`` (of Q), ``filters``, ``proper``."""
        return {"order": self.q.order, "cutoff_hz": self.q.cutoff_hz, "relative_degree": self.q.relative_degree,
                "filters": {"Qs2_over_1mQ": self.qs2.to_dict(), "Q_over_1mQ": self.q1.to_dict()},
                "proper": self.proper}


def _origin_multiplicity(coeffs: FloatArray) -> int:
    """Number of trailing exact zeros (factors s) of a coefficient vector."""
    m = 0
    while m < coeffs.size - 1 and coeffs[-1 - m] == 0.0:
        m += 1
    return m


def dob_filters(q: QFilter) -> DobFilters:
    """The filters of (5) for ``q``: relative degrees, poles, zeros, cancellations.

    Works on the monic normalized denominator D(s/wc): 1 - Q has numerator
    D - D(0), whose constant term is zero by construction (unit DC gain),
    so the factor s is removed exactly, not by a root finder.

    References
    ----------
    Eq. (5) and the Remark after it.

    Examples
    --------
    >>> f = dob_filters(design_q(2, 15.0))
    >>> f.qs2.relative_degree, f.q1.relative_degree, f.q1.integrator, f.proper
    (0, 2, True, True)
    """
    if not isinstance(q, QFilter):
        raise InvalidType(f"q: expected a QFilter (see design_q), got {type(q).__name__}")
    d_norm = q.denominator_normalized()
    num0 = d_norm[-1]                          # D(0): Q = D(0) / D(s/wc)
    one_minus = d_norm.copy()
    one_minus[-1] = 0.0                         # D - D(0), exact
    m0 = _origin_multiplicity(one_minus)        # multiplicity of s = 0 in 1 - Q
    e_coeffs = one_minus[: one_minus.size - m0]
    e_roots = np.sort_complex(np.roots(e_coeffs).astype(np.complex128)) if e_coeffs.size > 1 else np.zeros(0, complex)
    wc, n = q.cutoff_rad_s, q.order
    gain = float(num0 * wc ** n)
    analyses = []
    for name, s_power in (("Qs2_over_1mQ", 2), ("Q_over_1mQ", 0)):
        c = min(s_power, m0)
        poles = np.concatenate([np.zeros(m0 - c, complex), wc * e_roots])
        zeros = np.zeros(s_power - c, complex)
        analyses.append(FilterAnalysis(name, int(poles.size - zeros.size), poles, zeros, gain, c, m0 - c > 0))
    return DobFilters(q=q, qs2=analyses[0], q1=analyses[1])


# ------------------------------------------------------- shared realization
@dataclass(frozen=True)
class DobStateSpace:
    """The DOB of (5) as one 2-input continuous system of order n.

    ``x' = a x + b [q~; u]``, ``u_DOB = c x + d [q~; u]``; column 0 of
    ``b``/``d`` realizes Q s^2/(1-Q), column 1 realizes -Q/(1-Q).  The
    last state is the integral of u (module docstring).
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray
    order: int
    cutoff_hz: float

    def filter_lti(self, which: str) -> Lti:
        """``"Qs2_over_1mQ"`` or ``"Q_over_1mQ"`` as a SISO :class:`Lti` (signs as in (5))."""
        col, sign = _FILTER_COLUMNS[which]
        return Lti(self.a, sign * self.b[:, [col]], self.c, sign * self.d[:, [col]], None, which, "continuous")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"a": self.a.tolist(), "b": self.b.tolist(), "c": self.c.tolist(), "d": self.d.tolist(),
                "inputs": ["q_tilde", "u"], "order": self.order, "cutoff_hz": self.cutoff_hz}


#: Column of the 2-input DOB realizing each filter of (5), and its sign there.
_FILTER_COLUMNS = {"Qs2_over_1mQ": (0, 1.0), "Q_over_1mQ": (1, -1.0)}


def dob_state_space(filters: DobFilters) -> DobStateSpace:
    """Minimal 2-input realization of (5) with a structural integrator (module docstring).

    Raises
    ------
    InvalidParameter
        When Q s^2/(1-Q) is improper (order 1).
    """
    if not filters.proper:
        raise InvalidParameter(f"filters: expected proper filters of (5) (Q of order >= 2), "
                               f"got Q of order {filters.q.order}")
    f2 = filters.q1
    e_poles = f2.poles_rad_s[f2.poles_rad_s != 0]          # roots of E, in rad/s
    g_e = from_zpk([], e_poles, f2.gain)                    # G_E = s Q/(1-Q), order n - 1 >= 1
    n = g_e.order + 1
    a = np.zeros((n, n))
    a[:-1, :-1], a[:-1, -1:] = g_e.a, -g_e.b
    b = np.zeros((n, 2))
    b[:-1, :1], b[-1, 1] = g_e.a @ g_e.b, 1.0
    c = np.hstack([g_e.c, [[0.0]]])
    d = np.array([[float((g_e.c @ g_e.b)[0, 0]), 0.0]])
    return DobStateSpace(a=a, b=b, c=c, d=d, order=filters.q.order, cutoff_hz=filters.q.cutoff_hz)


# -------------------------------------------------------- mode classification
@dataclass(frozen=True)
class Mode:
    """One eigenvalue of an interconnection and what it is.

    Attributes
    ----------
    value : complex
        Eigenvalue (rad/s for continuous, z for discrete).
    kind : str
        ``"stable"``, ``"cancelled"`` (stable and hidden from the loop's
        inputs/output), ``"marginal"`` (on the boundary) or ``"unstable"``.
    controllable, observable : bool
        PBH tests against the exogenous inputs and the output q~.
    """

    value: complex
    kind: str
    controllable: bool
    observable: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"value": [float(self.value.real), float(self.value.imag)], "kind": self.kind,
                "controllable": self.controllable, "observable": self.observable}


def _rank_deficiency(m: NDArray[np.complex128], n: int) -> int:
    sv = sla.svdvals(m)
    return int(n - np.count_nonzero(sv > PBH_RTOL * max(sv[0], 1e-300)))


def _scaled(a: FloatArray, b: FloatArray, c: FloatArray, *,
            time_scale: bool) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    """Balanced (a, b, c) with unit-norm columns of b and rows of c.

    With ``time_scale`` (continuous systems) a is first divided by its
    largest |eigenvalue| w, returned last (1.0 otherwise: |z| matters).
    """
    lam_max = float(np.max(np.abs(sla.eigvals(a))))
    w = lam_max if (time_scale and lam_max > 0) else 1.0
    _, (scale, _) = sla.matrix_balance(a / w, permute=False, separate=True)
    ab = (a / w * scale[None, :]) / scale[:, None]
    bb, cb = b / scale[:, None], c * scale[None, :]
    bn, cn = np.linalg.norm(bb, axis=0), np.linalg.norm(cb, axis=1)
    return ab, bb[:, bn > 0] / bn[bn > 0], cb[cn > 0] / cn[cn > 0, None], w


def classify_modes(a: Any, b: Any, c: Any, *, discrete: bool, tol: float = 1e-10) -> tuple[Mode, ...]:
    """Eigenvalues of ``a`` classified as stable, cancelled, marginal or unstable.

    A mode is *cancelled* when it is stable but not controllable from the
    columns of ``b`` or not observable from the rows of ``c`` (PBH rank
    test, :data:`PBH_RTOL`).  Repeated eigenvalues (closer than
    :data:`~ilc_analysis.systems.properties.CLUSTER_RADIUS`) are judged at their
    centroid, which is accurate where the members are not, and reported
    at it; a cluster of m with PBH deficiency k has min(m, k) hidden
    members.  A mode within ``tol`` of the stability boundary (|z| = 1 or
    Re s = 0) is *marginal* and one beyond it *unstable*, hidden or not.
    Continuous modes are compared in the time-scaled problem (s / max|s|).
    """
    a, b, c = (np.atleast_2d(np.asarray(x, dtype=np.float64)) for x in (a, b, c))
    n = a.shape[0]
    if n == 0:
        return ()
    ab, bb, cb, w = _scaled(a, b, c, time_scale=not discrete)
    lam_all = sla.eigvals(a)
    out: list[Mode] = []
    for centre in cluster_centroids(lam_all):
        members = int(np.count_nonzero(np.abs(lam_all - centre) <= CLUSTER_RADIUS * (1.0 + abs(centre))))
        lam_s = centre / w
        k_c = _rank_deficiency(np.hstack([lam_s * np.eye(n) - ab, bb]), n)
        k_o = _rank_deficiency(np.vstack([lam_s * np.eye(n) - ab, cb]), n)
        dist = abs(centre) - 1.0 if discrete else centre.real / w
        for i in range(max(members, 1)):
            ctrb, obsv = i >= min(members, k_c), i >= min(members, k_o)
            if dist > tol:
                kind = "unstable"
            elif dist >= -tol:
                kind = "marginal"
            else:
                kind = "stable" if (ctrb and obsv) else "cancelled"
            out.append(Mode(complex(centre), kind, ctrb, obsv))
    return tuple(sorted(out, key=lambda m: (m.value.real, m.value.imag)))


# ------------------------------------------------ continuous PD + DOB loop
@dataclass(frozen=True, repr=False)
class LoopModes(ShortRepr):
    """Every mode of a PD + DOB interconnection, classified.

    Attributes
    ----------
    gains : PdGains
    q : QFilter or None
        None for the PD-only loop.
    alpha : float
        Inertia ratio M_true / M_nominal.
    realization : str
        ``"separate"`` (F1 and F2 each minimal, as (5) is written) or
        ``"shared"`` (one 2-input state, :func:`dob_state_space`).
    modes : tuple of Mode
    state_names : tuple of str
    """

    gains: PdGains
    q: QFilter | None
    alpha: float
    realization: str
    modes: tuple[Mode, ...]
    state_names: tuple[str, ...]

    @property
    def internally_stable(self) -> bool:
        """Every mode, cancelled ones included, strictly stable."""
        return all(m.kind in ("stable", "cancelled") for m in self.modes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"kp": self.gains.kp, "kd": self.gains.kd, "alpha": self.alpha,
                "q": None if self.q is None else self.q.to_dict(), "realization": self.realization,
                "internally_stable": self.internally_stable, "state_names": list(self.state_names),
                "modes": [m.to_dict() for m in self.modes],
                "summary": ", ".join(f"{fmt_root(m.value)} ({m.kind})" for m in self.modes)}


def _dob_blocks(filters: DobFilters, realization: str) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, list]:
    """(a, b [q~, u], c, d [q~, u], names) of the DOB in the chosen realization."""
    if realization == "shared":
        ss = dob_state_space(filters)
        return ss.a, ss.b, ss.c, ss.d, [f"dob_E{i}" for i in range(ss.order - 1)] + ["dob_integral_u"]
    if realization != "separate":
        raise InvalidParameter(f"realization: expected 'separate' or 'shared', got {realization!r}")
    f1, f2 = filters.qs2.lti(), filters.q1.lti()
    a = sla.block_diag(f1.a, f2.a)
    b = np.block([[f1.b, np.zeros((f1.order, 1))], [np.zeros((f2.order, 1)), -f2.b]])
    c = np.hstack([f1.c, f2.c])
    d = np.array([[f1.d[0, 0], -f2.d[0, 0]]])
    return a, b, c, d, [f"F1_{i}" for i in range(f1.order)] + [f"F2_{i}" for i in range(f2.order)]


def continuous_loop_modes(gains: PdGains, q: QFilter | None, *, alpha: float = 1.0,
                          realization: str = "separate") -> LoopModes:
    """Modes of the continuous PD + DOB loop as realized by (5).

    Plant q~'' = -(u_fb + u_DOB - u_ILC)/alpha + d (inertia M = alpha M0,
    nominal DOB); PD (4) u_fb = kd (q~' - r') + kp (q~ - r).  States: the
    plant (q~, q~') and the DOB filters.  Exogenous inputs for the PBH
    tests: u_ILC, r, r', d; output q~.

    Returns
    -------
    LoopModes
        With alpha = 1 and Q of order n: the poles of Q, the two PD poles,
        and (``"separate"``) the n - 1 roots of E, cancelled.
    """
    if not isinstance(gains, PdGains):
        raise InvalidType(f"gains: expected PdGains, got {type(gains).__name__}")
    beta = 1.0 / positive_float("alpha", alpha)
    kp, kd = gains.kp, gains.kd
    if q is None:
        da, db, dc, dd, names = np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), np.zeros((1, 2)), []
    else:
        da, db, dc, dd, names = _dob_blocks(dob_filters(q), realization)
    nd = da.shape[0]
    # Signals as rows over [x1=q~, x2=q~', xi (nd), u_ilc, r, r_dot, d].
    nx, ni = 2 + nd, 4
    eye = np.eye(nx + ni)
    y, yd, xi = eye[0], eye[1], eye[2:2 + nd]
    u_ilc, r, r_dot, dist = (eye[nx + i] for i in range(ni))
    u_fb = kd * (yd - r_dot) + kp * (y - r)
    u = u_ilc - u_fb
    u_dob = dc[0] @ xi + dd[0, 0] * y + dd[0, 1] * u if nd else 0.0 * y
    v = -u + u_dob
    rows = np.vstack([yd, -beta * v + dist] + ([da @ xi + np.outer(db[:, 0], y) + np.outer(db[:, 1], u)] if nd else []))
    modes = classify_modes(rows[:, :nx], rows[:, nx:], eye[0][None, :nx], discrete=False)
    return LoopModes(gains, q, float(1.0 / beta), realization if q is not None else "pd-only",
                     modes, tuple(["q_tilde", "q_tilde_dot"] + names))
