"""Our SISO LTI object: a state-space realization with provenance.

State space is the primary form because at T = 1 ms the polynomial form is
ill-conditioned (coefficients near 1e-6, poles near z = 1).  Zeros come from
the Rosenbrock pencil, poles from the eigenvalues of A; neither goes through
polynomial roots.  Conversions to and from python-control and scipy.signal
are provided, and :func:`as_lti` accepts any of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np
import scipy.linalg as sla
import scipy.signal as sig
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter, InvalidType

__all__ = ["Lti", "as_lti", "from_zpk", "series", "feedback_unity", "check_same_domain"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


def _as_2d(name: str, value: Any, shape: tuple[int | None, int | None]) -> FloatArray:
    # Fast path for float64 arrays (every interconnection passes them): the same
    # object np.asarray would return, without its dispatch (issue 7, sweep throughput).
    arr = value if type(value) is np.ndarray and value.dtype == np.float64 else np.asarray(value, dtype=np.float64)
    if arr.ndim < 2:
        arr = np.atleast_2d(arr)
    if arr.size == 0:
        arr = np.zeros((shape[0] or 0, shape[1] or 0))
    for axis, want in enumerate(shape):
        if want is not None and arr.shape[axis] != want:
            raise InvalidParameter(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidParameter(f"{name}: expected finite entries, got a non-finite entry")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Lti:
    """A SISO linear time-invariant system ``x' = A x + B u, y = C x + D u``.

    Parameters
    ----------
    a, b, c, d : array_like
        State-space matrices of shapes (n, n), (n, 1), (1, n), (1, 1).
    dt_s : float or None
        Sampling period in seconds; ``None`` for a continuous-time system.
    label : str
        A short human-readable name (e.g. ``"G_bar"``).
    method : str
        How the system was made (``"continuous"``, ``"impulse"``, ``"zoh"``,
        ``"tustin"``, ``"interconnection"``, ...): a discretized model
        remembers its origin so reports can say so.
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray
    dt_s: float | None = None
    label: str = ""
    method: str = "given"
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = _as_2d("a", self.a, (None, None))
        n = a.shape[0]
        if a.shape != (n, n):
            raise InvalidParameter(f"a: expected a square matrix, got shape {a.shape}")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", _as_2d("b", np.reshape(self.b, (n, -1)) if n else np.zeros((0, 1)), (n, 1)))
        object.__setattr__(self, "c", _as_2d("c", np.reshape(self.c, (-1, n)) if n else np.zeros((1, 0)), (1, n)))
        object.__setattr__(self, "d", _as_2d("d", self.d, (1, 1)))
        if self.dt_s is not None:
            dt = float(self.dt_s)
            if not (np.isfinite(dt) and dt > 0):
                raise InvalidParameter(f"dt_s: expected None or a finite number > 0, got {self.dt_s!r}")
            object.__setattr__(self, "dt_s", dt)

    # ------------------------------------------------------------------ basic
    @property
    def order(self) -> int:
        """Number of states."""
        return int(self.a.shape[0])

    @property
    def is_discrete(self) -> bool:
        """True for a sampled (discrete-time) system."""
        return self.dt_s is not None

    def poles(self) -> ComplexArray:
        """Eigenvalues of A (rad/s for continuous, z-plane for discrete)."""
        if "poles" not in self._cache:
            self._cache["poles"] = np.sort_complex(sla.eigvals(self.a)) if self.order else np.zeros(0, complex)
        return self._cache["poles"]

    def zeros(self) -> ComplexArray:
        """Finite invariant zeros from the Rosenbrock pencil (no polynomial roots)."""
        if "zeros" not in self._cache:
            self._cache["zeros"] = _pencil_zeros(self.a, self.b, self.c, self.d)
        return self._cache["zeros"]

    def gain(self) -> float:
        """The zpk gain k in ``k * prod(s - z) / prod(s - p)``."""
        if "gain" not in self._cache:
            self._cache["gain"] = _zpk_gain(self)
        return self._cache["gain"]

    def zpk(self) -> tuple[ComplexArray, ComplexArray, float]:
        """Return (zeros, poles, gain)."""
        return self.zeros(), self.poles(), self.gain()

    def freqresp(self, w_rad_s: Any) -> ComplexArray:
        """Frequency response at angular frequencies ``w_rad_s`` (rad/s).

        For a discrete system the response is evaluated at
        ``z = exp(j w dt_s)``.  Computed as ``C (sI - A)^{-1} B + D`` by a
        linear solve per frequency, which stays accurate near z = 1.
        """
        w = np.atleast_1d(np.asarray(w_rad_s, dtype=np.float64))
        pts = np.exp(1j * w * self.dt_s) if self.is_discrete else 1j * w
        return self.evaluate(pts)

    def evaluate(self, points: Any) -> ComplexArray:
        """Evaluate the transfer function at complex ``points`` (s or z)."""
        pts = np.atleast_1d(np.asarray(points, dtype=np.complex128))
        n = self.order
        if n == 0:
            return np.full(pts.shape, self.d[0, 0], dtype=np.complex128)
        # Hessenberg form keeps the shifted systems well conditioned; the
        # solves for all points run as one batched LAPACK call.
        # Diagonal balancing first: realizations built by interconnection
        # (plant times its inverse) can have states scaled 1e8 apart.
        ab, (scale, _) = sla.matrix_balance(self.a, permute=False, separate=True)
        h, q = sla.hessenberg(ab, calc_q=True)
        bq = q.T @ (self.b[:, 0] / scale)
        cq = (self.c[0] * scale) @ q
        flat = pts.ravel()
        out = np.empty(flat.shape, dtype=np.complex128)
        eye = np.eye(n)
        for start in range(0, flat.size, 2048):
            chunk = flat[start:start + 2048]
            mats = chunk[:, None, None] * eye - h
            sol = np.linalg.solve(mats, np.broadcast_to(bq, (chunk.size, n))[..., None])[..., 0]
            out[start:start + chunk.size] = sol @ cq + self.d[0, 0]
        return out.reshape(pts.shape)

    # ------------------------------------------------------------ conversions
    def to_control(self) -> control.StateSpace:
        """The python-control system (a ``StateSpace``; dt = 0 for continuous).

        ``control.tf(sys.to_control())`` gives the transfer function,
        ``control.bode_plot(sys.to_control())`` its Bode plot; python-control
        accepts only its own classes, so the conversion is explicit.

        Examples
        --------
        >>> import control
        >>> g = from_zpk([], [0.5], 0.5, dt_s=1e-3)
        >>> tf = control.tf(g.to_control())
        >>> float(tf.dt), round(float(abs(tf(1.0))), 12)
        (0.001, 1.0)
        >>> as_lti(tf).order
        1
        """
        return self.to_control_ss()

    @classmethod
    def from_control(cls, system: Any, *, label: str = "") -> "Lti":
        """An :class:`Lti` from a python-control or scipy.signal SISO system (:func:`as_lti`)."""
        return as_lti(system, label=label)

    def to_control_ss(self) -> control.StateSpace:
        """python-control ``StateSpace`` (dt = 0 for continuous)."""
        return control.ss(self.a, self.b, self.c, self.d, 0 if self.dt_s is None else self.dt_s)

    def to_control_tf(self) -> control.TransferFunction:
        """python-control ``TransferFunction`` (polynomial form: beware at small T)."""
        return control.ss2tf(self.to_control_ss())

    def to_scipy(self) -> sig.StateSpace:
        """scipy.signal ``StateSpace`` (an ``lti`` or ``dlti``)."""
        if self.dt_s is None:
            return sig.StateSpace(self.a, self.b, self.c, self.d)
        return sig.StateSpace(self.a, self.b, self.c, self.d, dt=self.dt_s)

    def with_label(self, label: str, *, method: str | None = None) -> "Lti":
        """Copy with another label (and optionally another method tag)."""
        return Lti(self.a, self.b, self.c, self.d, self.dt_s, label, method or self.method)

    def __repr__(self) -> str:  # pragma: no cover - cosmetic
        dom = "continuous" if self.dt_s is None else f"dt={self.dt_s:g}s"
        return f"Lti({self.label or '?'}, order={self.order}, {dom}, method={self.method})"


