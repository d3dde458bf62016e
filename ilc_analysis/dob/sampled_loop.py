"""The sampled PD + DOB loop the runtime runs: ZOH plant, discrete PD and DOB, delay.

Once per period T the controller reads q (so q~[k]) and computes

    u_fb[k]  = kp (q~[k] - r[k]) + kd ((q~[k] - q~[k-1]) - (r[k] - r[k-1])) / T,
    u[k]     = u_ILC[k] - u_fb[k],
    u_DOB[k] = DOB(q~, u)[k]                       (the discretized filters of (5)),
    v[k]     = u_fb[k] + u_DOB[k] - u_ILC[k],

which is the sampled form of (4) (u_fb = -[kd (r' - q~') + kp (r - q~)]) and
(5).  v is applied d samples later (d = 0: at once, for the whole period)
and held by a ZOH on the plant q~'' = -v / alpha + d_dist, where
alpha = M_true / M_nominal (computed torque and DOB use the nominal
inertia).  The disturbance is taken piecewise constant over each period.

Discretization of the DOB
-------------------------
The 2-input DOB of :func:`ilc_analysis.dob.observer.dob_state_space` (one state of
order n, the integrator of Q/(1-Q) as an explicit integral of u) is mapped
as a whole by Tustin (bilinear, default) or ZOH.  Why Tustin on that
realization:

* the filter inputs are samples, not held signals, and Tustin is the
  trapezoidal rule for them; it maps stable to stable without aliasing, and
  its frequency warping is below 0.3 % at the paper's cutoffs (<= 30 Hz)
  for T = 1 ms;
* s = 0 maps to z = 1 exactly and the integrator's zero row stays a unit
  row, so the integrator sits exactly at z = 1 (no 1 + roundoff drift) and
  Q s^2/(1-Q) keeps its exact zero at z = 1 (zero DC gain, as in
  continuous time);
* one shared state: no duplicated filter modes, and the integrator is
  realized once, inside the loop, where feedback moves it to a stable
  closed-loop pole (checked by :meth:`SampledLoop.stability`).

Discretizing Q(s) first and forming 1 - Q(z) numerically would instead put
the integrator at 1 +/- roundoff and leave Q s^2/(1-Q) a DC gain ~ 1/roundoff.

The whole loop is assembled as a state-space interconnection of
:class:`~ilc_analysis.systems.lti.Lti` blocks (ZOH plant, PD, delay line) and
the DOB matrices; no polynomial product is formed.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ilc_analysis import paper
from ilc_analysis.dob.observer import DobFilters, Mode, QFilter, classify_modes, dob_filters, dob_state_space, roots_to_pairs
from ilc_analysis.systems.discretize import zoh
from ilc_analysis.exceptions import InvalidParameter, InvalidType
from ilc_analysis.systems.pd_loops import PdGains, paper_gains
from ilc_analysis.systems.properties import Verdict, fmt_root
from ilc_analysis.systems.lti import Lti
from ilc_analysis.arguments import nonneg_int, positive_float
from ilc_analysis.results import ShortRepr

__all__ = [
    "DOB_METHODS", "LOOP_INPUTS", "DiscreteDob", "discretize_dob", "pd_discrete", "delay_line", "plant_zoh",
    "LoopFactor", "loop_factor", "SampledLoop", "sampled_loop_ss", "sampled_loop", "paper_sampled_loops",
    "check_cutoff_below_nyquist", "disturbance_ratio",
]

FloatArray = NDArray[np.float64]

DOB_METHODS = ("tustin", "zoh")
#: Exogenous inputs of the sampled loop, in column order.
LOOP_INPUTS = ("u_ilc", "r", "d")
#: Largest computation delay accepted (50 ms at T = 1 ms): beyond it the loop is unstable for any useful gain.
MAX_DELAY_SAMPLES = 50


def check_cutoff_below_nyquist(cutoff_hz: Any, dt_s: Any) -> float:
    """Return ``cutoff_hz`` after checking 0 < cutoff_hz < 1 / (2 dt_s)."""
    fc = positive_float("cutoff_hz", cutoff_hz)
    t = positive_float("dt_s", dt_s)
    nyq = 0.5 / t
    if not fc < nyq:
        raise InvalidParameter(f"cutoff_hz: expected a value below the Nyquist frequency {nyq:g} Hz "
                               f"of dt_s = {t:g} s, got {fc:g}")
    return fc


# ---------------------------------------------------------------- the DOB
@dataclass(frozen=True, repr=False)
class DiscreteDob(ShortRepr):
    """The discretized DOB of (5): ``x[k+1] = a x + b [q~; u]``, ``u_DOB = c x + d [q~; u]``.

    The runtime steps exactly these matrices (:meth:`step`).  Column 0 of
    ``b``/``d`` realizes Q s^2/(1-Q), column 1 realizes -Q/(1-Q); the last
    state integrates u.

    Attributes
    ----------
    a, b, c, d : ndarray
        Shapes (n, n), (n, 2), (1, n), (1, 2).
    dt_s : float
        Sampling period in s.
    method : str
        ``"tustin"`` or ``"zoh"``.
    order : int
        Order of Q.
    cutoff_hz : float
        Cutoff of Q in Hz.
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray
    dt_s: float
    method: str
    order: int
    cutoff_hz: float

    def __post_init__(self) -> None:
        for name in ("a", "b", "c", "d"):
            arr = np.array(getattr(self, name), dtype=np.float64)
            arr.setflags(write=False)                # frozen means frozen: the runtime shares these
            object.__setattr__(self, name, arr)

    def filter_lti(self, which: str) -> Lti:
        """``"Qs2_over_1mQ"`` or ``"Q_over_1mQ"`` as a discrete SISO :class:`Lti`."""
        try:
            col, sign = {"Qs2_over_1mQ": (0, 1.0), "Q_over_1mQ": (1, -1.0)}[which]
        except KeyError:
            raise InvalidParameter(f"which: expected 'Qs2_over_1mQ' or 'Q_over_1mQ', got {which!r}") from None
        return Lti(self.a, sign * self.b[:, [col]], self.c, sign * self.d[:, [col]], self.dt_s, which, self.method)

    def step(self, x: FloatArray, q_tilde: float, u: float) -> tuple[float, FloatArray]:
        """One sample: return (u_DOB[k], x[k+1]) from x[k], q~[k] and u[k] = u_ILC[k] - u_fb[k]."""
        inp = np.array([q_tilde, u])
        return float(self.c[0] @ x + self.d[0] @ inp), self.a @ x + self.b @ inp

    def poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of ``a`` (z-plane); the integrator is at exactly z = 1."""
        return np.sort_complex(sla.eigvals(self.a))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"a": self.a.tolist(), "b": self.b.tolist(), "c": self.c.tolist(), "d": self.d.tolist(),
                "inputs": ["q_tilde", "u"], "dt_s": self.dt_s, "method": self.method, "order": self.order,
                "cutoff_hz": self.cutoff_hz, "poles": roots_to_pairs(self.poles())}


def discretize_dob(q: QFilter | DobFilters, *, dt_s: float, method: str = "tustin") -> DiscreteDob:
    """Discretize the DOB of (5) for ``q`` at ``dt_s`` (module docstring).

    Parameters
    ----------
    q : QFilter or DobFilters
        Q_DOB (order >= 2 so that (5) is proper).
    dt_s : float, keyword-only
        Sampling period in s; the cutoff must be below 1 / (2 dt_s).
    method : {"tustin", "zoh"}, keyword-only

    Returns
    -------
    DiscreteDob

    Examples
    --------
    >>> from ilc_analysis.dob.observer import design_q
    >>> dob = discretize_dob(design_q(2, 15.0), dt_s=1e-3)
    >>> float(dob.a[-1, -1]), dob.b.shape
    (1.0, (2, 2))
    """
    filters = q if isinstance(q, DobFilters) else dob_filters(q) if isinstance(q, QFilter) else None
    if filters is None:
        raise InvalidType(f"q: expected a QFilter or DobFilters, got {type(q).__name__}")
    t = positive_float("dt_s", dt_s)
    check_cutoff_below_nyquist(filters.q.cutoff_hz, t)
    if method not in DOB_METHODS:
        raise InvalidParameter(f"method: expected one of {DOB_METHODS}, got {method!r}")
    ss = dob_state_space(filters)
    n = ss.a.shape[0]
    if method == "tustin":
        # Bilinear map in state space (scipy's gbt with alpha = 1/2).
        ima = np.eye(n) - 0.5 * t * ss.a
        ad = np.linalg.solve(ima, np.eye(n) + 0.5 * t * ss.a)
        bd = np.linalg.solve(ima, t * ss.b)
        cd = np.linalg.solve(ima.T, ss.c.T).T
        dd = ss.d + 0.5 * ss.c @ bd
    else:
        big = np.zeros((n + 2, n + 2))
        big[:n, :n], big[:n, n:] = ss.a * t, ss.b * t
        ex = sla.expm(big)
        ad, bd, cd, dd = ex[:n, :n], ex[:n, n:], ss.c, ss.d
    # The integrator row is e_n in continuous time and both maps keep it a
    # unit row up to roundoff; make that exact (module docstring).
    unit = np.eye(n)[-1]
    assert np.max(np.abs(ad[-1] - unit)) < 1e-12, "integrator row lost by the discretization"
    ad[-1] = unit
    return DiscreteDob(a=ad, b=bd, c=cd, d=dd, dt_s=t, method=method, order=filters.q.order,
                       cutoff_hz=filters.q.cutoff_hz)


# --------------------------------------------------------- the other blocks
def pd_discrete(gains: PdGains, *, dt_s: float) -> Lti:
    """PD (4) with backward-difference velocity: e = q~ - r -> u_fb = kp e + kd (e - e[k-1]) / T."""
    t = positive_float("dt_s", dt_s)
    return Lti([[0.0]], [[1.0]], [[-gains.kd / t]], [[gains.kp + gains.kd / t]], t, "PD", "backward-difference")


def delay_line(samples: int, *, dt_s: float) -> Lti:
    """z^-samples as a shift register (a static unit gain for 0 samples)."""
    d = nonneg_int("delay_samples", samples)
    if d > MAX_DELAY_SAMPLES + 1:          # + 1: the analysis's "one sample more" perturbed plant at the bound
        raise InvalidParameter(f"delay_samples: expected an integer in [0, {MAX_DELAY_SAMPLES}], got {d}")
    t = positive_float("dt_s", dt_s)
    if d == 0:
        return Lti(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]], t, "delay0", "delay")
    a = np.eye(d, k=-1)
    b = np.zeros((d, 1))
    b[0, 0] = 1.0
    c = np.zeros((1, d))
    c[0, -1] = 1.0
    return Lti(a, b, c, [[0.0]], t, f"delay{d}", "delay")


def plant_zoh(*, dt_s: float) -> Lti:
    """ZOH image of the double integrator 1/s^2 (states q~, q~'; input the acceleration)."""
    return _plant_zoh(positive_float("dt_s", dt_s))


@functools.lru_cache(maxsize=32)
def _plant_zoh(dt_s: float) -> Lti:
    # Lti is frozen, so sharing one instance per period is safe.
    cont = Lti([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]], None, "1/s^2", "continuous")
    return zoh(cont, dt_s)


