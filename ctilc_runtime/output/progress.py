"""Progress on stderr for long work, drawn by ``tqdm``; silent unless stderr is a TTY or progress is forced.

* :func:`enabled` decides: ``--progress`` / ``--no-progress`` when given,
  else whether the stream is a TTY.  JSON on stdout is never touched.
* :class:`Activity` shows the command and its elapsed time while work
  without countable steps runs (refreshed from a thread).
* :class:`Steps` counts named steps (the sections of ``reproduce``).
* :class:`RunProgress` counts the completed trials of the runs: the jobs
  write ``progress.json`` as each trial completes (see
  :mod:`ctilc_runtime.experiment.jobs`); a thread polls those files, so
  the worker processes need no channel back to the parent.

``tqdm`` is a declared dependency; when it is missing all three draw
nothing, and a forced ``--progress`` writes one line saying what to install.
"""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import IO, Any, Sequence

__all__ = ["enabled", "Activity", "Steps", "RunProgress", "MISSING_TQDM"]

MISSING_TQDM = "progress needs the tqdm package: pip install 'tqdm>=4'"


def _tqdm() -> Any | None:
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm


def enabled(stream: IO[str], forced: bool | None = None) -> bool:
    """Draw progress on ``stream``: ``forced`` when not None, else only on a TTY."""
    if forced is not None:
        return bool(forced)
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


def _bar(stream: IO[str], on: bool, forced: bool | None, **kwargs: Any) -> Any | None:
    if not on:
        return None
    tqdm = _tqdm()
    if tqdm is None:
        if forced:
            stream.write(f"note: {MISSING_TQDM}\n")
        return None
    return tqdm(file=stream, dynamic_ncols=True, leave=True, **kwargs)


class _Ticking:
    """Refresh a tqdm bar from a thread (elapsed time keeps moving while the main thread computes)."""

    def __init__(self, bar: Any | None, period_s: float, poll: Any = None) -> None:
        self.bar, self._period, self._poll = bar, period_s, poll
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def _loop(self) -> None:
        while not self._stop.wait(self._period):
            if self._poll is not None:
                self._poll()
            self.bar.refresh()

    def start(self) -> None:
        if self.bar is not None:
            self._thread.start()

    def stop(self) -> None:
        if self.bar is not None:
            self._stop.set()
            self._thread.join()
            if self._poll is not None:
                self._poll()
            self.bar.close()


class Activity:
    """``ctilc region: 00:12`` on ``stream`` while the block runs (work without countable steps).

    Parameters
    ----------
    stream : text stream
        Usually ``sys.stderr``.
    label : str
        What is running.
    forced : bool or None, keyword-only
        ``--progress`` (True) / ``--no-progress`` (False); None: only on a TTY.
    """

    def __init__(self, stream: IO[str], label: str, *, forced: bool | None = None, period_s: float = 0.5) -> None:
        bar = _bar(stream, enabled(stream, forced), forced, desc=label, total=None,
                   bar_format="{desc}: running, {elapsed} elapsed")
        self._ticking = _Ticking(bar, period_s)

    def __enter__(self) -> "Activity":
        self._ticking.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._ticking.stop()


class Steps:
    """A bar over named steps: ``reproduce: 2/5 [dob]``.

    Parameters
    ----------
    stream : text stream
    label : str
    names : sequence of str
        The steps, in order; :meth:`start` names the one beginning.
    forced : bool or None, keyword-only
    """

    def __init__(self, stream: IO[str], label: str, names: Sequence[str], *, forced: bool | None = None,
                 period_s: float = 0.5) -> None:
        self._names = list(names)
        self._started = 0
        bar = _bar(stream, enabled(stream, forced), forced, desc=label, total=len(self._names), unit="step",
                   bar_format="{desc}: {n_fmt}/{total_fmt} {postfix} |{bar}| {elapsed}")
        self._ticking = _Ticking(bar, period_s)

    def start(self, name: str) -> None:
        """Step ``name`` begins (the previous one is complete)."""
        bar = self._ticking.bar
        if bar is None:
            return
        if self._started:
            bar.update(1)
        self._started += 1
        bar.set_postfix_str(f"[{name}]", refresh=True)

    def __enter__(self) -> "Steps":
        self._ticking.start()
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        bar = self._ticking.bar
        if bar is not None and exc_type is None and self._started:
            bar.update(1)
        self._ticking.stop()


class RunProgress:
    """A bar over the trials of the runs' jobs (``runs: CT 1/1 | ... |####| 45%``).

    Parameters
    ----------
    stream : text stream
        Usually ``sys.stderr``.
    root : Path
        The runs directory holding ``<job subdir>/progress.json``.
    jobs : sequence of (label, subdir, n_trials)
    forced : bool or None, keyword-only
        ``--progress`` / ``--no-progress``; None: only on a TTY.
    """

    def __init__(self, stream: IO[str], root: Path, jobs: Sequence[tuple[str, str, int]], *,
                 forced: bool | None = None, period_s: float = 0.25) -> None:
        self._root, self._jobs = Path(root), list(jobs)
        bar = _bar(stream, enabled(stream, forced), forced, desc="runs", total=sum(n for _l, _s, n in self._jobs),
                   unit="trial")
        self._ticking = _Ticking(bar, period_s, poll=self._poll)

    def _done(self, subdir: str) -> int:
        try:
            return int(json.loads((self._root / subdir / "progress.json").read_text())["trials_completed"])
        except (OSError, ValueError, KeyError, TypeError):
            return 0

    def counts(self) -> list[tuple[str, int, int]]:
        """(label, trials completed, trials) per job, from the jobs' progress files."""
        return [(label, min(self._done(subdir), n), n) for label, subdir, n in self._jobs]

    def line(self) -> str:
        """The per-job part of the progress line."""
        return " | ".join(f"{label} {k}/{n}" for label, k, n in self.counts())

    def _poll(self) -> None:
        bar = self._ticking.bar
        done = sum(k for _l, k, _n in self.counts())
        if done > bar.n:
            bar.update(done - bar.n)
        bar.set_postfix_str(self.line(), refresh=False)

    def __enter__(self) -> "RunProgress":
        self._ticking.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._ticking.stop()
