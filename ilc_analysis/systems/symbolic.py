"""Symbolic impulse invariance from first principles (sympy).

Nothing here types in the Appendix's result.  The chain is

1. partial fractions of G(s) at each pole p of multiplicity m, by the
   residue formula  c_{p,k} = 1/(m-k)! d^{m-k}/ds^{m-k} [(s-p)^m G(s)]|_{s=p};
2. inverse Laplace of c/(s-p)^k:  c t^{k-1}/(k-1)! e^{pt};
3. sampling with the paper's convention h[n] = T g(nT), n >= 0;
4. the z-transform of n^j a^n from the geometric series
   sum_n a^n z^{-n} = z/(z-a) (summed by sympy) and the rule
   Z{n x[n]} = -z dX/dz, applied j times.

The result is a rational function of z, put over a common denominator.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = [
    "PartialFraction", "partial_fractions", "geometric_z_transform", "z_transform_power_exp",
    "impulse_invariant_symbolic", "relative_degree", "finite_zeros", "numer_denom",
]


@dataclass(frozen=True)
class PartialFraction:
    """One term c / (s - pole)^power of a partial-fraction expansion."""

    pole: sp.Expr
    power: int
    coefficient: sp.Expr


def partial_fractions(expr: sp.Expr, s: sp.Symbol) -> list[PartialFraction]:
    """Partial fractions of a strictly proper rational ``expr`` in ``s``.

    Poles and multiplicities come from ``sympy.roots`` of the denominator;
    coefficients from the residue formula (module docstring, step 1).
    """
    num, den = sp.fraction(sp.together(expr))
    den_poly = sp.Poly(den, s)
    if sp.Poly(num, s).degree() >= den_poly.degree():
        raise ValueError(f"expr: expected a strictly proper rational function of {s}, got {expr}")
    lead = den_poly.LC()
    pole_mult = sp.roots(den_poly)
    if sum(pole_mult.values()) != den_poly.degree():
        raise ValueError(f"expr: could not find all poles of {den} in closed form")
    terms: list[PartialFraction] = []
    for pole, mult in pole_mult.items():
        core = sp.cancel(num / lead * (s - pole) ** mult / sp.Mul(*[
            (s - q) ** mq for q, mq in pole_mult.items()]))
        # core = (s - pole)^mult * G(s), a function regular at s = pole.
        for k in range(mult, 0, -1):
            order = mult - k
            coeff = sp.diff(core, s, order).subs(s, pole) / sp.factorial(order)
            terms.append(PartialFraction(sp.simplify(pole), k, sp.simplify(coeff)))
    return terms


def geometric_z_transform(a: sp.Expr, z: sp.Symbol) -> sp.Expr:
    """sum_{n>=0} a^n z^{-n}, summed by sympy (the |a/z| < 1 branch)."""
    n = sp.Symbol("n", integer=True, nonnegative=True)
    alpha = sp.Dummy("alpha")
    total = sp.summation((alpha / z) ** n, (n, 0, sp.oo))
    if isinstance(total, sp.Piecewise):
        total = total.args[0][0]
    if total.has(sp.Sum):
        raise ValueError(f"geometric series did not sum in closed form: {total}")
    return sp.simplify(total.subs(alpha, a))


def z_transform_power_exp(j: int, a: sp.Expr, z: sp.Symbol) -> sp.Expr:
    """Z{n^j a^n} obtained by applying -z d/dz j times to Z{a^n}."""
    expr = geometric_z_transform(a, z)
    for _ in range(j):
        expr = sp.together(-z * sp.diff(expr, z))
    return sp.factor(expr)


def impulse_invariant_symbolic(expr: sp.Expr, s: sp.Symbol, z: sp.Symbol, T: sp.Symbol) -> sp.Expr:
    """Impulse-invariant image of ``expr`` with h[n] = T g(nT), n >= 0.

    Each term c/(s-p)^k gives g(t) = c t^{k-1} e^{pt}/(k-1)!, so
    h[n] = T c (nT)^{k-1} e^{pnT}/(k-1)! and
    H(z) = T c T^{k-1}/(k-1)! Z{n^{k-1} (e^{pT})^n}.
    """
    total = sp.Integer(0)
    for term in partial_fractions(expr, s):
        k = term.power
        a = sp.exp(term.pole * T)
        total += T * term.coefficient * T ** (k - 1) / sp.factorial(k - 1) * z_transform_power_exp(k - 1, a, z)
    return sp.factor(sp.together(total), z)


def numer_denom(expr: sp.Expr, z: sp.Symbol) -> tuple[sp.Poly, sp.Poly]:
    """Numerator and denominator of ``expr`` as polynomials in ``z``."""
    num, den = sp.fraction(sp.cancel(sp.together(expr), z))
    return sp.Poly(sp.expand(num), z), sp.Poly(sp.expand(den), z)


def relative_degree(expr: sp.Expr, z: sp.Symbol) -> int:
    """deg(denominator) - deg(numerator) after cancellation."""
    num, den = numer_denom(expr, z)
    return int(den.degree() - num.degree())


def finite_zeros(expr: sp.Expr, z: sp.Symbol) -> dict[sp.Expr, int]:
    """Finite zeros (with multiplicity) of a rational function of ``z``."""
    num, _ = numer_denom(expr, z)
    zeros = sp.roots(num, z)
    if sum(zeros.values()) != num.degree():
        raise ValueError(f"expr: could not find all zeros of {num.as_expr()} in closed form")
    return {sp.simplify(k): v for k, v in zeros.items()}
