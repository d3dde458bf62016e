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
