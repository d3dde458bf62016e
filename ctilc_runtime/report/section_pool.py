"""The process pool the report's independent sections run in: how many workers, starting it, ending it.

Used by :mod:`ctilc_runtime.report.build` (module docstring there: which sections run in the pool).
"""

from __future__ import annotations

import os

__all__ = ["section_workers", "start_pool", "stop_pool"]


def section_workers(n_sections: int) -> int:
    """Pool processes for ``n_sections`` pool sections: min(CPU count, sections); ``CTILC_REPORT_WORKERS``
    overrides (1: every section in this process, one after the other)."""
    env = os.environ.get("CTILC_REPORT_WORKERS", "").strip()
    if env:
        from ilc_analysis.arguments import bounded_int

        return bounded_int("CTILC_REPORT_WORKERS", env, 1, 64)
    return max(1, min(os.cpu_count() or 1, n_sections))


def start_pool(workers: int):
    """The pool of forked section workers (spawn where fork is missing), each ending with this process."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    # fork: the workers start with this process's imports and configuration (spawn elsewhere).
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    from ilc_analysis.compute.parent_death import die_with_parent

    return ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context(method), initializer=die_with_parent,
                               initargs=(os.getpid(),))


def stop_pool(pool) -> None:
    """Cancel what has not started and end the workers now (after an interrupt).

    The workers are taken before ``shutdown``, which forgets them (taken after it, none was ended and a
    worker computing a section lived on until the parent exited).  SIGKILL: a worker writes nothing (its
    section comes back to this process), so nothing is lost."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.kill()
    for proc in procs:
        proc.join(timeout=5.0)
