"""The measured contraction of the validated runs on error records with a known contraction.

Reference (worked here): errors e^k = c + r^k d per joint, with c a
repetitive offset, d a seeded random record with a start-up transient and
r_j the joint's ratio.
Then e^1 - e^0 = (r - 1) d and e^2 - e^1 = r (r - 1) d, so
||e^2 - e^1|| / ||e^1 - e^0|| = |r| exactly, whatever the norm over the
trial.  A shift by one sample of any record (or of the trial index) gives
r^2 d[n+1] - r d[n] and the like instead: a different number for a random
d (the test checks that the shifted ratios differ by > 1e-3).

Mutation this file kills: ``ctilc_runtime/experiment/validation.py``
``rms(e2 - e1) / rms(e1 - e0)`` -> ``rms(e2[1:] - e1[:-1]) / rms(e1[1:] - e0[:-1])``
(a one-sample shift between trials), or the trial indices swapped.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ctilc_runtime.experiment.validation import contraction_measured

N_SAMPLES, N_JOINTS = 2001, 6


def _records(ratios: np.ndarray, seed: int) -> tuple[list[np.ndarray], np.ndarray]:
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(N_SAMPLES, N_JOINTS))
    # Radians, the size of the arm's errors, with a start-up transient (as a trial starts from rest):
    # dropping the first or last sample of d then changes its RMS by a few per cent.
    transient = 1e-2 * np.exp(-np.arange(N_SAMPLES) / 20.0)[:, None]
    d = rng.normal(size=(N_SAMPLES, N_JOINTS)) * 1e-3 + transient
    return [c + ratios ** k * d for k in range(3)], d


@given(ratios=st.lists(st.floats(0.02, 0.98), min_size=N_JOINTS, max_size=N_JOINTS),
       seed=st.integers(0, 2 ** 16))
def test_measured_contraction_is_the_ratio_of_a_geometric_sequence(ratios: list[float], seed: int) -> None:
    r = np.asarray(ratios)
    errors, _ = _records(r, seed)
    got = contraction_measured(errors)
    assert got.shape == (N_JOINTS,)
    # Roundoff: c + r^k d rounds each record by eps |c| ~ 2e-16 against differences of size
    # (1 - r) r 1e-3 >= 2e-5: relative error <= 1e-10 in the worst case, ~1e-13 typically.  1e-9 relative.
    np.testing.assert_allclose(got, r, rtol=1e-9, atol=0)


def test_exact_on_an_offset_free_record() -> None:
    """Without the offset the differences are exact products: the ratio is |r| to 1e-12 (a few ulps)."""
    r = np.array([0.05, 0.1, 0.25, 0.5, 0.75, 0.95])
    d = np.random.default_rng(3).normal(size=(N_SAMPLES, N_JOINTS))
    got = contraction_measured([r ** k * d for k in range(3)])
    np.testing.assert_allclose(got, r, rtol=1e-12, atol=0)


def test_any_one_sample_shift_gives_another_value() -> None:
    """The reference is sensitive to exactly the bugs in question: shifted ratios are far from r."""
    r = np.full(N_JOINTS, 0.3)
    (e0, e1, e2), _ = _records(r, 11)
    rms = lambda x: np.sqrt(np.mean(x * x, axis=0))           # noqa: E731
    shifted = [rms(e2[1:] - e1[:-1]) / rms(e1[1:] - e0[:-1]),  # one sample between trials
               rms(e2[1:] - e1[1:]) / rms(e1[:-1] - e0[:-1]),  # numerator and denominator on shifted windows
               rms(e1 - e0) / rms(e2 - e1)]                    # trial indices swapped
    for s in shifted:
        assert np.min(np.abs(s - r)) > 1e-3
    assert contraction_measured([e0, e1, e2]) == pytest.approx(r, rel=1e-9)
