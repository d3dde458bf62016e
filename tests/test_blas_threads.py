"""single_threaded_blas sets every loaded OpenBLAS to one thread and restores the previous counts."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ilc_analysis.compute.blas_threads import openblas_libraries, single_threaded_blas


def test_one_thread_inside_previous_counts_after():
    sla.eigvals(np.eye(3))                          # scipy's own OpenBLAS loaded, besides numpy's
    libs = openblas_libraries()
    assert libs, "no OpenBLAS library found in /proc/self/maps (numpy and scipy wheels bundle one each)"
    before = [get() for _, get, _ in libs]
    with single_threaded_blas() as n:
        assert n == len(libs)
        assert [get() for _, get, _ in libs] == [1] * len(libs)
        # a computation inside gives the same as outside: the setting changes who computes, not what
        a = np.random.default_rng(0).standard_normal((40, 40))
        inside = np.sort_complex(np.linalg.eigvals(a))
    assert [get() for _, get, _ in libs] == before
    # a threaded and a serial LAPACK run may sum in another order: eigenvalues of a 40 x 40 O(1) matrix
    # agree to ~1e-14; 1e-12 is 100x that roundoff
    np.testing.assert_allclose(inside, np.sort_complex(np.linalg.eigvals(a)), rtol=1e-12, atol=1e-12)


# --------------------------------------------------------------- issue 26: pinned where the work runs
import sys  # noqa: E402

import pytest  # noqa: E402

from ilc_analysis.compute import blas_threads  # noqa: E402
from ilc_analysis.compute.blas_threads import blas_libraries  # noqa: E402


@pytest.fixture
def two_threads():
    """Every loaded OpenBLAS at 2 threads (a user's process: NumPy loaded before any setting), restored after."""
    import control  # noqa: F401,PLC0415 - loads slycot's OpenBLAS too, as the certified norm does
    sla.eigvals(np.eye(3))
    libs = openblas_libraries()
    before = [get() for _, get, _ in libs]
    for _, _, set_ in libs:
        set_(2)
    yield libs
    for (_, _, set_), n in zip(libs, before):
        set_(n)


def _spy(monkeypatch, module, name, seen):
    real = getattr(module, name)

    def spy(*args, **kwargs):
        seen.append([get() for _, get, _ in openblas_libraries()])
        return real(*args, **kwargs)
    monkeypatch.setattr(module, name, spy)


def test_the_python_api_pins_blas_after_numpy_loaded(two_threads, monkeypatch):
    """certified_hinf / linf_norm and the DOB cutoff scan run with every OpenBLAS on one thread, whatever the
    caller's setting, and give it back (the CLI's environment setting cannot help a Python caller)."""
    import ilc_analysis.dob.cutoff as cutoff  # noqa: PLC0415
    import ilc_analysis.norms.certified as certified  # noqa: PLC0415
    from ilc_analysis.systems.lti import from_zpk  # noqa: PLC0415
    from ilc_analysis.systems.pd_loops import PdGains  # noqa: PLC0415

    seen: list[list[int]] = []
    _spy(monkeypatch, certified, "pencil_eigvals", seen)
    _spy(monkeypatch, cutoff, "loop_factor", seen)
    certified.linf_norm(from_zpk([0.5], [0.9, 0.2], 1.0, dt_s=1e-3))
    cutoff.margin_sweep(PdGains(3600.0, 120.0), [5.0, 10.0])
    cutoff.max_stable_cutoff(PdGains(3600.0, 120.0), n_grid=6, rtol=1e-2)
    assert seen and all(counts == [1] * len(two_threads) for counts in seen), seen
    assert [get() for _, get, _ in two_threads] == [2] * len(two_threads)


def test_nested_pins_restore_once_at_the_outermost(two_threads):
    with single_threaded_blas() as n_outer:
        with single_threaded_blas() as n_inner:
            assert n_inner == n_outer == len(two_threads)
        assert [get() for _, get, _ in two_threads] == [1] * len(two_threads)     # the inner exit keeps 1
    assert [get() for _, get, _ in two_threads] == [2] * len(two_threads)


def test_libraries_found_with_or_without_threadpoolctl(monkeypatch):
    """threadpoolctl (when installed) and the /proc/self/maps fallback find the same OpenBLAS files here;
    the list is searched again only after an import (sys.modules grew)."""
    sla.eigvals(np.eye(3))
    maps = sorted(path for path, _, _ in openblas_libraries())
    monkeypatch.setitem(sys.modules, "threadpoolctl", None)             # import threadpoolctl -> ImportError
    assert sorted(lib.path for lib in blas_libraries()) == maps
    monkeypatch.delitem(sys.modules, "threadpoolctl")
    try:
        import threadpoolctl  # noqa: F401,PLC0415
    except ImportError:
        pytest.skip("threadpoolctl not installed: the fallback above is what runs")
    assert sorted(lib.path for lib in blas_libraries()) == maps
    pin = blas_threads._Pin()
    first = pin.libraries()
    assert pin.libraries() is first                                     # cached while sys.modules is unchanged
