"""A long computation that a signal can stop: run it in a forked child, wait for it in short polls.

Python runs signal handlers between bytecodes, so SIGINT/SIGTERM wait for a LAPACK call to return; one
eigenvalue problem of the exact robust-stability test at ``delay_samples`` = 50 runs for minutes (reliability review:
``design`` ignored SIGTERM for over 60 s inside one call).  :func:`run_interruptible` forks a child that
computes ``fn(*args, **kwargs)`` and sends the result back through a pipe, while the parent waits in polls
of 0.1 s: a signal is handled at once, the child is killed, and the interrupt propagates as it would have.
The result is the child's, computed by the same code on the same inputs (fork: the same imports and
state), so it does not depend on where it ran.

It calls ``fn`` directly when there is no ``fork`` start method, outside the main thread, or inside a
worker process (as :func:`ilc_analysis.compute.workers.run_tasks`).
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import threading
from typing import Any, Callable

from ilc_analysis.compute.parent_death import die_with_parent
from ilc_analysis.compute.workers import nested_worker

__all__ = ["run_interruptible", "POLL_S"]

#: Longest wait before a signal is handled (s).
POLL_S = 0.1


def _child(conn: Any, parent_pid: int, fn: Callable[..., Any], args: tuple[Any, ...], kwargs: dict[str, Any]) -> None:
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_DFL)           # the parent decides; the child just ends
    die_with_parent(parent_pid)
    try:
        payload = ("ok", fn(*args, **kwargs))
    except BaseException as exc:                     # noqa: BLE001 - sent to the parent, raised there
        payload = ("err", exc)
    try:
        data = pickle.dumps(payload)
    except Exception as exc:                         # noqa: BLE001 - an unpicklable result or exception
        data = pickle.dumps(("err", RuntimeError(f"{type(exc).__name__}: {exc}")))
    conn.send_bytes(data)
    conn.close()


def run_interruptible(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)``, computed in a forked child so that SIGINT/SIGTERM stop it within :data:`POLL_S`.

    Parameters
    ----------
    fn : callable
        The computation (its result and exceptions must be picklable; others come back as RuntimeError).
    *args, **kwargs
        Its arguments.

    Returns
    -------
    Any
        What ``fn`` returned; what it raised is raised here.

    Examples
    --------
    >>> run_interruptible(pow, 2, 10)
    1024
    """
    if "fork" not in multiprocessing.get_all_start_methods() or nested_worker() or \
            threading.current_thread() is not threading.main_thread():
        return fn(*args, **kwargs)
    ctx = multiprocessing.get_context("fork")
    receiver, sender = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(sender, os.getpid(), fn, args, kwargs))   # not a daemon: may fork
    proc.start()
    sender.close()
    try:
        while not receiver.poll(POLL_S):
            if not proc.is_alive() and not receiver.poll(0):
                raise MemoryError(f"the computation's process ended without a result (exit code {proc.exitcode}; "
                                  f"killed, e.g. out of memory)")
        status, value = pickle.loads(receiver.recv_bytes())
    except BaseException:
        proc.kill()
        proc.join()
        raise
    finally:
        receiver.close()
    proc.join()
    if status == "err":
        raise value
    return value
