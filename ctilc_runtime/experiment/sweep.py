"""Sweeps: evaluate a spec's points on an executor, shrink the failures, write the results.

Executors
---------
``"local"`` runs batches of points in worker processes
(:class:`concurrent.futures.ProcessPoolExecutor`, ``spawn`` context);
``workers=0`` evaluates in the calling process.  ``"dask"`` submits the
same batches to a ``dask.distributed`` cluster: the scheduler at
``scheduler`` (every worker must have ctilc installed), or a
``LocalCluster`` of ``workers`` single-threaded processes on 127.0.0.1.
Batches are fixed by the spec (:data:`BATCH_SIZE` points, in sweep order),
not by the executor, and every verdict is deterministic, so both executors
return the same points, bit for bit.

Worker processes run with single-threaded BLAS (``OPENBLAS_NUM_THREADS=1``
and friends, set before they start; dask's nannies do the same by
default): every matrix here is at most a few dozen states, and a
multi-threaded BLAS makes the per-point cost about five times larger on a
loaded two-core machine.

Shrinking
---------
Failing points are grouped by the set of checks they fail (their
*signature*).  For each signature (the most frequent first, at most
``spec.max_counterexamples``) the simplest failing point is shrunk,
hypothesis-style: knobs are reset to their defaults or moved to rounder
values (fewer significant digits, powers of ten, integers, halfway towards
the default in log scale) as long as the point keeps failing with exactly
the same signature.  A point is simpler when it has fewer non-default
knobs, then fewer significant digits in its values, then values closer
to the defaults.  Shrinking may leave the swept ranges: it answers "which
knobs are needed for this failure".  Failing points are listed first,
simplest first, each pointing to its counterexample (``shrunk_to``).

Outputs
-------
``DIR/points.parquet`` (pyarrow, the ``parquet`` extra) or
``DIR/points.csv`` (flattened columns: ``Gr.minimum_phase``, ...),
``DIR/summary.json`` and ``DIR/map_<x>__<y>.png`` region maps, written by
:func:`ctilc_runtime.report.sweep_section.write_outputs` (plotting lives in the report).
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from ilc_analysis.arguments import deprecated_alias
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.config.sweep_spec import KNOBS, Defaults, SweepSpec, resolve
from ilc_analysis.verdicts.operating_point import CHECKS, evaluate_point, evaluate_points

__all__ = ["EXECUTORS", "BATCH_SIZE", "SHRINK_BUDGET", "SweepResult", "run_sweep", "evaluate_batch",
           "shrink_point", "complexity", "flatten", "RegionCells", "region_cells", "table_bytes"]

EXECUTORS = ("local", "dask")
#: Points per task (fixed, so that every executor computes the same batches).
BATCH_SIZE = 64
#: Largest number of verdict evaluations spent shrinking one failing point.
SHRINK_BUDGET = 200
#: Seconds to wait for a dask scheduler.
DASK_CONNECT_TIMEOUT_S = 30
_SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
Mapper = Callable[..., list]


# --------------------------------------------------------------- workers
def evaluate_batch(defaults: Defaults, batch: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Nested verdict dicts of a batch of knob settings (the task every executor runs)."""
    return [v.to_dict() for v in evaluate_points([resolve(k, defaults) for k in batch])]