def _pencil_zeros(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> ComplexArray:
    n = a.shape[0]
    if n == 0:
        return np.zeros(0, complex)
    big_a = np.block([[a, b], [c, d]])
    big_e = np.zeros_like(big_a)
    big_e[:n, :n] = np.eye(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        vals = sla.eigvals(big_a, big_e)
    # Infinite eigenvalues of the pencil are the zeros at infinity; roundoff
    # can leave them huge but finite, so cut far beyond the system's scale.
    limit = 1e10 * (1.0 + np.linalg.norm(big_a))
    finite = vals[np.isfinite(vals) & (np.abs(vals) < limit)]
    return np.sort_complex(finite.astype(np.complex128))


def _zpk_gain(sys: Lti) -> float:
    """Gain k from the value at a point away from poles and zeros."""
    zeros, poles = sys.zeros(), sys.poles()
    scale = 1.0 + max([abs(x) for x in np.concatenate([zeros, poles])] + [0.0])
    point = complex(2.0 * scale + 0.37, 0.51 * scale)
    value = sys.evaluate([point])[0]
    ratio = np.prod(point - poles) / np.prod(point - zeros) if zeros.size else np.prod(point - poles)
    return float(np.real(value * ratio))


def from_zpk(zeros: Any, poles: Any, gain: float, *, dt_s: float | None = None,
             label: str = "", method: str = "zpk") -> Lti:
    """Build an :class:`Lti` from zeros, poles and gain without polynomials.

    Roots are grouped into real first/second-order factors (complex roots
    must come in conjugate pairs), each section (at most two poles and
    two zeros) is realized in state space and the sections are joined by
    :func:`series`: no polynomial of degree > 2 is ever formed.
    """
    z = np.atleast_1d(np.asarray(zeros, dtype=np.complex128))
    p = np.atleast_1d(np.asarray(poles, dtype=np.complex128))
    if z.size > p.size:
        raise InvalidParameter(f"zeros: expected at most {p.size} zeros (a proper system), got {z.size}")
    if p.size == 0:
        return Lti(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[gain]], dt_s, label, method)
    pq, pl = _real_factors("poles", p)
    zq, zl = _real_factors("zeros", z)
    # Pair quadratic zero factors with quadratic pole factors (always
    # possible: deg zeros <= deg poles forces len(zq) <= len(pq)).
    sections = [[den, zq[i] if i < len(zq) else None] for i, den in enumerate(pq)]
    sections += [[den, None] for den in pl]
    for zf in zl:
        free = next(sec for sec in sections if sec[1] is None)
        free[1] = zf
    out: Lti | None = None
    for i, (den, num) in enumerate(sections):
        num = np.array([1.0]) if num is None else num
        num = num * (gain if i == 0 else 1.0)
        a_, b_, c_, d_ = sig.tf2ss(num, den)
        sec = Lti(a_, b_, c_, d_, dt_s, "", "zpk")
        out = sec if out is None else series(out, sec)
    assert out is not None
    return out.with_label(label, method=method)


def _real_factors(name: str, roots: ComplexArray) -> tuple[list[FloatArray], list[FloatArray]]:
    """Split roots into real quadratic and (at most one) linear factors."""
    tol = 1e-12
    cplx = [r for r in roots if abs(r.imag) > tol * max(1.0, abs(r))]
    reals = sorted(float(r.real) for r in roots if abs(r.imag) <= tol * max(1.0, abs(r)))
    upper = sorted((r for r in cplx if r.imag > 0), key=lambda r: (r.real, r.imag))
    lower = sorted((r.conjugate() for r in cplx if r.imag < 0), key=lambda r: (r.real, r.imag))
    if len(upper) != len(lower) or not np.allclose(upper, lower, rtol=1e-9, atol=1e-12):
        raise InvalidParameter(f"{name}: expected complex roots in conjugate pairs, got {roots}")
    quads = [np.array([1.0, -2.0 * r.real, abs(r) ** 2]) for r in upper]
    while len(reals) >= 2:
        r1, r2 = reals.pop(), reals.pop()
        quads.append(np.array([1.0, -(r1 + r2), r1 * r2]))
    return quads, [np.array([1.0, -r]) for r in reals]


def check_same_domain(g1: Lti, g2: Lti) -> None:
    """Refuse two systems of different time domains (periods equal to a relative 1e-12)."""
    # |dt1 - dt2| <= 1e-12 |dt2|: np.isclose(rtol=1e-12, atol=0) on two finite floats, without its array overhead.
    if (g1.dt_s is None) != (g2.dt_s is None) or (
            g1.dt_s is not None and not abs(g1.dt_s - g2.dt_s) <= 1e-12 * abs(g2.dt_s)):
        raise InvalidParameter(f"systems: expected the same time domain, got dt_s={g1.dt_s} and dt_s={g2.dt_s}")


def series(g1: Lti, g2: Lti) -> Lti:
    """``g2 * g1``: the output of ``g1`` drives ``g2`` (state space)."""
    check_same_domain(g1, g2)
    n1, n2 = g1.order, g2.order
    # Block matrices filled in place: the entries np.block would copy, at a fraction of its cost.
    a = np.zeros((n1 + n2, n1 + n2))
    a[:n1, :n1] = g1.a
    a[n1:, :n1] = g2.b @ g1.c
    a[n1:, n1:] = g2.a
    b = np.empty((n1 + n2, 1))
    b[:n1] = g1.b
    b[n1:] = g2.b @ g1.d
    c = np.empty((1, n1 + n2))
    c[:, :n1] = g2.d @ g1.c
    c[:, n1:] = g2.c
    d = g2.d @ g1.d
    return Lti(a, b, c, d, g1.dt_s, "", "interconnection")


def feedback_unity(g: Lti) -> Lti:
    """``g / (1 + g)``: unity negative feedback around ``g``."""
    den = 1.0 + g.d[0, 0]
    if abs(den) < 1e-14:
        raise InvalidParameter("g: expected 1 + D != 0 for a well-posed loop, got D = -1")
    k = 1.0 / den
    a = g.a - k * g.b @ g.c
    return Lti(a, k * g.b, k * g.c, k * g.d, g.dt_s, "", "interconnection")


def as_lti(system: Any, *, label: str = "") -> Lti:
    """Convert python-control, scipy.signal or ``Lti`` objects to :class:`Lti`.

    Accepts ``Lti``, ``control.StateSpace``, ``control.TransferFunction``,
    ``scipy.signal.lti``/``dlti`` (any representation), and ``(num, den)``
    or ``(num, den, dt)`` tuples.  Only SISO systems are accepted.
    """
    if isinstance(system, Lti):
        return system if not label else system.with_label(label)
    if isinstance(system, (control.StateSpace, control.TransferFunction)):
        ss = control.ss(system) if isinstance(system, control.TransferFunction) else system
        if ss.ninputs != 1 or ss.noutputs != 1:
            raise InvalidParameter(f"system: expected a SISO system, got {ss.ninputs} inputs and {ss.noutputs} outputs")
        dt = None if (ss.dt in (0, None)) else (None if ss.dt is True else float(ss.dt))
        if ss.dt is True:
            raise InvalidParameter("system: expected a numeric sampling period, got dt=True")
        return Lti(ss.A, ss.B, ss.C, ss.D, dt, label, "python-control")
    if isinstance(system, (sig.lti, sig.dlti)):
        ss = system.to_ss()
        if np.shape(ss.B)[1:] not in ((1,), ()) or np.shape(ss.C)[0] not in (1,):
            raise InvalidParameter("system: expected a SISO scipy system")
        dt = None if isinstance(system, sig.lti) else float(system.dt)
        return Lti(ss.A, ss.B, ss.C, ss.D, dt, label, "scipy")
    if isinstance(system, tuple) and len(system) in (2, 3):
        dt = float(system[2]) if len(system) == 3 else None
        a, b, c, d = sig.tf2ss(*system[:2])
        return Lti(a, b, c, d, dt, label, "tf")
    raise InvalidType(f"system: expected Lti, control.StateSpace/TransferFunction, scipy lti/dlti or (num, den[, dt]), "
                      f"got {type(system).__name__}")
