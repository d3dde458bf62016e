"""The region map's crossings cannot be lost inside a grid cell; the map is vectorised.

References are independent of ilc_analysis.verdicts.region_forms: scipy.signal.cont2discrete
(impulse with the paper's convention h[k] = T g(kT), ZOH, bilinear) + numpy.roots
on the transfer-function numerator, and sympy for the derivative formulas.
"""

import math

import numpy as np
import pytest
import scipy.signal as sig
import sympy as sp
from hypothesis import example, given, strategies as st
from mpmath import iv

from ilc_analysis.norms.roots import ScalarFunction, isolate_roots, refine_root
from ilc_analysis.verdicts.min_phase_region import minimum_phase_region
from ilc_analysis.verdicts.region_forms import crossing_functions, margin_grid

SCIPY_METHOD = {"impulse": "impulse", "zoh": "zoh", "tustin": "bilinear"}


def reference_tf(system, method, zeta, x):
    """Numerator and monic denominator of the discretized loop at T = 1 (scipy route)."""
    kp, kd = x * x, 2.0 * zeta * x
    a = np.array([[0.0, 1.0], [-kp, -kd]])
    c = np.array([[1.0, 0.0]]) if system == "G" else np.array([[kp, kd]])
    ad, bd, cd, dd, _ = sig.cont2discrete((a, np.array([[0.0], [1.0]]), c, np.zeros((1, 1))), 1.0,
                                          method=SCIPY_METHOD[method])
    num, den = sig.ss2tf(ad, bd, cd, dd)
    return num[0] / den[0], den / den[0]


def reference_margin(system, method, zeta, x):
    num, _ = reference_tf(system, method, zeta, x)
    roots = cluster(np.roots(num))
    return float(np.max(np.abs(roots)) - 1.0) if roots.size else -1.0


def cluster(roots, radius=1e-6):
    """Replace roots closer than ``radius`` by their mean: a double root splits
    by ~sqrt(eps) in numpy.roots, while the mean of the pair is accurate to ~eps."""
    out, rest = [], list(roots)
    while rest:
        r = rest.pop(0)
        group = [r] + [q for q in rest if abs(q - r) < radius]
        rest = [q for q in rest if abs(q - r) >= radius]
        out.append(np.mean(group))
    return np.array(out)


# ------------------------------------------------- two crossings in one cell

def dense_sign_changes(zeta, lo, hi, n):
    """Crossings of |zero| = 1 of impulse-invariant Gr on a dense grid (scipy route)."""
    x = np.geomspace(lo, hi, n)
    m = np.array([reference_margin("Gr", "impulse", zeta, xi) for xi in x])
    idx = np.nonzero(np.sign(m[:-1]) != np.sign(m[1:]))[0]
    return [(x[i], x[i + 1], "exits" if m[i] < 0 else "enters") for i in idx]


def test_two_crossings_inside_one_coarse_cell_are_found():
    # 5 points on [1e-3, 10]: the last cell is [1, 10], and the margin is
    # positive at both of its ends, so a grid-sign-change search sees nothing.
    m = minimum_phase_region("Gr", "impulse", zeta_range=(0.05, 0.05), n_zeta=1, n_wn_t=5)
    assert m.margin[0, -2] > 0 and m.margin[0, -1] > 0
    assert m.certified
    found = [b for b in m.boundary if 9.0 <= b.wn_T <= 10.0]
    dense = dense_sign_changes(0.05, 9.0, 10.0, 2001)
    assert len(dense) == 2 and len(found) == 2
    for b, (lo, hi, direction) in zip(found, dense):
        # the dense reference localises each crossing to one of its cells
        assert lo <= b.wn_T <= hi and b.direction == direction
    assert [b.direction for b in found] == ["enters", "exits"]


@pytest.mark.parametrize("zeta", [0.05, 0.07, 0.12, 0.4, 1.0, 3.0])
def test_row_crossings_match_a_dense_reference(zeta):
    m = minimum_phase_region("Gr", "impulse", zeta_range=(zeta, zeta), n_zeta=1, n_wn_t=3)
    dense = dense_sign_changes(zeta, 1e-3, 10.0, 1200)
    assert m.certified and len(m.boundary) == len(dense)
    for b, (lo, hi, direction) in zip(m.boundary, dense):
        assert lo <= b.wn_T <= hi and b.direction == direction


