"""Deterministic NPZ files (time series of the runs).

``numpy.savez`` stamps every member with the current time, so two
identical runs would give different bytes.  Here each array is written
with ``numpy.lib.format.write_array`` into a zip member dated 1980-01-01
(the zip epoch), uncompressed, in the order given; the file is then
written atomically by :func:`ctilc_runtime.output.atomic.write_bytes`.
``numpy.load`` reads the result like any ``.npz``.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path
from typing import Mapping

import numpy as np

from ctilc_runtime.output.atomic import write_bytes

__all__ = ["npz_bytes", "write_npz"]

_EPOCH = (1980, 1, 1, 0, 0, 0)


def npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """The bytes of an ``.npz`` holding ``arrays`` (same input, same bytes)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_EPOCH)
            info.external_attr = 0o644 << 16
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)
            zf.writestr(info, member.getvalue())
    return buf.getvalue()


def write_npz(path: str | os.PathLike[str], arrays: Mapping[str, np.ndarray]) -> Path:
    """Write ``arrays`` to ``path`` as a deterministic ``.npz``, atomically."""
    return write_bytes(path, npz_bytes(arrays))
