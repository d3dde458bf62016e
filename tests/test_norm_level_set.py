"""Issue 26: the warm-started level-set certificate against an independent verifier.

The verifier is written here and shares nothing with :mod:`ilc_analysis.norms`: the test systems are
built as sums of first-order modes, realized block-diagonally with normal 2 x 2 blocks, and the verifier
takes the realization's float entries back to exact modes (poles alpha +- j beta and residues, in mpmath at
40 digits) and bounds max |G(e^{j theta})| over [0, pi] by branch and bound: on a cell of half-width h
around theta_m, f = |G|^2 satisfies

    f(theta) <= f(theta_m) + |f'(theta_m)| h + (L1^2 + L0 L2) h^2,

with |G| <= L0 = |d| + sum |r_i| / delta_i, |G'| <= L1 = sum |r_i| / delta_i^2 and
|G''| <= L2 = sum |r_i| (1 / delta_i^2 + 2 / delta_i^3) on the cell (delta_i: the exact distance of pole
i to the cell's arc; G' = dG/dtheta = sum -j z r_i / (z - p_i)^2, |f''| <= 2 (L1^2 + L0 L2)).  Cells are
split until the largest bound is within 1e-11 (relative) of the largest value evaluated, so the true
norm lies in [v_lower, v_upper] to 40-digit arithmetic.

The systems have sharp, narrow peaks (half-widths 1e-4 .. 1e-5 rad/sample) that a coarse grid misses;
with AB13DD failing or claiming a lesser local peak, only the level tests can find them.  Mutations these
tests kill (run with tools/mutation.py, entries M17-M19): the level test skipped (no boundary eigenvalue
kept), the pencil's frequencies mis-scaled by T^2, and the roundoff bound not added to the verified level.
"""

from __future__ import annotations

import heapq
from functools import lru_cache

import control
import mpmath as mp
import numpy as np
import pytest

from ilc_analysis.norms.certified import LEVEL_STEP, TARGET_GAP, linf_norm
from ilc_analysis.systems.lti import Lti

DPS = 40
#: Verifier's own precision: the bracket [v_lower, v_upper] is at most this wide (relative).
V_REL = 1e-11


def _realize(modes: list[tuple[complex, complex]], d: float, dt_s: float) -> Lti:
    """Block-diagonal normal realization of d + sum r/(z - p) (+ conjugates for complex p): a complex
    pole alpha + j beta becomes [[alpha, beta], [-beta, alpha]] with b = [1, 0], c = [2 Re r, 2 Im r]."""
    n = sum(2 if p.imag else 1 for p, _ in modes)
    a, b, c = np.zeros((n, n)), np.zeros((n, 1)), np.zeros((1, n))
    i = 0
    for p, r in modes:
        if p.imag:
            a[i:i + 2, i:i + 2] = [[p.real, p.imag], [-p.imag, p.real]]
            b[i, 0], c[0, i:i + 2] = 1.0, [2 * r.real, 2 * r.imag]
            i += 2
        else:
            a[i, i], b[i, 0], c[0, i] = p.real, 1.0, r.real
            i += 1
    return Lti(a, b, c, np.array([[d]]), dt_s)


def _exact_modes(sys: Lti) -> list[tuple[mp.mpc, mp.mpc]]:
    """(residue, pole) of the realization's float entries, exactly (the blocks are normal: eigenvectors
    [1, +-j] / sqrt 2, residue (c1 + j c2)(b1 - j b2) / 2 for the pole alpha + j beta)."""
    a, b, c = sys.a, sys.b[:, 0], sys.c[0]
    out, i = [], 0
    while i < a.shape[0]:
        if i + 1 < a.shape[0] and a[i, i + 1] != 0.0:
            al, be = mp.mpf(a[i, i]), mp.mpf(a[i, i + 1])
            r = (mp.mpf(c[i]) + 1j * mp.mpf(c[i + 1])) * (mp.mpf(b[i]) - 1j * mp.mpf(b[i + 1])) / 2
            out += [(r, mp.mpc(al, be)), (mp.conj(r), mp.mpc(al, -be))]
            i += 2
        else:
            out.append((mp.mpf(c[i]) * mp.mpf(b[i]), mp.mpc(a[i, i], 0)))
            i += 1
    return out