def _as_discrete_dob(dob: Any, dt_s: float) -> DiscreteDob | None:
    if dob is None or isinstance(dob, DiscreteDob):
        if dob is not None and not np.isclose(dob.dt_s, dt_s, rtol=1e-12, atol=0.0):
            raise InvalidParameter(f"dob: expected a DOB discretized at dt_s = {dt_s:g} s, got dt_s = {dob.dt_s:g}")
        return dob
    if isinstance(dob, (QFilter, DobFilters)):
        return discretize_dob(dob, dt_s=dt_s)
    raise InvalidType(f"dob: expected None, a QFilter, DobFilters or DiscreteDob, got {type(dob).__name__}")


# ------------------------------------------------------- the interconnection
@dataclass(frozen=True, repr=False)
class LoopFactor(ShortRepr):
    """The sampled loop as an affine function of beta = 1/alpha.

    ``A(beta) = a0 + beta * b_plant @ k_state`` and
    ``B(beta) = b0 + beta * b_plant @ k_input``: the plant's input gain
    beta multiplies the applied command v_a = k_state x + k_input [u_ilc, r, d].
    The open loop broken there is ``H(z) = k_state (zI - a0)^-1 b_plant``;
    the closed loop has det(zI - A) = det(zI - a0) (1 - beta H(z)), so the
    loop gain in the negative-feedback convention is L = -beta H.
    """

    a0: FloatArray
    b0: FloatArray
    b_plant: FloatArray
    k_state: FloatArray
    k_input: FloatArray
    c: FloatArray
    dt_s: float
    delay_samples: int
    state_names: tuple[str, ...]

    def a(self, beta: float) -> FloatArray:
        """Closed-loop state matrix at beta = 1/alpha."""
        return self.a0 + beta * self.b_plant @ self.k_state

    def b(self, beta: float) -> FloatArray:
        """Closed-loop input matrix (columns u_ilc, r, d) at beta = 1/alpha."""
        return self.b0 + beta * self.b_plant @ self.k_input

    def open_loop(self) -> Lti:
        """H(z): from the plant-input injection to the applied command v_a."""
        return Lti(self.a0, self.b_plant, self.k_state, [[0.0]], self.dt_s, "H_plant_input", "interconnection")