def test_refined_crossings_are_on_the_circle_by_scipy():
    m = minimum_phase_region("Gr", "impulse", zeta_range=(0.05, 0.2), n_zeta=4, n_wn_t=5)
    for b in m.boundary:
        # brentq xtol 1e-10 on log(wnT) times |d|z0|/d log wnT| (< 1e2 here),
        # plus cont2discrete + roots roundoff (~1e-13): 1e-7 is generous.
        assert abs(reference_margin("Gr", "impulse", b.zeta, b.wn_T)) < 1e-7


@pytest.mark.parametrize("system", ["G", "Gr"])
@pytest.mark.parametrize("method", ["impulse", "zoh", "tustin"])
def test_default_maps_are_certified(system, method):
    m = minimum_phase_region(system, method)
    assert m.certified and m.to_dict()["certified"] is True and m.to_dict()["unresolved"] == []


# ------------------------------------------------------- vectorised map

@pytest.mark.parametrize("system", ["G", "Gr"])
@pytest.mark.parametrize("method", ["impulse", "zoh", "tustin"])
def test_vectorised_map_equals_per_point_reference(system, method):
    rng = np.random.default_rng(11)
    zeta = np.exp(rng.uniform(np.log(0.05), np.log(10.0), 6))
    x = np.exp(rng.uniform(np.log(1e-3), np.log(10.0), 7))
    grid = margin_grid(system, method, zeta, x)
    ref = np.array([[reference_margin(system, method, z, xi) for xi in x] for z in zeta])
    # ZOH coefficients cancel to ~eps/x^2 (2e-10 at x = 1e-3) in either route;
    # elsewhere both routes agree to ~1e-12 (measured); 1e-8 covers the ZOH case.
    np.testing.assert_allclose(grid, ref, rtol=0, atol=1e-8)


# -------------------------------------------- the crossing functions themselves

@pytest.mark.parametrize("zeta", [0.05, 0.7, 1.0, 1.5, 10.0])
@pytest.mark.parametrize("x", [1e-2, 0.37, 2.5, 9.5])
def test_crossing_functions_are_the_numerator_at_plus_minus_one(zeta, x):
    """Each crossing function is N(+-1) (or the zero -+ 1) up to the documented positive factor."""
    for system, method in [("Gr", "impulse"), ("G", "zoh"), ("Gr", "zoh"), ("Gr", "tustin")]:
        num, den = reference_tf(system, method, zeta, x)
        fns = crossing_functions(system, method, zeta)
        if method in ("impulse", "tustin"):
            roots = np.roots(num)
            # the non-structural zero: not 0 (impulse), not -1 (Tustin)
            z = roots[np.argmax(np.abs(roots))] if method == "impulse" else roots[np.argmax(np.abs(roots + 1))]
            expected = [z.real - 1.0, z.real + 1.0]
        else:
            # N(1) = D(1) * DC gain (1/x^2 for G, 1 for Gr), N(-1) = -2 zeta e^{-zeta x} h * dc
            dc = 1.0 / x ** 2 if system == "G" else 1.0
            n1, nm1, d1 = np.polyval(num, 1.0), np.polyval(num, -1.0), np.polyval(den, 1.0)
            assert n1 == pytest.approx(d1 * dc, rel=1e-7)
            expected = [d1, -nm1 / (2 * zeta * math.exp(-zeta * x) * dc)]
        for fn, e in zip(fns, expected):
            # roundoff of cont2discrete + ss2tf at T = 1: relative 1e-7 with
            # an absolute floor for the cancelling small-x values
            assert fn.value(x) == pytest.approx(e, rel=1e-6, abs=1e-9)
            # the enclosure of the point holds the float value up to its roundoff
            enc = fn.enclose(iv.mpf(x))
            assert float(enc.a) - 1e-13 <= fn.value(x) <= float(enc.b) + 1e-13


def test_slope_formulas_by_sympy():
    x, z = sp.symbols("x zeta", positive=True)
    b = sp.sqrt(1 - z ** 2)
    z0 = sp.exp(-z * x) * (sp.cos(b * x) + (z - 1 / (2 * z)) * sp.sin(b * x) / b)
    claimed = -sp.exp(-z * x) * (sp.cos(b * x) / (2 * z) + sp.sin(b * x) / b / 2)
    assert sp.simplify(sp.diff(z0, x) - claimed) == 0
    h = sp.sinh(z * x) / z - sp.sin(b * x) / b
    assert sp.simplify(sp.diff(h, x) - (2 * sp.sinh(z * x / 2) ** 2 + 2 * sp.sin(b * x / 2) ** 2)) == 0


