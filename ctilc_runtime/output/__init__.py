"""Output helpers shared by every layer: atomic file writes, deterministic NPZ records, terminal progress.

Owns :mod:`~ctilc_runtime.output.atomic` (write to a temporary file, then
rename; canonical JSON), :mod:`~ctilc_runtime.output.records` (NPZ without
timestamps), :mod:`~ctilc_runtime.output.progress` (tqdm progress
line on a TTY), :mod:`~ctilc_runtime.output.files` (bounded reads of
regular files, checks before replacing a file) and
:mod:`~ctilc_runtime.output.folder_lock` (one command per ``--out``).  Imports nothing of ``ctilc_runtime``; every other
sub-package may import it.
"""

from ctilc_runtime.output.atomic import dumps_json, write_bytes, write_json, write_text
from ctilc_runtime.output.files import check_output_file, check_regular, read_regular
from ctilc_runtime.output.records import npz_bytes, write_npz

__all__ = ["write_text", "write_bytes", "write_json", "dumps_json", "npz_bytes", "write_npz", "read_regular",
           "check_regular", "check_output_file"]
