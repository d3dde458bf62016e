"""The sympy proof of (3), (5), (6), (7) and of the properness of the filters of (5).

References: an independent sympy solve of the block diagram done here
(linear system by matrix inversion, not ``sympy.solve``), the printed
forms typed here, scipy.signal.butter for the Butterworth polynomials,
and closed-form relative degrees.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.signal as sig
import sympy as sp

from proofs import dob_properness as dp

s, Q = dp.s, dp.Q
qt, u, udob, d = dp.qt, dp.u, dp.udob, dp.d
REQUIRED_IDS = {"eq3", "eq5", "eq6", "eq7", "remark_filters", "dob_Q_reldeg"}
ITEM_KEYS = {"id", "printed", "derived", "agrees_with_paper", "consequence"}


@pytest.fixture(scope="module")
def proof() -> dp.DobProof:
    return dp.prove(max_order=4)


def _loop_by_matrix(beta: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """(u_DOB, q~) from the plant s^2 q~ = beta (u - u_DOB) + d and the DOB d^ = Q (s^2 q~ - (u - u_DOB)),
    u_DOB = d^, solved as a linear system M [q~, u_DOB]^T = rhs by matrix inversion."""
    m = sp.Matrix([[s ** 2, beta], [-Q * s ** 2, 1 - Q]])
    rhs = sp.Matrix([beta * u + d, -Q * u])
    sol = m.inv() * rhs
    return sp.simplify(sol[1]), sp.simplify(sol[0])


def _zero(expr: sp.Expr) -> bool:
    return sp.simplify(sp.together(expr)) == 0


def test_items_have_the_contract_keys(proof: dp.DobProof) -> None:
    items = [i.to_dict() for i in proof.items]
    assert REQUIRED_IDS <= {i["id"] for i in items}
    for i in items:
        assert ITEM_KEYS <= set(i) and isinstance(i["agrees_with_paper"], bool) and i["consequence"]


def test_proof_is_established(proof: dp.DobProof) -> None:
    assert proof.proven
    assert all(st.holds for st in proof.general) and all(st.holds for st in proof.extensions)


def test_eq5_equals_independent_derivation_and_print(proof: dp.DobProof) -> None:
    """(5): the DOB equations solved by hand here, (1 - Q) u_DOB = Q s^2 q~ - Q u, the proof's
    derivation and the printed form agree; and with the plant closed (matrix solve) it stays consistent."""
    printed = Q * s ** 2 / (1 - Q) * qt - Q / (1 - Q) * u
    by_hand = (Q * s ** 2 * qt - Q * u) / (1 - Q)
    assert _zero(dp.derive_eq5() - by_hand) and _zero(by_hand - printed)
    udob_ref, qt_ref = _loop_by_matrix(sp.Integer(1))
    assert _zero(udob_ref - printed.subs(qt, qt_ref))
    assert proof.item("eq5").agrees_with_paper


def test_eq6_equals_the_derivation_exactly(proof: dp.DobProof) -> None:
    """(6): the proof's derivation, the independent matrix solve and the printed form are equal (sympy)."""
    _, qt_ref = _loop_by_matrix(sp.Integer(1))
    printed = u / s ** 2 + (1 - Q) * d / s ** 2
    assert _zero(dp.derive_eq6() - qt_ref)
    assert _zero(qt_ref - printed)
    assert proof.item("eq6").agrees_with_paper


def test_mismatch_extension_equals_independent_solve() -> None:
    """With plant 1/(alpha s^2): q~ = (u + alpha (1-Q) d) / (s^2 (alpha (1-Q) + Q)), derived twice."""
    beta = 1 / dp.alpha
    _, qt_ref = _loop_by_matrix(beta)
    assert _zero(dp.derive_eq6(beta=beta) - qt_ref)
    assert _zero(qt_ref - (u + dp.alpha * (1 - Q) * d) / (s ** 2 * (dp.alpha * (1 - Q) + Q)))


