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

# The proof cache (proofs/cache.py) of a test session lives in a fresh temporary folder, never the
# user's ~/.cache: tests see cold and warm caches they created themselves (CLI subprocesses inherit it).
import atexit as _atexit  # noqa: E402
import os as _os  # noqa: E402
import shutil as _shutil  # noqa: E402
import tempfile as _tempfile  # noqa: E402

if "CTILC_CACHE_DIR" not in _os.environ:
    _os.environ["CTILC_CACHE_DIR"] = _tempfile.mkdtemp(prefix="ctilc-test-cache-")
    _atexit.register(_shutil.rmtree, _os.environ["CTILC_CACHE_DIR"], True)


import pytest as _pytest  # noqa: E402


@_pytest.fixture(scope="session")
def reliability_world(tmp_path_factory):
    """The files of the issue-27 case tables (tests/reliability_world.py), built once per session (per xdist
    worker): robot files, a recorded run of a 1-joint arm, small trial sets and ROS bags."""
    from reliability_world import build_world

    return build_world(tmp_path_factory.mktemp("reliability_world"))