@contextlib.contextmanager
def _environment(values: Mapping[str, str]) -> Iterator[None]:
    """Set environment variables for child processes started inside the block, then restore them."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def _local(workers: int) -> Iterator[Mapper]:
    if workers == 0:
        yield lambda fn, *its: [fn(*args) for args in zip(*its)]
        return
    from ilc_analysis.compute.parent_death import die_with_parent

    with _environment(_SINGLE_THREAD_ENV), ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context("spawn"), initializer=die_with_parent,
            initargs=(os.getpid(),)) as pool:
        yield lambda fn, *its: list(pool.map(fn, *its))


@contextlib.contextmanager
def _dask(workers: int, scheduler: str | None) -> Iterator[Mapper]:
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InvalidParameter("executor: expected dask.distributed for --executor dask "
                               "(pip install 'ctilc[dask]'), got it not installed") from None
    cluster = client = None
    try:
        if scheduler is None:
            # workers log only what ends them: a cancelled task after an interrupt is no news (issue 27)
            with _environment({"DASK_LOGGING__DISTRIBUTED": "critical"}):
                cluster = LocalCluster(n_workers=max(workers, 1), threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
        client = Client(cluster if cluster is not None else scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
    except (OSError, ValueError) as exc:
        if cluster is not None:
            cluster.close()
        raise InvalidParameter(f"scheduler: expected a reachable dask scheduler, got {scheduler!r} ({exc})") from None
    except KeyboardInterrupt:           # interrupted while the cluster starts
        _quiet_dask()
        _close_quietly(client, cluster)
        raise
    try:
        yield lambda fn, *its: client.gather(client.map(fn, *its, pure=False))
    except KeyboardInterrupt:
        _quiet_dask()                   # the interrupt is the command's one line, not ~24 lines of dask teardown
        _close_quietly(client, cluster)
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _close_quietly(client: Any, cluster: Any) -> None:
    """Close an interrupted client and cluster (also one half started), swallowing teardown errors, and keep
    distributed's exit hook from closing them a second time (it printed a traceback at exit)."""
    try:
        from distributed.deploy.spec import SpecCluster
    except ImportError:                 # pragma: no cover - dask is installed when this runs
        SpecCluster = None               # noqa: N806
    clusters = [cluster] + (list(SpecCluster._instances) if SpecCluster is not None else [])   # noqa: SLF001
    for obj in [client] + [c for c in dict.fromkeys(clusters) if c is not None]:
        if obj is None:
            continue
        try:
            obj.close(timeout=10)
        except BaseException:           # noqa: BLE001 - the command is ending on the interrupt anyway
            pass
        if SpecCluster is not None:
            SpecCluster._instances.discard(obj)      # noqa: SLF001 - the atexit hook iterates it


