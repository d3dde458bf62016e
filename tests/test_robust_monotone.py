"""The robust monotonicity conditions of proofs/robust_monotone.py: sympy proof, and the
certified frequency condition of the code against the derived disc conditions.

Reference: the discs derived in the proof, worked in closed form for P_nom = b/(z - a)
(max |P_nom|^2 = b^2/(1 - a)^2 at w = 0) and a static multiplicative uncertainty U = u.
"""

from __future__ import annotations

import pytest

from ilc_analysis.ilc.filters import unit_filter
from ilc_analysis.verdicts.law_convergence import frequency_condition
from ilc_analysis.ilc.laws import gradient_law, tf_to_lti
from ilc_analysis.ilc.norm_optimal import norm_optimal_law
from proofs import robust_monotone

T = 1e-3
A, B = 0.9, 0.1                 # max |P_nom|^2 = 1


def _plant(u: float):
    return tf_to_lti("n", [u * B], "d", [1.0, -A], T)


def test_proof_is_proven():
    proof = robust_monotone.prove()
    assert proof.proven and {i.id for i in proof.items} == {"G1", "G2", "G3", "N1", "N2", "N3", "Q"}


@pytest.mark.parametrize("u,holds", [(1.2, True), (1.3, True), (1.4, False), (0.5, True)])
def test_gradient_disc(u, holds):
    """G1: monotone iff 0 < beta |P_nom|^2 u < 2 for every w; with beta = 1.5: u < 4/3."""
    law = gradient_law(_plant(1.0), unit_filter(T), beta=1.5)
    assert frequency_condition(law, _plant(u)).holds == holds


@pytest.mark.parametrize("u,holds", [(1.9, True), (2.0, True), (2.05, False)])
def test_norm_optimal_disc(u, holds):
    """N1 with w_v = 0, U = u real: monotone iff 0 < u < 2 + 2 w_dv / a_max = 2.02 (a_max = w_e max|P_nom|^2 = 1)."""
    law = norm_optimal_law(_plant(1.0), unit_filter(T), w_e=1.0, w_dv=0.01, w_v=0.0)
    assert frequency_condition(law, _plant(u)).holds == holds