def _arc_distance(p: mp.mpc, lo: mp.mpf, hi: mp.mpf) -> mp.mpf:
    """min |e^{j theta} - p| over theta in [lo, hi] (|e^{j theta} - p| grows with |theta - arg p| on [0, pi])."""
    phi = mp.arg(p)
    if lo <= phi <= hi:
        return 1 - abs(p)
    return min(abs(mp.expj(lo) - p), abs(mp.expj(hi) - p))


@lru_cache(maxsize=None)
def _verified_peak(key: str) -> tuple[float, float]:
    """(v_lower, v_upper) of max |G| on the unit circle for SYSTEMS[key], by branch and bound in mpmath."""
    sys = SYSTEMS[key]
    mp.mp.dps = DPS
    modes, d = _exact_modes(sys), mp.mpf(sys.d[0, 0])

    def value_and_slope(t):
        z, g, g1 = mp.expj(t), d, mp.mpc(0)
        for r, p in modes:
            q = 1 / (z - p)
            g, g1 = g + r * q, g1 - 1j * z * r * q * q
        return g, g1

    def cell(lo, hi):
        m, h = (lo + hi) / 2, (hi - lo) / 2
        g, g1 = value_and_slope(m)
        l0, l1, l2 = abs(d), mp.mpf(0), mp.mpf(0)
        for r, p in modes:
            dist = _arc_distance(p, lo, hi)
            l0, l1, l2 = l0 + abs(r) / dist, l1 + abs(r) / dist ** 2, l2 + abs(r) * (1 / dist ** 2 + 2 / dist ** 3)
        f_bound = abs(g) ** 2 + abs(2 * mp.re(mp.conj(g) * g1)) * h + (l1 ** 2 + l0 * l2) * h ** 2
        return abs(g), mp.sqrt(f_bound)

    edges = [mp.pi * k / 256 for k in range(257)]
    heap, best = [], max(abs(value_and_slope(t)[0]) for t in (mp.mpf(0), mp.pi))
    for lo, hi in zip(edges[:-1], edges[1:]):
        val, bound = cell(lo, hi)
        best = max(best, val)
        heapq.heappush(heap, (-bound, lo, hi))
    for _ in range(200_000):
        if -heap[0][0] <= best * (1 + V_REL):
            return float(best), float(-heap[0][0])
        _, lo, hi = heapq.heappop(heap)
        for a, b in ((lo, (lo + hi) / 2), ((lo + hi) / 2, hi)):
            val, bound = cell(a, b)
            best = max(best, val)
            heapq.heappush(heap, (-bound, a, b))
    raise AssertionError("verifier did not converge")


def _res(p: complex, peak: float) -> complex:
    """Residue giving a resonance at pole p a peak of about ``peak``: |r| / (1 - |p|)."""
    return complex(peak * (1 - abs(p)))


SHARP = 1 - 1e-4
SYSTEMS = {
    # sharp global peak (half-width 1e-4 rad/sample) at theta = 0.9 above a broad local one at 0.2
    "sharp_mid": _realize([(SHARP * np.exp(0.9j), _res(SHARP * np.exp(0.9j), 1.0)),
                           (0.95 * np.exp(0.2j), _res(0.95 * np.exp(0.2j), 0.5)), (0.5 + 0j, 0.2 + 0j)], 0.1, 1e-3),
    # sharper still (1e-5), near Nyquist, at another sampling period (T^2 != T again)
    "sharp_near_nyquist": _realize([((1 - 1e-5) * np.exp(3.0j), _res((1 - 1e-5) * np.exp(3.0j), 2.0)),
                                    (0.9 * np.exp(1.0j), _res(0.9 * np.exp(1.0j), 1.2))], 0.0, 1e-2),
    # the held-out sharp resonance of tests/test_norm_cross_check.py, r = 1 - 1e-5 at 0.3 pi, alone
    "cross_check_resonance": _realize([((1 - 1e-5) * np.exp(0.3j * np.pi),
                                        (1e-5) ** 2 / (2j * (1 - 1e-5) * np.sin(0.3 * np.pi)))], 0.0, 1e-3),
    # two sharp peaks of nearly equal height (1e-6 apart relative): the level test must tell them apart
    "twin_peaks": _realize([(SHARP * np.exp(0.5j), _res(SHARP * np.exp(0.5j), 1.0)),
                            (SHARP * np.exp(1.5j), _res(SHARP * np.exp(1.5j), 1.0 + 1e-6))], 0.0, 1e-3),
}


