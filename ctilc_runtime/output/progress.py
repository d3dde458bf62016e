"""Terminal progress for long runs: one redrawn line, silent when not a TTY.

The runs write ``progress.json`` per job as each trial completes (see
:mod:`ctilc_runtime.experiment.jobs`); :class:`RunProgress` polls those files from a
thread, so the worker processes need no channel back to the parent.
"""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import IO, Sequence

__all__ = ["RunProgress"]


class RunProgress:
    """Draw ``[runs] CT 1/1 | ... | ######---- 45%`` on ``stream`` while jobs run.

    Parameters
    ----------
    stream : text stream
        Usually ``sys.stderr`` (only when it is a TTY).
    root : Path
        The runs directory holding ``<job subdir>/progress.json``.
    jobs : sequence of (label, subdir, n_trials)
    """

    def __init__(self, stream: IO[str], root: Path, jobs: Sequence[tuple[str, str, int]], *,
                 period_s: float = 0.25) -> None:
        self._stream, self._root, self._jobs, self._period = stream, Path(root), list(jobs), period_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def _done(self, subdir: str) -> int:
        try:
            return int(json.loads((self._root / subdir / "progress.json").read_text())["trials_completed"])
        except (OSError, ValueError, KeyError):
            return 0

    def line(self) -> str:
        """The current progress line."""
        parts, done, total = [], 0, 0
        for label, subdir, n in self._jobs:
            k = min(self._done(subdir), n)
            done, total = done + k, total + n
            parts.append(f"{label} {k}/{n}")
        frac = done / total if total else 1.0
        bar = "#" * int(20 * frac) + "-" * (20 - int(20 * frac))
        return f"[runs] {' | '.join(parts)} | {bar} {100 * frac:3.0f}%"

    def _loop(self) -> None:
        while not self._stop.wait(self._period):
            self._stream.write("\r" + self.line())
            self._stream.flush()

    def __enter__(self) -> "RunProgress":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self._stream.write("\r" + self.line() + "\n")
        self._stream.flush()
