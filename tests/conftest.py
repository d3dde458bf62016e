"""Shared test configuration.

Hypothesis runs derandomized (a fixed seed derived from each test), so
every run draws the same examples: results are reproducible.  The
database is disabled so that a fresh clone behaves exactly like CI.
"""

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ctilc", derandomize=True, database=None, max_examples=60, deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("ctilc")
