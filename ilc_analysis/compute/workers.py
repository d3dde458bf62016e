"""Independent analysis tasks in forked worker processes, with a serial fallback.

The analysis of an arm splits into tasks that share nothing (one per joint,
one per ILC type of the coupled condition).  :func:`run_tasks` runs them in
a fork-context :class:`~concurrent.futures.ProcessPoolExecutor` created
after the imports, so the children start with every module loaded, and
returns the results in the order of the tasks: the output does not depend
on the number of workers or on which worker finished first (each task is
the same deterministic computation in either process).

It runs serially when one worker is asked for or only one task is given,
when the platform has no ``fork`` start method, and when the caller is
itself a worker process (``multiprocessing.parent_process()`` is set, or
the process is a daemon): a parallel ``reproduce`` that runs ``analyze`` in
one of its section workers must not multiply its processes.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Sequence

from ilc_analysis.arguments import positive_int

__all__ = ["resolve_workers", "run_tasks", "nested_worker"]


def nested_worker() -> bool:
    """True inside a worker process (a multiprocessing child or a daemon): never fork again from there."""
    return multiprocessing.parent_process() is not None or bool(multiprocessing.current_process().daemon)


def resolve_workers(workers: int | None, n_tasks: int, *, nested: bool = False) -> int:
    """Processes to use for ``n_tasks`` tasks: ``min(workers or os.cpu_count(), n_tasks)``, 1 when nested.

    Parameters
    ----------
    workers : int or None
        Upper bound asked for (``None``: the number of CPUs).
    n_tasks : int
        Number of independent tasks.
    nested : bool, keyword-only
        Allow a pool inside a worker process (for a caller that is the only heavy task of its parent's
        pool, e.g. the report's laws section; the default refuses, so nesting is never implicit).

    Returns
    -------
    int
        At least 1.
    """
    asked = (os.cpu_count() or 1) if workers is None else positive_int("workers", workers)
    daemon = bool(multiprocessing.current_process().daemon)      # a daemon may not have children at all
    if (nested_worker() and (daemon or not nested)) or "fork" not in multiprocessing.get_all_start_methods():
        return 1
    return max(1, min(asked, n_tasks))


def run_tasks(fn: Callable[..., Any], tasks: Sequence[tuple[Any, ...]], *, workers: int | None = None,
              nested: bool = False) -> list[Any]:
    """``[fn(*t) for t in tasks]``, computed by up to ``workers`` forked processes.

    ``fn`` must be a module-level function and its arguments and results
    picklable.  A pool that breaks (a worker killed, e.g. out of memory)
    is not a verdict: the tasks are then computed serially here.  An
    exception raised by a task is raised here as in the serial loop.

    Examples
    --------
    >>> run_tasks(pow, [(2, 3), (3, 2)], workers=1)
    [8, 9]
    """
    n = resolve_workers(workers, len(tasks), nested=nested)
    if n <= 1:
        return [fn(*t) for t in tasks]
    try:
        from ilc_analysis.compute.parent_death import die_with_parent

        with ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("fork"),
                                 initializer=die_with_parent, initargs=(os.getpid(),)) as pool:
            futures = [pool.submit(fn, *t) for t in tasks]
            return [f.result() for f in futures]
    except BrokenProcessPool:
        return [fn(*t) for t in tasks]