def loop_factor(gains: PdGains, dob: Any, *, dt_s: float, delay_samples: int = 0) -> LoopFactor:
    """Assemble the sampled PD (+ DOB) loop (module docstring) as a :class:`LoopFactor`.

    Parameters
    ----------
    gains : PdGains
    dob : DiscreteDob, QFilter, DobFilters or None
        None gives the PD-only loop; a QFilter is discretized by Tustin.
    dt_s : float, keyword-only
        Sampling period T in s.
    delay_samples : int, keyword-only
        Computation delay d >= 0 in samples.
    """
    if not isinstance(gains, PdGains):
        raise InvalidType(f"gains: expected PdGains, got {type(gains).__name__}")
    t = positive_float("dt_s", dt_s)
    dd = _as_discrete_dob(dob, t)
    plant, pd, dl = plant_zoh(dt_s=t), pd_discrete(gains, dt_s=t), delay_line(delay_samples, dt_s=t)
    nd = 0 if dd is None else dd.a.shape[0]
    sizes = (plant.order, pd.order, nd, dl.order)
    offs = np.cumsum((0,) + sizes)
    nx = int(offs[-1])
    eye = np.eye(nx + len(LOOP_INPUTS))                     # signals as rows over [x, u_ilc, r, d]
    xs = [eye[offs[i]:offs[i + 1]] for i in range(4)]
    u_ilc, r, dist = (eye[nx + i] for i in range(3))
    y = plant.c[0] @ xs[0]                                  # q~[k]; the plant has no feedthrough
    e = y - r
    u_fb = pd.c[0] @ xs[1] + pd.d[0, 0] * e
    u = u_ilc - u_fb
    u_dob = (dd.c[0] @ xs[2] + dd.d[0, 0] * y + dd.d[0, 1] * u) if dd is not None else 0.0 * y
    v = -u + u_dob
    v_a = dl.c[0] @ xs[3] + dl.d[0, 0] * v
    nxt = [plant.a @ xs[0] + np.outer(plant.b[:, 0], dist), pd.a @ xs[1] + np.outer(pd.b[:, 0], e)]
    nxt.append(dd.a @ xs[2] + np.outer(dd.b[:, 0], y) + np.outer(dd.b[:, 1], u) if dd is not None else xs[2])
    nxt.append(dl.a @ xs[3] + np.outer(dl.b[:, 0], v))
    rows = np.vstack(nxt)
    b_plant = np.zeros((nx, 1))
    b_plant[:plant.order, 0] = -plant.b[:, 0]               # q~'' = -beta v_a + d
    names = ("q_tilde", "q_tilde_dot", "pd_e_prev") + tuple(f"dob{i}" for i in range(nd)) + tuple(
        f"delay{i + 1}" for i in range(dl.order))
    return LoopFactor(a0=rows[:, :nx], b0=rows[:, nx:], b_plant=b_plant, k_state=v_a[None, :nx],
                      k_input=v_a[None, nx:], c=eye[0][None, :nx], dt_s=t, delay_samples=dl.order,
                      state_names=names)


