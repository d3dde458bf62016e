"""The shared strategies sample what they say: a log-uniform draw hits every decade.

The draws are collected by running a ``@given`` function under the suite's
seeded ``ctilc`` profile (derandomized), with 300 examples instead of 60.  The reference is counting: which decades
the draws fall in, and how many per decade.
"""

from __future__ import annotations

import collections
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from strategies import decade_of, log_uniform

#: Draws per distribution check.  Hypothesis mixes constants it finds in the loaded modules into its
#: draws, so the 60 draws of one test depend on what else was imported; 300 draws make the decade
#: counts stable across contexts (a file alone, the whole suite, a mutation run).
N_DRAWS = 300

#: Whole-decade spaces the property tests draw from (kp and T of test_lemma / test_discretize /
#: test_properties_over_gains, T of the DOB test, wn T of the ILC tests).
SPACES = [(1e-2, 1e7), (1e-5, 1e-1), (1e-4, 1e-2), (1e-3, 1.0)]


def _decade_counts(strategy: st.SearchStrategy[float], lo: float, hi: float) -> collections.Counter:
    draws: list[float] = []

    @settings(max_examples=N_DRAWS)
    @given(x=strategy)
    def collect(x: float) -> None:
        assert lo <= x <= hi          # the strategy never leaves its space
        draws.append(x)

    collect()
    assert len(draws) >= 0.8 * N_DRAWS        # a few draws may be duplicates, not replayed
    return collections.Counter(decade_of(x, lo, hi) for x in draws)


def _well_spread(counts: collections.Counter, lo: float, hi: float) -> bool:
    """Every decade hit, and no decade holds half of the draws (3/4 of them when there are only two).

    Hypothesis favours simple floats (integer exponents, endpoints), so the counts are not
    multinomial; these bounds leave room for that bias and still refuse a uniform-in-value draw.
    """
    n_decades = round(math.log10(hi / lo))
    total = sum(counts.values())
    return set(counts) == set(range(n_decades)) and max(counts.values()) < max(0.5, 1.5 / n_decades) * total


@pytest.mark.parametrize("lo,hi", SPACES)
def test_log_uniform_hits_every_decade(lo: float, hi: float) -> None:
    counts = _decade_counts(log_uniform(lo, hi), lo, hi)
    assert _well_spread(counts, lo, hi), sorted(counts.items())


def test_the_paper_decades_of_kp_are_sampled() -> None:
    """kp = 900..10000 1/s^2 in the paper: [1e2, 1e4] gets at least a tenth of the draws (2/9 if uniform)."""
    counts = _decade_counts(log_uniform(1e-2, 1e7), 1e-2, 1e7)
    assert counts[4] + counts[5] >= 0.1 * sum(counts.values()), sorted(counts.items())  # decades 1e2, 1e3


def test_uniform_floats_fail_the_same_check() -> None:
    """The check can fail: ``st.floats(1e-2, 1e7)`` (the old draw of test_lemma / test_discretize) puts most
    draws in the top decade and misses [1e2, 1e4]."""
    counts = _decade_counts(st.floats(1e-2, 1e7), 1e-2, 1e7)
    assert not _well_spread(counts, 1e-2, 1e7)
    total = sum(counts.values())
    assert counts[4] + counts[5] < 0.05 * total and counts[8] > 0.5 * total, sorted(counts.items())


def test_log_uniform_refuses_an_empty_or_non_positive_space() -> None:
    with pytest.raises(ValueError, match="lo, hi: expected 0 < lo < hi"):
        log_uniform(0.0, 1.0)
    with pytest.raises(ValueError, match="lo, hi: expected 0 < lo < hi"):
        log_uniform(2.0, 1.0)