@pytest.mark.parametrize("system,method", [("Gr", "impulse"), ("G", "zoh")])
@pytest.mark.parametrize("zeta", [0.05, 1.0, 4.0])
def test_slope_enclosures_contain_finite_differences(system, method, zeta):
    for fn in crossing_functions(system, method, zeta):
        if fn.enclose_slope is None:
            continue
        for x in (3e-3, 0.5, 3.3, 9.7):
            h = 1e-3 * x
            f_plus, f_minus = fn.value(x + h), fn.value(x - h)
            # mean value theorem: the difference quotient is f'(xi) for some
            # xi in (x - h, x + h), so it lies in the slope enclosure over that
            # interval up to the roundoff of the two values, 4 eps max|f| / h.
            fd = (f_plus - f_minus) / (2 * h)
            slack = 4 * np.finfo(float).eps * max(abs(f_plus), abs(f_minus)) / h
            enc = fn.enclose_slope(iv.mpf([x - h, x + h]))
            assert float(enc.a) - slack <= fd <= float(enc.b) + slack


# ----------------------------------------------------- generic isolation

def quadratic(r1, r2):
    return ScalarFunction("(x-r1)(x-r2)", lambda x: (x - r1) * (x - r2),
                          lambda x: (x - r1) * (x - r2), lambda x: 2 * x - (r1 + r2))


@given(r1=st.floats(min_value=0.01, max_value=4.9), gap=st.floats(min_value=1e-9, max_value=1.0))  # r2 <= 9.8
@example(r1=2.0, gap=1e-9)
def test_isolation_finds_both_of_two_close_roots(r1, gap):
    r2 = r1 * (1.0 + gap)
    iso = isolate_roots(quadratic(r1, r2), 1e-3, 10.0)
    roots = [refine_root(quadratic(r1, r2), a, b, xtol=1e-14) for a, b, _ in iso.brackets]
    # every root is in a bracket or (fail closed) in an unresolved piece; no piece is empty
    in_unresolved = [r for r in (r1, r2) if any(a <= r <= b for a, b in iso.unresolved)]
    assert len(roots) + len(in_unresolved) == 2
    assert all(any(a <= r <= b for r in (r1, r2)) for a, b in iso.unresolved)
    for r in roots:
        assert min(abs(r - r1), abs(r - r2)) <= 1e-12 * r


def test_isolation_separates_roots_1e9_apart():
    r1, r2 = 2.0, 2.0 * (1 + 1e-9)
    iso = isolate_roots(quadratic(r1, r2), 1e-3, 10.0)
    roots = [refine_root(quadratic(r1, r2), a, b, xtol=1e-14) for a, b, _ in iso.brackets]
    assert not iso.unresolved and len(roots) == 2
    # brentq to xtol 1e-14 on log x: relative 1e-14
    assert roots[0] == pytest.approx(r1, rel=1e-13) and roots[1] == pytest.approx(r2, rel=1e-13)


def test_isolation_reports_a_tangency_instead_of_dropping_it():
    iso = isolate_roots(quadratic(2.0, 2.0), 1e-3, 10.0)
    assert not iso.brackets and iso.unresolved
    # the double root is inside a reported piece, and every reported piece is at the root
    assert any(a <= 2.0 <= b for a, b in iso.unresolved)
    assert all(abs(a / 2.0 - 1) < 1e-6 and abs(b / 2.0 - 1) < 1e-6 for a, b in iso.unresolved)


# ------------------------------------------------------------------- CLI

def test_cli_region_json_contract_small_grid_keeps_the_in_cell_crossings(tmp_path):
    import io
    import json

    from ctilc_runtime.cli import main

    out = io.StringIO()
    code = main(["region", "--json", "--n-zeta", "2", "--n-wnT", "3", "--out", str(tmp_path)], out=out)
    assert code == 0                           # a map, not a verdict
    d = json.loads(out.getvalue())
    for m in d["maps"]:
        assert set(m) >= {"system", "method", "verdict", "boundary", "certified", "unresolved"}
        assert m["certified"] is True and m["unresolved"] == []
    gr = next(m for m in d["maps"] if (m["system"], m["method"]) == ("Gr", "impulse"))
    # zeta = 0.05 row, 3 grid points (1e-3, 0.1, 10): the crossings in (9, 10) are still there
    near = [b for b in gr["boundary"] if b["zeta"] == 0.05 and 9.0 < b["wn_T"] < 10.0]
    assert [b["direction"] for b in near] == ["enters", "exits"]
    saved = json.loads((tmp_path / "region.json").read_text())
    assert len(saved["maps"][3]["margin"]) == 2 and len(saved["maps"][3]["margin"][0]) == 3
