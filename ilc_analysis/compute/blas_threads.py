"""Single-threaded BLAS for the duration of a computation on small matrices.

The analysis works on matrices of at most a few hundred rows (the 60-state
coupled operator's symplectic pencil is 126 x 126), where BLAS threads bring
nothing and, on a machine whose cores are busy, cost a great deal: measured
on the 2-core development machine at load ~5, ``ctilc analyze`` computed in
18-73 s with the default threads and in 1.9 s with ``OPENBLAS_NUM_THREADS=1``
(the CPU time, 12-54 s against 1.4 s, is the threads spinning).  The CLI
sets the environment before NumPy loads; a user of the Python API has NumPy
loaded already, so the functions that do the small-matrix work pin the
threads themselves:

* :func:`single_threaded_blas` sets every BLAS library loaded in the process
  (numpy's, scipy's, slycot's: each wheel bundles its own OpenBLAS) to one
  thread and restores the previous counts on exit.  It is re-entrant: only
  the outermost use sets and restores, so the functions below may call each
  other.
* :func:`small_matrix_blas` is the same as a decorator, on the public entry
  points of the certified norms and of the DOB cutoff scan
  (:func:`ilc_analysis.norms.certified.certified_hinf`,
  :func:`~ilc_analysis.norms.certified.linf_norm`,
  :func:`ilc_analysis.dob.cutoff.max_stable_cutoff`, ``cutoff_report``,
  ``margin_sweep``; :func:`ilc_analysis.analysis.analyze` uses the context).

The libraries are found by ``threadpoolctl`` (any BLAS it knows: OpenBLAS,
MKL, BLIS, on any platform) or, without it, by the ``*_set_num_threads``
entry points of the OpenBLAS libraries listed in ``/proc/self/maps``; where
neither finds one, nothing is done.  Finding them costs ~4 ms (either way),
so the list is kept and searched again only when ``sys.modules`` has grown
(a new import may have loaded another library); a pinned call whose BLAS is
already on one thread then costs a few microseconds.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import sys
import threading
from dataclasses import dataclass
from typing import Any, Callable, Iterator, TypeVar

__all__ = ["single_threaded_blas", "small_matrix_blas", "openblas_libraries", "blas_libraries", "BlasLibrary"]

# (getter, setter) names of OpenBLAS builds: scipy-openblas 64-bit-int (numpy), 32-bit-int (scipy), plain.
_ENTRY_POINTS = (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
                 ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
                 ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
                 ("openblas_get_num_threads", "openblas_set_num_threads"))

F = TypeVar("F", bound=Callable[..., Any])


@dataclass(frozen=True)
class BlasLibrary:
    """One loaded BLAS library: where it is and how to read and set its thread count.

    Attributes
    ----------
    path : str
        The shared library's file.
    get_threads, set_threads : callable
        ``get_threads() -> int`` and ``set_threads(n)``.
    """

    path: str
    get_threads: Callable[[], int]
    set_threads: Callable[[int], Any]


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


def blas_libraries() -> list[BlasLibrary]:
    """The BLAS libraries loaded in this process, by ``threadpoolctl`` when installed, else :func:`openblas_libraries`."""
    try:
        import threadpoolctl  # noqa: PLC0415 - optional: the fallback below covers its absence
    except ImportError:
        return [BlasLibrary(p, g, s) for p, g, s in openblas_libraries()]
    controllers = threadpoolctl.ThreadpoolController().select(user_api="blas").lib_controllers
    return sorted((BlasLibrary(str(c.filepath), c.get_num_threads, c.set_num_threads) for c in controllers),
                  key=lambda lib: lib.path)


class _Pin:
    """Process-wide state of :func:`single_threaded_blas`: the nesting depth, the counts to restore, the
    libraries found and the size of ``sys.modules`` when they were found."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.depth = 0
        self.saved: list[tuple[BlasLibrary, int]] = []
        self.libs: list[BlasLibrary] = []
        self.modules_seen = -1

    def libraries(self) -> list[BlasLibrary]:
        if len(sys.modules) != self.modules_seen:
            self.libs, self.modules_seen = blas_libraries(), len(sys.modules)
        return self.libs

    def enter(self) -> int:
        with self.lock:
            if self.depth == 0:
                self.saved = [(lib, int(lib.get_threads())) for lib in self.libraries()]
                for lib, n in self.saved:
                    if n != 1:
                        lib.set_threads(1)
            self.depth += 1
            return len(self.saved)

    def exit(self) -> None:
        with self.lock:
            self.depth -= 1
            if self.depth == 0:
                for lib, n in self.saved:
                    if n != 1:
                        lib.set_threads(max(1, n))
                self.saved = []


_PIN = _Pin()


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[int]:
    """Run the body with every loaded BLAS on one thread; yields how many libraries are held there.

    Re-entrant: nested uses (in this or another thread) leave the setting to the outermost, which restores
    the previous counts on exit.

    Examples
    --------
    >>> import numpy as np
    >>> with single_threaded_blas() as n:
    ...     _ = np.eye(3) @ np.eye(3)
    >>> n >= 0
    True
    """
    count = _PIN.enter()
    try:
        yield count
    finally:
        _PIN.exit()


def small_matrix_blas(fn: F) -> F:
    """Decorator: ``fn`` runs inside :func:`single_threaded_blas` (for functions whose matrices are small).

    Examples
    --------
    >>> @small_matrix_blas
    ... def trace(n):
    ...     import numpy as np
    ...     return float(np.trace(np.eye(n)))
    >>> trace(3)
    3.0
    """
    @functools.wraps(fn)
    def pinned(*args: Any, **kwargs: Any) -> Any:
        with single_threaded_blas():
            return fn(*args, **kwargs)
    return pinned  # type: ignore[return-value]