def _failing_ab13dd(*args, **kwargs):
    raise RuntimeError("AB13DD did not converge")        # the certificate reports NaN and goes on


def _decoy_ab13dd(real):
    """AB13DD claiming the value and frequency of the largest *coarse-grid* point: a lesser local peak."""
    def decoy(sys, tol=1e-10):
        dt = sys.dt
        w = np.linspace(0.0, np.pi / dt, 64)
        mag = np.abs(sys(np.exp(1j * w * dt)))
        return float(mag.max()), float(w[int(np.argmax(mag))])
    return decoy


@pytest.mark.parametrize("key", list(SYSTEMS))
def test_verifier_brackets_a_closed_form(key):
    """The verifier itself: its bracket is V_REL narrow and contains the system's value at the pole angle
    of its sharpest mode (a lower bound of the peak, evaluated exactly)."""
    lo, hi = _verified_peak(key)
    assert lo <= hi <= lo * (1 + V_REL)
    sys = SYSTEMS[key]
    poles = np.linalg.eigvals(sys.a)
    theta = float(np.abs(np.angle(poles[np.argmax(np.abs(poles))])))
    mp.mp.dps = DPS
    at_pole = abs(sum(r / (mp.expj(theta) - p) for r, p in _exact_modes(sys)) + mp.mpf(sys.d[0, 0]))
    assert float(at_pole) <= hi


@pytest.mark.parametrize("scenario", ["ab13dd", "ab13dd_fails", "ab13dd_decoy"])
@pytest.mark.parametrize("key", list(SYSTEMS))
def test_sharp_peaks_bracket_the_verified_norm(monkeypatch, key, scenario):
    """With a 64-point grid (it misses every sharp peak) and AB13DD honest, failing or pointing at a lesser
    peak: [lower, upper] contains the verified norm; the interval is as narrow as certified
    (TARGET_GAP relative, plus the roundoff bound) unless AB13DD lied, and then the result fails closed."""
    sys = SYSTEMS[key]
    if scenario == "ab13dd_fails":
        monkeypatch.setattr(control, "linfnorm", _failing_ab13dd)
    elif scenario == "ab13dd_decoy":
        monkeypatch.setattr(control, "linfnorm", _decoy_ab13dd(control.linfnorm))
    v_lo, v_hi = _verified_peak(key)
    res = linf_norm(sys, grid_points=64)
    assert res.grid_value < 0.9 * v_lo or key == "twin_peaks"        # the grid alone would miss the peak
    # upper bounds the norm; lower is an evaluation (it may exceed the norm by its roundoff bound)
    assert v_hi <= res.upper, (res.upper, v_hi)
    assert res.lower <= v_hi + res.roundoff
    # as narrow as certified (the gap NormResult.disagreement allows: TARGET_GAP relative, the absolute
    # slack of the cross-checks, the added roundoff), plus the verifier's own width
    assert res.upper - v_lo <= TARGET_GAP * res.upper + res.slack + res.roundoff + V_REL * v_lo
    if scenario == "ab13dd_decoy":
        assert not res.ab13dd_consistent and "AB13DD" in res.disagreement          # fails closed
    else:
        assert res.verified and res.disagreement == "", res.disagreement
        assert abs(res.peak_rad_s * sys.dt_s - _peak_angle(key)) <= 1e-3          # it found the right peak


def _peak_angle(key: str) -> float:
    return {"sharp_mid": 0.9, "sharp_near_nyquist": 3.0, "cross_check_resonance": 0.3 * np.pi,
            "twin_peaks": 1.5}[key]


def test_warm_start_verifies_in_one_pencil_solve():
    """From AB13DD's value the first level, LEVEL_STEP above it, is verified: one level test."""
    sys = _realize([(0.99 * np.exp(0.4j), _res(0.99 * np.exp(0.4j), 3.0))], 0.2, 1e-3)
    res = linf_norm(sys)
    assert "(1 level tests" in res.verified_by
    assert res.level_upper <= res.lower * (1 + 2 * LEVEL_STEP)
