"""Single-threaded OpenBLAS for the duration of a computation on small matrices.

The analysis works on matrices of at most a few hundred rows (the 60-state
coupled operator's symplectic pencil is 126 x 126), where OpenBLAS's
threads bring nothing and, on a machine whose cores are busy, cost a great
deal: measured on the 2-core development machine at load ~5, ``ctilc
analyze`` computed in 18-73 s with the default threads and in 1.9 s with
``OPENBLAS_NUM_THREADS=1`` (the CPU time, 12-54 s against 1.4 s, is the
threads spinning).  :func:`single_threaded_blas` sets every OpenBLAS
library loaded in the process (numpy's, scipy's and any other's: each wheel
bundles its own) to one thread and restores the previous counts on exit,
through the libraries' own ``*_set_num_threads`` entry points found in
``/proc/self/maps``.  Where that map or those entry points do not exist
(another platform, another BLAS) it does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
from typing import Iterator

__all__ = ["single_threaded_blas", "openblas_libraries"]

# (getter, setter) names of OpenBLAS builds: scipy-openblas 64-bit-int (numpy), 32-bit-int (scipy), plain.
_ENTRY_POINTS = (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
                 ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
                 ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
                 ("openblas_get_num_threads", "openblas_set_num_threads"))


def openblas_libraries() -> list[tuple[str, ctypes._CFuncPtr, ctypes._CFuncPtr]]:
    """(path, getter, setter) of each OpenBLAS shared library loaded in this process (empty if none found)."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as f:
            paths = sorted({line.split()[-1] for line in f if "openblas" in line.lower() and "/" in line})
    except OSError:
        return []
    found = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for get_name, set_name in _ENTRY_POINTS:
            getter, setter = getattr(lib, get_name, None), getattr(lib, set_name, None)
            if getter is not None and setter is not None:
                getter.restype, setter.argtypes = ctypes.c_int, [ctypes.c_int]
                found.append((path, getter, setter))
                break
    return found


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[int]:
    """Run the body with every loaded OpenBLAS on one thread; yields how many libraries were set.

    Examples
    --------
    >>> import numpy as np
    >>> with single_threaded_blas() as n:
    ...     _ = np.eye(3) @ np.eye(3)
    >>> n >= 0
    True
    """
    libs = openblas_libraries()
    before = [int(get()) for _, get, _ in libs]
    for _, _, set_ in libs:
        set_(1)
    try:
        yield len(libs)
    finally:
        for (_, _, set_), n in zip(libs, before):
            set_(max(1, n))