@dataclass(frozen=True, repr=False)
class SampledLoop(ShortRepr):
    """The closed sampled loop from (u_ilc, r, d) to q~[k].

    Attributes
    ----------
    a, b, c, d : ndarray
        Shapes (n, n), (n, 3), (1, n), (1, 3); input columns :data:`LOOP_INPUTS`.
    gains : PdGains
    dob : DiscreteDob or None
    dt_s : float
        Sampling period in s.
    alpha : float
        Inertia ratio M_true / M_nominal.
    delay_samples : int
    state_names : tuple of str
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray
    gains: PdGains
    dob: DiscreteDob | None
    dt_s: float
    alpha: float
    delay_samples: int
    state_names: tuple[str, ...]

    def lti(self, input: str = "u_ilc") -> Lti:  # noqa: A002 - the contract's name
        """The discrete SISO :class:`Lti` from ``input`` (``"u_ilc"``, ``"r"`` or ``"d"``) to q~."""
        try:
            col = LOOP_INPUTS.index(input)
        except ValueError:
            raise InvalidParameter(f"input: expected one of {LOOP_INPUTS}, got {input!r}") from None
        tag = "PD" if self.dob is None else f"PD+DOB({self.dob.cutoff_hz:g} Hz)"
        return Lti(self.a, self.b[:, [col]], self.c, self.d[:, [col]], self.dt_s,
                   f"{input}->q~ {tag} alpha={self.alpha:g} delay={self.delay_samples}", "sampled-loop")

    def poles(self) -> NDArray[np.complex128]:
        """Every mode of the interconnection (z-plane)."""
        return np.sort_complex(sla.eigvals(self.a))

    def spectral_radius(self) -> float:
        """max |pole|."""
        return float(np.max(np.abs(self.poles())))

    def stability(self, *, tol: float = 1e-10) -> Verdict:
        """Internal stability: every mode strictly inside the unit circle (by more than ``tol``)."""
        p = self.poles()
        i = int(np.argmax(np.abs(p)))
        rho = float(abs(p[i]))
        if rho < 1.0 - tol:
            return Verdict(True, f"all {p.size} modes inside the unit circle; outermost {fmt_root(p[i])} "
                                 f"(|z| = {rho:.10g})", tol)
        where = "on" if rho <= 1.0 + tol else "outside"
        return Verdict(False, f"mode {fmt_root(p[i])} {where} the unit circle (|z| = {rho:.10g})", tol)

    def modes(self) -> tuple[Mode, ...]:
        """Modes classified as stable / cancelled / marginal / unstable (PBH against u_ilc, r, d and q~)."""
        return classify_modes(self.a, self.b, self.c, discrete=True)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        st = self.stability()
        return {"kp": self.gains.kp, "kd": self.gains.kd, "dt_s": self.dt_s, "alpha": self.alpha,
                "delay_samples": self.delay_samples, "dob": None if self.dob is None else {
                    "order": self.dob.order, "cutoff_hz": self.dob.cutoff_hz, "method": self.dob.method},
                "state_names": list(self.state_names), "poles": roots_to_pairs(self.poles()),
                "spectral_radius": self.spectral_radius(), "stable": st.holds, "stable_reason": st.reason,
                "modes": [m.to_dict() for m in self.modes()]}


def sampled_loop_ss(gains: PdGains, dob: Any, *, dt_s: float, alpha: float = 1.0,
                    delay_samples: int = 0) -> SampledLoop:
    """The closed sampled loop (all three inputs) for inertia ratio ``alpha``.

    Parameters
    ----------
    gains : PdGains
    dob : DiscreteDob, QFilter, DobFilters or None
        None: PD only.
    dt_s : float, keyword-only
        Sampling period in s.
    alpha : float, keyword-only
        M_true / M_nominal > 0.
    delay_samples : int, keyword-only
        Computation delay in samples (0: applied at once).

    Returns
    -------
    SampledLoop
    """
    beta = 1.0 / positive_float("alpha", alpha)
    dd = _as_discrete_dob(dob, positive_float("dt_s", dt_s))
    fac = loop_factor(gains, dd, dt_s=dt_s, delay_samples=delay_samples)
    return SampledLoop(a=fac.a(beta), b=fac.b(beta), c=fac.c, d=np.zeros((1, len(LOOP_INPUTS))), gains=gains,
                       dob=dd, dt_s=fac.dt_s, alpha=1.0 / beta,
                       delay_samples=fac.delay_samples, state_names=fac.state_names)


def sampled_loop(gains: PdGains, dob: Any, *, dt_s: float, alpha: float = 1.0, delay_samples: int = 0,
                 input: str = "u_ilc") -> Lti:  # noqa: A002 - the contract's name
    """The discrete :class:`Lti` from ``input`` to q~ at the samples (the analysis and the runtime use it).

    Examples
    --------
    >>> from ilc_analysis.dob.observer import design_q
    >>> from ilc_analysis.systems.pd_loops import PdGains
    >>> g = sampled_loop(PdGains(3600, 120), design_q(2, 15.0), dt_s=1e-3, input="r")
    >>> g.order, bool(abs(g.freqresp([1e-3])[0] - 1.0) < 1e-6)
    (5, True)
    """
    return sampled_loop_ss(gains, dob, dt_s=dt_s, alpha=alpha, delay_samples=delay_samples).lti(input)


def paper_sampled_loops(*, dt_s: float = paper.SAMPLING_PERIOD_S, alpha: float = 1.0, delay_samples: int = 0,
                        with_dob: bool = True, method: str = "tustin") -> tuple[SampledLoop, ...]:
    """The sampled loops of the paper's six joints (gains and DOB cutoffs of Section IV)."""
    from ilc_analysis.dob.observer import paper_q_filters

    out = []
    for g, q in zip(paper_gains(), paper_q_filters()):
        dob = discretize_dob(q, dt_s=dt_s, method=method) if with_dob else None
        out.append(sampled_loop_ss(g, dob, dt_s=dt_s, alpha=alpha, delay_samples=delay_samples))
    return tuple(out)


def disturbance_ratio(gains: PdGains, dob: Any, *, dt_s: float, w_rad_s: Any, alpha: float = 1.0,
                      delay_samples: int = 0) -> NDArray[np.float64]:
    """|d -> q~ with DOB| / |d -> q~ PD only| of the sampled loops at ``w_rad_s`` (rad/s).

    The sampled counterpart of |1 - Q(j w)| in (6)-(7): where the two agree,
    the discrete DOB rejects the disturbance as the continuous analysis says.
    """
    with_dob = sampled_loop(gains, dob, dt_s=dt_s, alpha=alpha, delay_samples=delay_samples, input="d")
    pd_only = sampled_loop(gains, None, dt_s=dt_s, alpha=alpha, delay_samples=delay_samples, input="d")
    return np.abs(with_dob.freqresp(w_rad_s)) / np.abs(pd_only.freqresp(w_rad_s))