def _quiet_dask() -> None:
    """Silence the loggers an interrupted dask client and cluster write to while they are torn down
    (cancelled tasks, "Task exception was never retrieved"; reliability review)."""
    import logging

    for name in ("distributed", "asyncio", "tornado", "bokeh"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def _mapper(executor: str, workers: int, scheduler: str | None) -> contextlib.AbstractContextManager[Mapper]:
    if executor not in EXECUTORS:
        raise InvalidParameter(f"executor: expected one of {list(EXECUTORS)}, got {executor!r}")
    if scheduler is not None and executor != "dask":
        raise InvalidParameter(f"scheduler: expected only with --executor dask, got {scheduler!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise InvalidParameter(f"workers: expected an integer >= 0, got {workers!r}")
    return _dask(workers, scheduler) if executor == "dask" else _local(workers)


# -------------------------------------------------------------- shrinking
def _sig_digits(x: float) -> int:
    """Significant decimal digits of the shortest repr of ``x`` (12 at most)."""
    mantissa = f"{x:.12e}".split("e")[0].replace(".", "").replace("-", "").rstrip("0")
    return max(len(mantissa), 1)


def complexity(knobs: Mapping[str, Any], defaults: Defaults) -> tuple[int, int, float]:
    """(non-default knobs, significant digits, distance to the defaults): smaller is simpler.

    Distances are |log(value / default)| for floats and |value - default|
    for integers; bools and strings count only as a non-default knob.
    """
    digits, distance, count = 0, 0.0, 0
    for key, value in knobs.items():
        default = defaults.knob(key)
        if value == default:
            continue
        count += 1
        kind = KNOBS[key].kind
        if kind == "float":
            digits += _sig_digits(value)
            distance += abs(math.log(value / default))
        elif kind == "int":
            digits += len(str(abs(value)))
            distance += abs(value - default)
    return count, digits, distance


def _float_candidates(value: float, default: float) -> list[float]:
    out = [default]
    out += [float(f"{value:.{k}g}") for k in (1, 2, 3)]
    out.append(10.0 ** round(math.log10(value)))
    mid = math.sqrt(value * default)
    out += [float(f"{mid:.1g}"), float(f"{mid:.2g}")]
    if value >= 1.0:
        out.append(float(round(value)))
    return [c for c in dict.fromkeys(out) if c > 0 and math.isfinite(c) and c != value]


def _candidates(key: str, value: Any, default: Any) -> list[Any]:
    knob = KNOBS[key]
    if knob.kind == "float":
        return _float_candidates(float(value), float(default))
    if knob.kind == "int":
        step = 1 if default > value else -1
        out = [default, (value + default) // 2, value + step]
        return [c for c in dict.fromkeys(out) if knob.low <= c <= knob.high and c != value]
    return [default] if value != default else []


def _signature(knobs: Mapping[str, Any], defaults: Defaults) -> tuple[str, ...] | None:
    try:
        return evaluate_point(resolve(knobs, defaults)).failed
    except InvalidParameter:         # a candidate outside the knobs' domain
        return None


def shrink_point(defaults: Defaults, knobs: Mapping[str, Any], *, budget: int = SHRINK_BUDGET) -> dict[str, Any]:
    """Shrink a failing point towards the simplest one failing the same checks.

    Parameters
    ----------
    defaults : Defaults
    knobs : mapping
        The failing point's swept values.
    budget : int, keyword-only
        Largest number of verdict evaluations.

    Returns
    -------
    dict
        ``knobs`` (the non-default knobs left), ``failed``, ``evaluations``
        and ``point`` (the shrunk point's nested verdicts).
    """
    current = {k: v for k, v in knobs.items() if v != defaults.knob(k)}
    target = _signature(current, defaults)
    evals, improved = 1, bool(target)
    while improved and evals < budget:
        improved = False
        for key in list(current):
            trials = [(complexity(_with(current, key, c, defaults), defaults), c)
                      for c in _candidates(key, current[key], defaults.knob(key))]
            for score, cand in sorted(trials, key=lambda t: t[0]):
                if score >= complexity(current, defaults) or evals >= budget:
                    break
                trial = _with(current, key, cand, defaults)
                evals += 1
                if _signature(trial, defaults) == target:
                    current, improved = trial, True
                    break
    point = evaluate_point(resolve(current, defaults)).to_dict()
    return {"knobs": current, "failed": list(target or ()), "evaluations": evals, "point": point}


def _with(knobs: Mapping[str, Any], key: str, value: Any, defaults: Defaults) -> dict[str, Any]:
    out = dict(knobs)
    if value == defaults.knob(key):
        out.pop(key)
    else:
        out[key] = value
    return out


def _shrink_all(spec: SweepSpec, knobs: list[dict[str, Any]], points: list[dict[str, Any]],
                pmap: Mapper) -> list[dict[str, Any]]:
    groups: dict[tuple[str, ...], list[int]] = {}
    for i, p in enumerate(points):
        if not p["passes"]:
            groups.setdefault(tuple(p["failed"]), []).append(i)
    order = sorted(groups, key=lambda s: (-len(groups[s]), groups[s][0]))[:spec.max_counterexamples]
    starts = [min(groups[s], key=lambda i: (complexity(knobs[i], spec.defaults), i)) for s in order]
    shrunk = pmap(shrink_point, [spec.defaults] * len(starts), [knobs[i] for i in starts])
    out = []
    for sig, start, res in zip(order, starts, shrunk):
        out.append({"knobs": res["knobs"], "failed": res["failed"], "n_points": len(groups[sig]),
                    "shrunk_from": start, "evaluations": res["evaluations"],
                    "point": res["point"]})
    out.sort(key=lambda c: (complexity(c["knobs"], spec.defaults), -c["n_points"]))
    return out


# ----------------------------------------------------------------- result
@dataclass(frozen=True)
class SweepResult:
    """Every point of a sweep with its verdicts, and the shrunk counterexamples.

    Attributes
    ----------
    spec : SweepSpec
    points : tuple of dict
        Nested verdict dicts in sweep order; ``index`` is the sweep index
        and ``shrunk_to`` the counterexample of a failing point (or None).
    counterexamples : tuple of dict
        Shrunk failures, simplest first: ``knobs`` (non-default knobs),
        ``failed``, ``n_points`` (how many points fail that way),
        ``shrunk_from`` (sweep index), ``evaluations``, ``point``.
    executor : str
    workers : int or None
        Worker processes started for the sweep (None: an external dask scheduler's).
    """

    spec: SweepSpec
    points: tuple[dict[str, Any], ...]
    counterexamples: tuple[dict[str, Any], ...]
    executor: str
    workers: int | None

    @property
    def all_hold(self) -> bool:
        """Every check holds at every point."""
        return all(p["passes"] for p in self.points)

    all_pass = deprecated_alias("all_pass", "all_hold")

    def ordered(self) -> list[dict[str, Any]]:
        """Failing points first (simplest first), then the passing ones in sweep order."""
        failing = [p for p in self.points if not p["passes"]]
        failing.sort(key=lambda p: (complexity(p["knobs"], self.spec.defaults), p["index"]))
        return failing + [p for p in self.points if p["passes"]]

    def summary(self) -> dict[str, Any]:
        """Counts per check, the counterexamples and the spec as understood."""
        n_fail = sum(not p["passes"] for p in self.points)
        return {"kind": self.spec.kind, "joint": self.spec.defaults.joint, "n_points": len(self.points),
                "n_pass": len(self.points) - n_fail, "n_fail": n_fail, "all_pass": n_fail == 0,
                "failures": {c: sum(c in p["failed"] for p in self.points) for c in CHECKS},
                "swept": list(self.spec.keys), "counterexamples": list(self.counterexamples),
                "executor": self.executor, "workers": self.workers, "spec": self.spec.to_dict()}

    def to_dict(self) -> dict[str, Any]:
        """``{"points": [...failing first...], "summary": {...}}`` (the ``--json`` contract)."""
        return {"points": self.ordered(), "summary": self.summary()}


def run_sweep(spec: SweepSpec, *, executor: str = "local", workers: int | None = None,
              scheduler: str | None = None) -> SweepResult:
    """Evaluate every point of ``spec`` and shrink its failures.

    Parameters
    ----------
    spec : SweepSpec
    executor : {"local", "dask"}, keyword-only
    workers : int, keyword-only
        Worker processes (default: the CPU count; 0: in this process, local only).
    scheduler : str, keyword-only
        Address of a dask scheduler (dask only; default: a LocalCluster).

    Returns
    -------
    SweepResult
    """
    n_workers = (os.cpu_count() or 1) if workers is None else workers
    knobs = spec.points()
    batches = [knobs[i:i + BATCH_SIZE] for i in range(0, len(knobs), BATCH_SIZE)]
    with _mapper(executor, n_workers, scheduler) as pmap:
        done = pmap(evaluate_batch, [spec.defaults] * len(batches), batches)
        points = [{"index": i, "knobs": knobs[i], **p} for i, p in enumerate(q for batch in done for q in batch)]
        shrunk = _shrink_all(spec, knobs, points, pmap) if spec.shrink else []
    by_signature = {tuple(c["failed"]): j for j, c in enumerate(shrunk)}
    for p in points:
        p["shrunk_to"] = None if p["passes"] else by_signature.get(tuple(p["failed"]))
    return SweepResult(spec, tuple(points), tuple(shrunk), executor, None if scheduler else n_workers)


# ---------------------------------------------------------------- outputs
def flatten(point: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested point dict as flat columns (``ilc.sampled.hinf``); zero lists dropped, ``failed`` joined by ';'."""
    out: dict[str, Any] = {}
    for key, value in point.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "."))
        elif key == "failed":
            out[name] = ";".join(value)
        elif not isinstance(value, list):
            out[name] = value
    return out


def table_bytes(rows: list[dict[str, Any]]) -> tuple[str, bytes]:
    """(file name, content): parquet when pyarrow is importable, CSV otherwise."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["index"], lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: ("" if v is None else repr(v) if isinstance(v, float) else v) for k, v in r.items()}
                         for r in rows)
        return "points.csv", buf.getvalue().encode("utf-8")
    sink = io.BytesIO()
    pq.write_table(pa.Table.from_pylist(rows), sink)
    return "points.parquet", sink.getvalue()


@dataclass(frozen=True)
class RegionCells:
    """Pass fraction of a sweep over two axes.

    Attributes
    ----------
    x_key, y_key : str
    x_values, y_values : tuple
        Distinct values, sorted.
    pass_fraction : ndarray, shape (len(y_values), len(x_values))
        Fraction of the points in each cell that pass (NaN: no point).
    counts : ndarray of int, same shape
    """

    x_key: str
    y_key: str
    x_values: tuple
    y_values: tuple
    pass_fraction: np.ndarray
    counts: np.ndarray


def region_cells(points: Sequence[Mapping[str, Any]], x_key: str, y_key: str) -> RegionCells:
    """Aggregate the points of a grid over (``x_key``, ``y_key``): the pass fraction per cell."""
    xs = tuple(sorted({p["knobs"][x_key] for p in points}, key=_order_key))
    ys = tuple(sorted({p["knobs"][y_key] for p in points}, key=_order_key))
    xi, yi = {v: i for i, v in enumerate(xs)}, {v: i for i, v in enumerate(ys)}
    passed = np.zeros((len(ys), len(xs)))
    counts = np.zeros((len(ys), len(xs)), dtype=int)
    for p in points:
        cell = (yi[p["knobs"][y_key]], xi[p["knobs"][x_key]])
        counts[cell] += 1
        passed[cell] += bool(p["passes"])
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(counts > 0, passed / np.maximum(counts, 1), np.nan)
    return RegionCells(x_key, y_key, xs, ys, frac, counts)


def _order_key(v: Any) -> tuple:
    return (0, float(v), "") if isinstance(v, (int, float)) else (1, 0.0, str(v))
