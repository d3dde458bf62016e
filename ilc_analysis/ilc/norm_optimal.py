"""Norm-optimal ILC on the lifted nominal model, solved without dense N x N matrices.

Each trial minimises (textbook sign, e = r - y, e_{j+1} = e_j - G dv predicted
by the lifted nominal G of :class:`~ilc_analysis.ilc.laws.LiftedNominal`)

    J(dv) = w_e ||e_j - G dv||^2 + w_dv ||dv||^2 + w_v ||v_j + dv||^2,

whose minimiser solves the normal equations

    H dv = w_e G^T e_j - w_v v_j,     H = w_e G^T G + (w_dv + w_v) I,

and v_{j+1} = Q (v_j + dv).  In the toolkit's sign (e = y - r) the right-hand
side is -w_e G^T e_j - w_v v_j.  H is symmetric positive definite
(w_dv > 0), so the equations are solved by preconditioned conjugate
gradients whose mat-vecs are G and G^T through second-order sections
(O(N) each) and whose preconditioner is the circulant approximation
w_e |FFT(g)|^2 + w_dv + w_v of H (g = first column of G, FFT of length N).
Since G is a Toeplitz matrix with a decaying symbol, H minus its circulant
approximation is a low-rank plus small perturbation and PCG converges in a
few tens of iterations, independently of N; the relative residual
tolerance (1e-13) makes the solution exact to rounding against the dense
solve (tests).

References
----------
Amann, Owens and Rogers, IEE Proc. Control Theory Appl. 143 (1996);
Chan and Ng, SIAM Review 38 (1996) (circulant preconditioners).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import ConditionViolated, InvalidParameter
from ilc_analysis.arguments import deprecated_alias
from ilc_analysis.ilc.convergence import ilc_type_arg, law_dict
from ilc_analysis.ilc.filters import RobustFilter
from ilc_analysis.ilc.laws import LiftedNominal, _shifted, paraconjugate, symbol_magnitude
from ilc_analysis.systems.operators import Advanced, delay
from ilc_analysis.arguments import as_float, positive_float
from ilc_analysis.results import ShortRepr

__all__ = ["NormOptimalLaw", "norm_optimal_law", "PCG_RTOL", "PCG_MAXITER"]

#: Relative residual of the PCG solve (rounding of the O(N) mat-vecs is ~1e-15 relative).
PCG_RTOL = 1e-13
#: Iteration cap of the PCG solve (typical: 10-60 at T = 1 ms).
PCG_MAXITER = 1000


@dataclass(frozen=True, repr=False)
class NormOptimalLaw(ShortRepr):
    """Norm-optimal ILC (see the module docstring).

    Attributes
    ----------
    ilc_type : {"control", "command"} or None
        Which input the law learns (None: a plain SISO plant).
    q : RobustFilter
        Robust filter applied after the optimal update (Q = 1 is the classical law).
    nominal : LiftedNominal
    w_e, w_dv, w_v : float
        Weights of the predicted error, of the input change and of the input (w_e > 0, w_dv > 0, w_v >= 0).
    """

    ilc_type: str | None
    q: RobustFilter
    nominal: LiftedNominal
    w_e: float
    w_dv: float
    w_v: float
    name: str = "norm_optimal"
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "ilc_type", ilc_type_arg(self.ilc_type))

    kind = deprecated_alias("kind", "ilc_type")

    @property
    def advance(self) -> int:
        """Samples the error is recorded past the last input (relative degree of P_nom)."""
        return self.nominal.advance

    @property
    def has_state_weight(self) -> bool:
        """True when w_v > 0: the update has a term in v besides v itself."""
        return self.w_v > 0.0

    def _precond(self, n: int) -> NDArray[np.float64]:
        if n not in self._cache:
            unit = np.zeros(n)
            unit[0] = 1.0
            g = self.nominal.g(unit)
            self._cache[n] = self.w_e * np.abs(np.fft.rfft(g)) ** 2 + self.w_dv + self.w_v
        return self._cache[n]

    def hessian(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """H x = w_e G^T G x + (w_dv + w_v) x along the last axis."""
        return self.w_e * self.nominal.gt(self.nominal.g(x)) + (self.w_dv + self.w_v) * x

    def solve(self, b: NDArray[np.float64]) -> NDArray[np.float64]:
        """H^{-1} b along the last axis by PCG (every row solved together)."""
        b = np.asarray(b, float)
        n = b.shape[-1]
        lam = self._precond(n)
        pre = lambda r: np.fft.irfft(np.fft.rfft(r, axis=-1) / lam, n=n, axis=-1)  # noqa: E731
        x = np.zeros_like(b)
        r = b.copy()
        bnorm = np.linalg.norm(b, axis=-1, keepdims=True)
        if not np.any(bnorm > 0):
            return x
        z = pre(r)
        p = z.copy()
        rz = np.sum(r * z, axis=-1, keepdims=True)
        for _ in range(PCG_MAXITER):
            hp = self.hessian(p)
            php = np.sum(p * hp, axis=-1, keepdims=True)
            alpha = np.divide(rz, php, out=np.zeros_like(rz), where=php > 0)
            x += alpha * p
            r -= alpha * hp
            if np.all(np.linalg.norm(r, axis=-1, keepdims=True) <= PCG_RTOL * bnorm):
                return x
            z = pre(r)
            rz_new = np.sum(r * z, axis=-1, keepdims=True)
            p = z + np.divide(rz_new, rz, out=np.zeros_like(rz), where=rz > 0) * p
            rz = rz_new
        res = float(np.max(np.linalg.norm(r, axis=-1, keepdims=True) / np.maximum(bnorm, 1e-300)))
        raise ConditionViolated(f"norm-optimal solve: expected a relative residual <= {PCG_RTOL:g} within "
                                f"{PCG_MAXITER} PCG iterations, got {res:.3g} (weights too ill-conditioned)")

    def learn(self, es: NDArray[np.float64]) -> NDArray[np.float64]:
        """The e -> v part before Q on the advanced error: -w_e H^{-1} G^T e."""
        return self.solve(-self.w_e * self.nominal.gt(es))

    def learn_transpose(self, w: NDArray[np.float64]) -> NDArray[np.float64]:
        """Transpose of :meth:`learn` (H is symmetric)."""
        return -self.w_e * self.nominal.g(self.solve(w))

    def update(self, v: NDArray[np.float64], e: NDArray[np.float64]) -> NDArray[np.float64]:
        """The next trial's input (``e`` of n or n + advance samples)."""
        return self.q.apply(self.update_before_q(v, e))

    def update_before_q(self, v: NDArray[np.float64], e: NDArray[np.float64]) -> NDArray[np.float64]:
        """The argument of Q in :meth:`update`: v + dv, dv the minimiser of J."""
        v = np.asarray(v, float)
        es = _shifted(e, self.advance, v.shape[-1])
        dv = self.solve(-self.w_e * self.nominal.gt(es) - self.w_v * v)
        return v + dv

    def update_transpose(self, w: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Adjoint of (v, e) -> update(v, e), e of n + advance samples."""
        qt = self.q.apply_transpose(np.asarray(w, float))
        s = self.solve(qt)
        de = -self.w_e * self.nominal.g(s)
        return qt - self.w_v * s, np.concatenate([np.zeros(de.shape[:-1] + (self.advance,)), de], axis=-1)

    def error_symbol(self, plant: Any) -> Any:
        """A causal system with |Q (1 - (w_v + w_e P_nom(1/z) P(z)) / (w_e |P_nom|^2 + w_dv + w_v))|
        on the unit circle (the infinite-trial symbol of the input recursion)."""
        pn = Advanced.of(self.nominal.system)
        pt = paraconjugate(self.nominal.system)
        one = Advanced.of(delay(0, self.q.dt_s))
        c = self.w_dv + self.w_v
        den = one.scaled(c).plus(pn.then(pt).scaled(self.w_e))                  # w_e |Pn|^2 + c
        num = one.scaled(self.w_dv).plus(pn.then(pt).scaled(self.w_e)).minus(Advanced.of(plant).then(pt).scaled(self.w_e))
        return symbol_magnitude(num, den, self.q)

    def frequency_terms(self, w_rad_s: NDArray[np.float64]) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """(s, b) of the infinite-trial symbol E = Q (s + b P), D = w_e |P_nom|^2 + w_dv + w_v:
        s = 1 - w_v / D, b = -w_e conj(P_nom) / D (toolkit sign)."""
        pn = np.asarray(self.nominal.system.freqresp(w_rad_s), complex)
        d = self.w_e * np.abs(pn) ** 2 + self.w_dv + self.w_v
        return 1.0 - self.w_v / d, -self.w_e * np.conj(pn) / d

    def to_dict(self) -> dict[str, Any]:
        """The law and its robust filter, JSON-ready."""
        return law_dict(self.name, {"w_e": self.w_e, "w_dv": self.w_dv, "w_v": self.w_v}, self.q, self.advance,
                        self.ilc_type)


def norm_optimal_law(plant_nominal: Any, q: RobustFilter, *, w_e: float = 1.0, w_dv: float = 1e-3,
                     w_v: float = 0.0, ilc_type: str | None = None, kind: str | None = None) -> NormOptimalLaw:
    """Norm-optimal ILC with weights (w_e > 0, w_dv > 0, w_v >= 0) on the lifted nominal plant.

    Parameters
    ----------
    plant_nominal : Lti or convertible
        Discrete nominal plant of the lifted model.
    q : RobustFilter
        Robust filter applied after the optimal update.
    w_e, w_dv, w_v : float, keyword-only
        Weights of the predicted error (> 0), of the input change (> 0) and of the input (>= 0).
    ilc_type : {"control", "command"} or None, keyword-only
        Which input the law learns (u_ILC or r); None for a plain SISO plant.
    kind : str, keyword-only
        Deprecated name of ``ilc_type`` (``"siso"`` meant None).

    Returns
    -------
    NormOptimalLaw
    """
    we, wdv = positive_float("w_e", w_e), positive_float("w_dv", w_dv)
    wv = as_float("w_v", w_v)
    if wv < 0:
        raise InvalidParameter(f"w_v: expected a weight >= 0, got {wv:g}")
    return NormOptimalLaw(ilc_type_arg(ilc_type, kind), q, LiftedNominal.of(plant_nominal), we, wdv, wv)
