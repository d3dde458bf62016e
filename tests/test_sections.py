"""The lean section filter is bit-for-bit ``scipy.signal.sosfilt`` (the reference: scipy's public function).

Hypothesis space: 1 to 4 sections of a Butterworth low-pass (scipy.signal.butter, orders 1-8, cutoffs
in (1, 400) Hz at 1 kHz), inputs of 1 to 3 dimensions with 1 to 300 samples along the last axis (scipy refuses 0), as
contiguous arrays, time-reversed views and strided column slices.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sig
from hypothesis import given, settings
from hypothesis import strategies as st

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.systems.sos_filter import FAST_PATH, checked_sos, sosfilt_last


def test_the_fast_path_is_taken_with_this_scipy():
    assert FAST_PATH


@settings(max_examples=60)
@given(order=st.integers(1, 8), cutoff=st.floats(1.0, 400.0), n=st.integers(1, 300),
       lead=st.lists(st.integers(1, 3), min_size=0, max_size=2), view=st.sampled_from(["plain", "reversed", "strided"]),
       seed=st.integers(0, 2**31 - 1))
def test_bit_for_bit_scipy_sosfilt(order, cutoff, n, lead, view, seed):
    sos = checked_sos(sig.butter(order, cutoff, fs=1000.0, output="sos"))
    x = np.random.default_rng(seed).standard_normal((*lead, 2 * n))
    x = {"plain": x[..., :n], "reversed": x[..., ::-1][..., :n], "strided": x[..., ::2]}[view]
    assert np.array_equal(sosfilt_last(sos, x), sig.sosfilt(sos, x, axis=-1))


def test_input_is_left_untouched_and_other_dtypes_use_scipy():
    sos = checked_sos(sig.butter(2, 50.0, fs=1000.0, output="sos"))
    x = np.arange(10.0)
    before = x.copy()
    sosfilt_last(sos, x)
    assert np.array_equal(x, before)
    xi = np.arange(10)                                 # integers: scipy's own conversion
    assert np.array_equal(sosfilt_last(sos, xi), sig.sosfilt(sos, xi, axis=-1))


@pytest.mark.parametrize("sos,needle", [(np.ones((2, 5)), "expected an \\(n_sections, 6\\) array"),
                                        ([[1, 0, 0, 2, 0, 0]], "expected a0 = 1")])
def test_bad_sections_are_refused(sos, needle):
    with pytest.raises(InvalidParameter, match=needle):
        checked_sos(sos)
