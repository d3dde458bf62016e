"""The contraction band's formula and the verdict order as tables (ilc_analysis.prediction.band).

The band is abs_tol + eps (2 |c_pred| + |g|) with eps capped at rel_tol / 2 (the module's derivation);
each row is chosen so that one term decides it: a band without g, with c_pred counted once, or with eps
capped at rel_tol instead of rel_tol / 2 gives another number on at least one row.  The verdict table
covers every combination of the two checks with a model error below, exactly at, above the limit and
not finite: ``refuted`` when the converged RMS misses, else ``inconclusive`` beyond the limit (the limit
itself is within: the band is derived for eps <= MODEL_ERROR_LIMIT), else the contraction decides.

Mutations these tests kill (tools/mutations.toml): M46, M47, M48 (the band formula), M49 (the verdict
order), M50 (the limit's endpoint).
"""

from __future__ import annotations

import itertools
import math

import pytest

from ilc_analysis.prediction.band import MODEL_ERROR_LIMIT, contraction_band, verdict_of

# c_pred, eps, g, abs_tol, rel_tol -> band, worked by hand
BANDS = [
    (0.1, 0.02, 0.8, 0.01, 0.3, 0.01 + 0.02 * (0.2 + 0.8)),        # the docstring's example: 0.03
    (0.3, 0.05, 0.0, 0.0, 0.3, 0.05 * 0.6),                        # g = 0: the 2 c_pred term alone
    (0.0, 0.05, 1.2, 0.0, 0.3, 0.05 * 1.2),                        # c_pred = 0: the g term alone
    (0.2, 0.2, 1.0, 0.01, 0.3, 0.01 + 0.15 * 1.4),                 # eps 0.2 capped at 0.3 / 2
    (0.2, 0.2, 1.0, 0.01, 0.5, 0.01 + 0.2 * 1.4),                  # below the cap 0.25: not capped
    (-0.2, 0.05, -1.0, 0.0, 0.3, 0.05 * (0.4 + 1.0)),              # magnitudes
    (0.4, 0.1, 0.5, 0.01, 0.0, 0.01),                              # rel_tol = 0: the floor alone
]


@pytest.mark.parametrize("c,eps,g,abs_tol,rel_tol,band", BANDS)
def test_band_formula(c, eps, g, abs_tol, rel_tol, band):
    got = contraction_band(c, one_step_error=eps, learning_gain=g, abs_tol=abs_tol, rel_tol=rel_tol)
    assert got == pytest.approx(band, rel=1e-14, abs=1e-17)       # a few float operations


def test_band_of_an_unknown_model_error_is_nan():
    assert math.isnan(contraction_band(0.1, one_step_error=float("nan"), learning_gain=1.0, abs_tol=0.01,
                                       rel_tol=0.3))


def _expected(contraction_ok: bool, converged_ok: bool, model_error: float) -> str:
    if not converged_ok:
        return "refuted"
    if not model_error <= MODEL_ERROR_LIMIT:           # NaN compares False: inconclusive
        return "inconclusive"
    return "validated" if contraction_ok else "refuted"


@pytest.mark.parametrize("contraction_ok,converged_ok,model_error",
                         list(itertools.product([True, False], [True, False],
                                                [0.05, MODEL_ERROR_LIMIT, MODEL_ERROR_LIMIT * 1.01, 0.5,
                                                 float("nan")])))
def test_verdict_table(contraction_ok, converged_ok, model_error):
    got = verdict_of(contraction_ok=contraction_ok, converged_ok=converged_ok, model_error=model_error)
    assert got == _expected(contraction_ok, converged_ok, model_error)


def test_verdict_rows_that_tell_the_rules_apart():
    # the converged RMS refutes before the model error can make it inconclusive
    assert verdict_of(contraction_ok=True, converged_ok=False, model_error=0.5) == "refuted"
    # the limit itself is within the band's derivation
    assert verdict_of(contraction_ok=True, converged_ok=True, model_error=MODEL_ERROR_LIMIT) == "validated"
    assert verdict_of(contraction_ok=False, converged_ok=True, model_error=MODEL_ERROR_LIMIT) == "refuted"
