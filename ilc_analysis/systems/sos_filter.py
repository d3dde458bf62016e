"""Second-order-section filtering along the last axis, without ``scipy.signal.sosfilt``'s per-call overhead.

``scipy.signal.sosfilt(sos, x, axis=-1)`` spends most of a call on a trial-length record (a few
thousand samples) in its argument handling (array-API dispatch, ``moveaxis``, ``_validate_sos``):
about 50 us of 65 us per call, and the ILC updates, the validation recursions and the lifted
operators call it tens of thousands of times per report.  :func:`sosfilt_last` calls the
same compiled recursion (``scipy.signal._sosfilt._sosfilt``) on the same C-contiguous float64 copy
with the same zero initial state, so its result is bit-for-bit ``sosfilt``'s (tests/test_sections.py);
the sections are validated once, when a filter is built (:func:`checked_sos`).  Where scipy's private
routine is not available (another scipy), it is ``scipy.signal.sosfilt`` itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.signal as sig
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter

__all__ = ["sosfilt_last", "checked_sos", "FAST_PATH"]

try:                                    # the compiled recursion scipy.signal.sosfilt itself calls
    from scipy.signal._sosfilt import _sosfilt as _compiled
except ImportError:                     # pragma: no cover - another scipy layout: the public function
    _compiled = None

#: True when :func:`sosfilt_last` calls scipy's compiled recursion directly.
FAST_PATH = _compiled is not None


def checked_sos(sos: Any) -> NDArray[np.float64]:
    """``sos`` as a C-contiguous float64 (n_sections, 6) array with a0 = 1 in every section (what
    ``sosfilt`` checks on every call, checked here once)."""
    arr = np.ascontiguousarray(sos, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 6 or arr.shape[0] < 1:
        raise InvalidParameter(f"sos: expected an (n_sections, 6) array, got shape {arr.shape}")
    if not np.all(arr[:, 3] == 1.0):
        raise InvalidParameter(f"sos: expected a0 = 1 in every section, got {arr[:, 3].tolist()}")
    return arr


def sosfilt_last(sos: NDArray[np.float64], x: Any) -> NDArray[np.float64]:
    """``scipy.signal.sosfilt(sos, x, axis=-1)`` with zero initial state, for float64 ``x`` of any shape.

    ``sos`` must come from :func:`checked_sos` (C-contiguous float64, a0 = 1).
    """
    x = np.asarray(x)
    if _compiled is None or x.dtype != np.float64 or x.size == 0:
        return sig.sosfilt(sos, x, axis=-1)
    shape = x.shape
    y = np.array(x.reshape(-1, shape[-1]), dtype=np.float64, order="C")      # a copy, filtered in place
    _compiled(sos, y, np.zeros((y.shape[0], sos.shape[0], 2)))
    return y.reshape(shape)