def test_eq7_is_eq6_closed_with_pd(proof: dp.DobProof) -> None:
    """(7): G [u_ILC + (kd s + kp) r + (1 - Q) d], checked by substituting back into (6) with (4)."""
    kp, kd, r, uilc = dp.kp, dp.kd, dp.r, dp.uilc
    q7 = dp.derive_eq7()
    u_fb = kd * (s * q7 - s * r) + kp * (q7 - r)
    assert _zero(q7 - ((uilc - u_fb) / s ** 2 + (1 - Q) * d / s ** 2))
    assert proof.item("eq7").agrees_with_paper


def test_disagreements_are_reported(proof: dp.DobProof) -> None:
    """The OCR'd (3), the remark's Q s/(1-Q) and the 'relative degree greater than 2' disagree."""
    for id_ in ("eq3", "remark_filters", "dob_Q_reldeg"):
        item = proof.item(id_)
        assert item.agrees_with_paper is False and len(item.consequence) > 40
    assert "s^2" in proof.item("remark_filters").derived


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_butterworth_denominator_matches_scipy(n: int) -> None:
    """The exact B_n(s) (cos of rational multiples of pi) against scipy.signal.butter(n, 1, analog=True)."""
    _, a = sig.butter(n, 1.0, analog=True, output="ba")
    coeffs = [float(c) for c in sp.Poly(dp.butterworth_denominator(n), s).all_coeffs()]
    # scipy's coefficients come from np.poly of the poles: roundoff ~1e-15 x |coefficient| (<= 10.1).
    np.testing.assert_allclose(coeffs, a, rtol=0, atol=1e-12)


def test_per_order_claims_match_the_closed_forms(proof: dp.DobProof) -> None:
    """n = 1..4: rel.deg Q = n, Q s^2/(1-Q) rel.deg n - 2 (proper iff n >= 2), one s cancelled, no pole
    at 0; Q/(1-Q) rel.deg n with a simple pole at 0; the other poles are stable (Routh-Hurwitz)."""
    assert [o.order for o in proof.orders] == [1, 2, 3, 4]
    for o in proof.orders:
        n = o.order
        f1, f2 = o.filters["Qs2_over_1mQ"], o.filters["Q_over_1mQ"]
        assert o.proven and o.butterworth_identity and o.q_relative_degree == n
        assert (f1.relative_degree, f1.proper, f1.cancelled_s, f1.pole_at_zero, f1.zero_at_zero) == \
            (n - 2, n >= 2, 1, 0, 1)
        assert (f2.relative_degree, f2.proper, f2.pole_at_zero) == (n, True, 1)
        assert f1.other_poles_stable and f2.other_poles_stable


def test_per_order_poles_match_scipy(proof: dp.DobProof) -> None:
    """Poles (in units of wc) of Q s^2/(1-Q) = nonzero roots of a(s) - b from scipy's butter."""
    for o in proof.orders:
        if o.order < 2:
            continue
        b, a = sig.butter(o.order, 1.0, analog=True, output="ba")
        ref = np.sort_complex(np.roots((a - np.concatenate([np.zeros(a.size - 1), b]))[:-1]))
        got = np.sort_complex([complex(sp.N(sp.sympify(p))) for p in
                               o.filters["Qs2_over_1mQ"].poles_over_wc])
        # The proof prints 10 significant digits.
        np.testing.assert_allclose(got, ref, rtol=1e-8)


def test_main_json_and_markdown(capsys: pytest.CaptureFixture[str]) -> None:
    assert dp.main(["--json", "--max-order", "2"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["proven"] and REQUIRED_IDS <= {i["id"] for i in data["items"]}
    assert dp.main(["--max-order", "2"]) == 0
    assert "## Printed vs derived" in capsys.readouterr().out


def test_bad_max_order() -> None:
    with pytest.raises(ValueError, match=r"max_order: expected an integer in \[2, 6\], got 9"):
        dp.prove(max_order=9)
