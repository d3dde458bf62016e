"""How the analysis computes: single-threaded BLAS for small matrices, and forked worker processes.

Plumbing, not theory: every other sub-package may use it; it imports nothing
of :mod:`ilc_analysis` but :mod:`ilc_analysis.arguments`.
"""

from ilc_analysis.compute.blas_threads import (BlasLibrary, blas_libraries, openblas_libraries, single_threaded_blas,
                                               small_matrix_blas)
from ilc_analysis.compute.workers import nested_worker, resolve_workers, run_tasks

__all__ = ["single_threaded_blas", "small_matrix_blas", "openblas_libraries", "blas_libraries", "BlasLibrary",
           "resolve_workers", "run_tasks", "nested_worker"]
