"""Validation campaigns: how often the analysis' prediction holds on the arm, over many randomized plants.

Each point of a :class:`~ctilc_runtime.experiment.campaign_spec.CampaignSpec`
is one plant of the arm (the spec's knobs applied as ``--set`` overrides)
and gets, in one task:

* the analysis verdicts for that plant (:func:`ilc_analysis.analysis.analyze`
  with the plant set :func:`~ctilc_runtime.experiment.arm_plants.arm_plant_set`
  of that arm: per joint the ILC condition of both types, and the coupled
  six-joint condition);
* a short validated run (:func:`~ctilc_runtime.experiment.run.run_experiment`
  with ``workers=0``: the points, not the configurations, run in parallel),
  recorded per ILC type and joint: predicted and measured contraction,
  converged RMS predicted / measured / floor, the
  ``validated``/``refuted``/``inconclusive`` verdict of
  :func:`~ctilc_runtime.experiment.validation.verdict_of`.  A run that
  diverges (``SimulationDiverged``/``ILCDiverged``) is recorded as
  ``diverged`` with every joint of both types ``refuted`` (which ILC diverged
  is not kept: failing closed, both predictions count as missed).

Records are flat (one column per knob ``knob.<key>``, per type and joint
``<kind>.j<i>.<figure>``) and deterministic: every point is seeded by its
knobs (``experiment.seed``), so the local and the dask executor give the
same records, bit for bit, except the ``wall_s.*`` columns (measured time),
as long as the points run in worker processes (``workers >= 1``, or any dask
worker): those run single-threaded BLAS.  ``workers=0`` evaluates in the
calling process with its BLAS threading; a multi-threaded OpenBLAS moves
the coupled certified bound ``<kind>.coupled_hinf_upper`` by ~4e-12
(measured on the paper's arm), so in-process records are not guaranteed to
be bit-identical to the workers'.

Executors and streaming
-----------------------
Points are evaluated by :func:`ctilc_runtime.experiment.sweep._mapper`
(local ProcessPool or dask, as for sweeps) in chunks of ``2 * workers``
points; after each chunk its records are written to
``DIR/points/part-NNNNN.parquet`` (atomically: a temporary file fsynced and
renamed, numbered after the highest part present).  A crash, a kill or
Ctrl-C at any instant keeps every finished chunk.  Rerunning the same spec
with the same ``--out`` resumes: the part files are read in place (never
moved aside: reliability review, a resume killed during its spec check lost them
all), records whose ``spec_hash`` and knobs match are kept and only the
missing points run.  A part file that cannot be read is named in
``damaged_parts`` (and a note), kept as it is, and its points are run
again; one holding another spec's records makes the folder refused (use
another ``--out``).  The CLI locks ``--out`` for the run
(:mod:`ctilc_runtime.output.folder_lock`), so two campaigns never append to
one folder.

Summary and shrinking
---------------------
Per joint and type, the fraction of the finished points validated /
refuted / inconclusive; ``false_holds``: points where the analysis says
"holds" for a type (its per-joint and coupled conditions) and the run of
that type diverged or missed its predicted converged error on some joint.
Failing points (any joint refuted, or diverged) are grouped by signature
(which type/joint pairs are refuted); the simplest point of each group
(at most ``max_counterexamples``) is shrunk as the analysis sweep does
(:mod:`ctilc_runtime.experiment.sweep`): knobs reset to the base
configuration's value or moved to rounder values / halfway to it, as long
as the run fails with the same signature, within ``shrink_budget`` runs.
"""

from __future__ import annotations

import io
import math
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ilc_analysis.exceptions import InvalidParameter, SimulationDiverged
from ilc_analysis.prediction.model_figures import MODELS

from ctilc_runtime.output.atomic import write_bytes, write_json
from ctilc_runtime.output.manifest import PREVIOUS_NAME
from ctilc_runtime.experiment.campaign_spec import CampaignSpec, Knob
from ctilc_runtime.experiment.sweep import _mapper, _sig_digits

__all__ = ["KINDS", "VERDICTS", "CampaignResult", "PartScan", "evaluate_point", "run_point", "run_campaign",
           "read_records", "scan_parts", "shrink_failure", "signature", "knob_defaults", "summarize"]

KINDS = ("control", "command")
VERDICTS = ("validated", "refuted", "inconclusive")
_PER_JOINT = ("contraction_predicted", "contraction_measured", "contraction_tolerance", "converged_rms_predicted_deg",
              "converged_rms_measured_deg", "floor_rms_deg", "model_error_one_step")
_NAN = float("nan")
#: Per model, type and joint (``<kind>.j<i>.<model>_<figure>``; issue 24).
_PER_MODEL = ("contraction_predicted", "model_error_one_step", "verdict")


# ----------------------------------------------------------------- one point
def _analysis_record(config: Any) -> dict[str, Any]:
    from ilc_analysis.analysis import analyze

    from ctilc_runtime.experiment.arm_plants import arm_plant_set

    result = analyze(config, plant_set=arm_plant_set(config))
    rec: dict[str, Any] = {"analysis.holds": bool(result.holds)}
    for kind in KINDS:
        coupled = None if result.coupled is None else result.coupled.get(kind)
        tr = (result.transient or {}).get(kind)
        rec[f"{kind}.coupled_hinf_upper"] = _NAN if coupled is None else float(coupled.hinf_upper)
        rec[f"{kind}.coupled_converges"] = bool(coupled is None or (tr is not None and tr.converges))
        rec[f"{kind}.coupled_monotone_from_trial"] = (
            _NAN if tr is None or tr.monotone_from_trial is None else float(tr.monotone_from_trial))
        joints_hold = True
        for j in result.joints:
            v = j.ilc[kind]
            rec[f"{kind}.j{j.joint}.analysis_holds"] = bool(j.holds and v.holds)
            rec[f"{kind}.j{j.joint}.hinf_upper"] = float(v.sampled.hinf_upper)
            joints_hold &= bool(j.holds and v.holds)
        # the coupled arm's deciding verdict is ``converges`` (issue 24; ``coupled_hinf_upper`` < 1 is monotone)
        rec[f"{kind}.holds"] = bool(joints_hold and rec[f"{kind}.coupled_converges"])
    return rec


def run_point(spec: CampaignSpec, knobs: Mapping[str, Any]) -> dict[str, Any]:
    """The validated run of one point: per type and joint its figures and verdict (module docstring)."""
    from ctilc_runtime.experiment.runtime_config import run_settings
    from ctilc_runtime.experiment.run import run_experiment

    settings = run_settings(spec.load(knobs))
    n = settings.n_joints
    rec: dict[str, Any] = {"diverged": False, "diverged_reason": ""}
    try:
        result = run_experiment(settings, workers=0)
    except SimulationDiverged as exc:
        rec.update(diverged=True, diverged_reason=" ".join(str(exc).split())[:300])
        for kind in KINDS:
            for i in range(1, n + 1):
                rec.update({f"{kind}.j{i}.{k}": _NAN for k in _PER_JOINT + ("converged_over_floor",)})
                rec.update({f"{kind}.j{i}.converged_ok": False, f"{kind}.j{i}.verdict": "refuted"})
                rec.update({f"{kind}.j{i}.{m}_{k}": "refuted" if k == "verdict" else _NAN
                            for m in MODELS for k in _PER_MODEL})
            rec[f"{kind}.model"] = ""
        return rec
    for c in result.configurations.values():
        if c.validation is None:
            continue
        for jv in c.validation.joints:
            pre = f"{c.validation.kind}.j{jv.joint}."
            rec.update({pre + k: float(getattr(jv, k)) for k in _PER_JOINT})
            rec[pre + "converged_over_floor"] = float(jv.converged_rms_measured_deg / max(jv.floor_rms_deg, 1e-300))
            rec[pre + "converged_ok"] = bool(jv.converged_ok)
            rec[pre + "verdict"] = jv.verdict
            rec[f"{c.validation.kind}.model"] = jv.model
            for m in MODELS:                      # a model the run lacks: NaN and "inconclusive"
                fig = jv.models.get(m, {})
                rec.update({f"{pre}{m}_{k}": fig.get(k, "inconclusive" if k == "verdict" else _NAN)
                            for k in _PER_MODEL})
    return rec


def _import_point_modules() -> None:
    """Import what a point runs (a no-op after the first point of a process)."""
    import ilc_analysis.analysis  # noqa: F401
    import ctilc_runtime.experiment.arm_plants  # noqa: F401
    import ctilc_runtime.experiment.run  # noqa: F401


def evaluate_point(spec: CampaignSpec, index: int, knobs: Mapping[str, Any]) -> dict[str, Any]:
    """One campaign point (the task every executor runs): analysis verdicts + validated run, as a flat record.

    ``wall_s.analysis`` and ``wall_s.run`` time the point itself: the modules
    it needs are imported first, outside them (once per worker process: the
    executor's start-up, not a point's cost).
    """
    _import_point_modules()
    t0 = time.perf_counter()
    config = spec.load(knobs)
    rec: dict[str, Any] = {"index": int(index), "spec_hash": spec.spec_hash()}
    rec.update({f"knob.{k}": v for k, v in knobs.items()})
    rec.update(_analysis_record(config))
    t1 = time.perf_counter()
    rec.update(run_point(spec, knobs))
    rec["wall_s.analysis"] = t1 - t0
    rec["wall_s.run"] = time.perf_counter() - t1
    return rec


def signature(rec: Mapping[str, Any], n_joints: int) -> tuple[str, ...]:
    """Which (type, joint) predictions a record refutes, plus ``diverged`` (empty: the point does not fail)."""
    sig = tuple(f"{kind}:J{i}" for kind in KINDS for i in range(1, n_joints + 1)
                if rec.get(f"{kind}.j{i}.verdict") == "refuted")
    return sig + (("diverged",) if rec.get("diverged") else ())


def n_joints_of(rec: Mapping[str, Any]) -> int:
    """Number of joints a record covers."""
    return sum(1 for k in rec if k.startswith("control.j") and k.endswith(".verdict"))


# ---------------------------------------------------------------- shrinking
def knob_defaults(spec: CampaignSpec) -> dict[str, Any]:
    """The base configuration's value of every knob (None when it is not one scalar, e.g. unequal per-joint values)."""
    base = spec.load({})
    out: dict[str, Any] = {}
    for k in spec.knobs:
        v = base.get(k.key)
        if isinstance(v, (tuple, list)):
            v = v[0] if len(set(v)) == 1 else None
        out[k.key] = v
    return out


def _complexity(knobs: Mapping[str, Any], spec: CampaignSpec, defaults: Mapping[str, Any]) -> tuple[int, int, float]:
    """(knobs set, significant digits, distance to the base / knob width): smaller is simpler."""
    widths = {k.key: k.width for k in spec.knobs}
    count, digits, dist = 0, 0, 0.0
    for key, v in knobs.items():
        d = defaults.get(key)
        count += 1
        digits += _sig_digits(float(v)) if isinstance(v, float) else len(str(abs(int(v))))
        dist += 1.0 if d is None else abs(float(v) - float(d)) / widths[key]
    return count, digits, dist


def _candidates(knob: Knob, value: Any, default: Any) -> list[Any]:
    """Simpler values of one knob; ``None`` stands for "the base configuration's value" (drop the override)."""
    out: list[Any] = [None]
    if knob.is_int:
        if default is not None:
            out += [int((value + int(default)) // 2), value + (1 if default > value else -1)]
    else:
        v = float(value)
        out += [float(f"{v:.1g}"), float(f"{v:.2g}")]
        if default is not None:
            out.append(float(f"{(v + float(default)) / 2:.2g}"))
    return [c for c in dict.fromkeys(out) if c is None or (c != value and math.isfinite(c))]


def _fails_like(spec: CampaignSpec, knobs: Mapping[str, Any], target: tuple[str, ...], n: int) -> bool:
    try:
        return signature(run_point(spec, knobs), n) == target
    except InvalidParameter:                     # a candidate outside the configuration's domain
        return False


def shrink_failure(spec: CampaignSpec, knobs: Mapping[str, Any], target: Sequence[str], n_joints: int) -> dict[str, Any]:
    """Shrink a failing point towards the simplest one failing with the same ``target`` signature.

    Returns ``{"knobs", "failed", "evaluations"}``: the knobs still set
    (the others at the base configuration's values) and the runs spent.
    """
    defaults = knob_defaults(spec)
    by_key = {k.key: k for k in spec.knobs}
    current = {k: v for k, v in knobs.items() if v != defaults.get(k)}
    target, evals, improved = tuple(target), 0, True
    while improved and evals < spec.shrink_budget:
        improved = False
        for key in list(current):
            trials = []
            for c in _candidates(by_key[key], current[key], defaults.get(key)):
                trial = {k: v for k, v in current.items() if k != key} if c is None else {**current, key: c}
                trials.append((_complexity(trial, spec, defaults), trial))
            for score, trial in sorted(trials, key=lambda t: t[0]):
                if score >= _complexity(current, spec, defaults) or evals >= spec.shrink_budget:
                    break
                evals += 1
                if _fails_like(spec, trial, target, n_joints):
                    current, improved = trial, True
                    break
    return {"knobs": current, "failed": list(target), "evaluations": evals}


# ------------------------------------------------------------------ storage
def _to_parquet(records: Sequence[Mapping[str, Any]]) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(pa.Table.from_pylist(list(records)), buf)
    return buf.getvalue()


_PART = re.compile(r"part-(\d{5,})\.parquet")


def _parts(folder: Path) -> list[Path]:
    """``folder/points/part-*.parquet`` in part order."""
    points = folder / "points"
    if not points.is_dir():
        return []
    found = [p for p in points.iterdir() if _PART.fullmatch(p.name)]
    return sorted(found, key=lambda p: int(_PART.fullmatch(p.name).group(1)))


@dataclass(frozen=True)
class PartScan:
    """What a campaign folder holds for a spec.

    Attributes
    ----------
    records : dict
        Finished records of the spec by point index.
    damaged : tuple of (str, str)
        (part file, why it cannot be read): kept in place, its points run again.
    foreign : tuple of (str, str)
        (part file, spec_hash) of records of another spec.
    legacy : bool
        Records came from ``.ctilc-previous`` (where an earlier version moved the parts aside).
    next_part : int
        Number of the next part file (after the highest present, damaged ones included).
    """

    records: dict[int, dict[str, Any]]
    damaged: tuple[tuple[str, str], ...]
    foreign: tuple[tuple[str, str], ...]
    legacy: bool
    next_part: int


def _read_part(path: Path) -> list[dict[str, Any]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from ctilc_runtime.output.files import read_regular

    raw = read_regular(path, what="--out", max_bytes=1 << 30)
    rows = pq.read_table(pa.BufferReader(raw)).to_pylist()
    if any(not isinstance(r.get("index"), int) or not isinstance(r.get("spec_hash"), str) for r in rows):
        raise ValueError("a row without an integer index or a spec_hash")
    return rows


def scan_parts(folder: str | Path, spec: CampaignSpec) -> PartScan:
    """Read every part file of ``folder`` in place (and those an earlier version moved to ``.ctilc-previous``)."""
    folder = Path(folder)
    points, h = spec.points(), spec.spec_hash()
    out: dict[int, dict[str, Any]] = {}
    damaged, foreign, legacy = [], [], False
    parts = _parts(folder)
    numbers = [int(_PART.fullmatch(p.name).group(1)) for p in parts]
    for source, files in ((False, parts), (True, _parts(folder / PREVIOUS_NAME))):
        for p in files:
            rel = p.relative_to(folder).as_posix()
            try:
                rows = _read_part(p)
            except Exception as exc:             # noqa: BLE001 - torn, foreign or not parquet at all: named, kept
                damaged.append((rel, f"{type(exc).__name__}: {' '.join(str(exc).split())[:120]}"))
                continue
            for r in rows:
                i = r["index"]
                if r["spec_hash"] != h:
                    foreign.append((rel, r["spec_hash"]))
                    break
                if 0 <= i < len(points) and all(r.get(f"knob.{k}") == v for k, v in points[i].items()):
                    legacy |= source and i not in out
                    out.setdefault(i, r)
    return PartScan(out, tuple(damaged), tuple(dict.fromkeys(foreign)), legacy, max(numbers, default=-1) + 1)


def read_records(folder: str | Path, spec: CampaignSpec) -> tuple[dict[int, dict[str, Any]], bool]:
    """Finished records of ``spec`` under ``folder`` (:func:`scan_parts`), and whether some came from the
    ``.ctilc-previous`` folder of an earlier version."""
    scan = scan_parts(folder, spec)
    return scan.records, scan.legacy


def _remove_stale_temporaries(folder: Path) -> None:
    """Temporary part files of a write that was killed before its rename (``.part-*.tmp``; the folder is locked)."""
    points = folder / "points"
    if points.is_dir():
        for p in points.glob(".part-*.tmp"):
            p.unlink(missing_ok=True)


def _resume(folder: Path | None, spec: CampaignSpec) -> tuple[dict[int, dict[str, Any]], PartScan | None]:
    """The finished records of ``folder``; legacy records are written back into ``points/`` before their folder goes."""
    if folder is None:
        return {}, None
    _remove_stale_temporaries(folder)
    scan = scan_parts(folder, spec)
    if scan.foreign:
        rel, other = scan.foreign[0]
        raise InvalidParameter(f"--out: expected a new folder or one holding this spec's campaign (spec_hash "
                               f"{spec.spec_hash()}), got {str(folder)!r} with the records of another spec "
                               f"(spec_hash {other} in {rel}); use another --out")
    done = dict(scan.records)
    if scan.legacy:
        write_bytes(folder / "points" / f"part-{scan.next_part:05d}.parquet",
                    _to_parquet([done[i] for i in sorted(done)]))
        import shutil

        shutil.rmtree(folder / PREVIOUS_NAME)
        scan = scan_parts(folder, spec)
    return done, scan


# ------------------------------------------------------------------ summary
def _fractions(records: Sequence[Mapping[str, Any]], n_joints: int) -> list[dict[str, dict[str, float]]]:
    m = max(len(records), 1)
    return [{kind: {v: sum(r[f"{kind}.j{i}.verdict"] == v for r in records) / m for v in VERDICTS}
             for kind in KINDS} for i in range(1, n_joints + 1)]


def _fractions_by_model(records: Sequence[Mapping[str, Any]], n_joints: int) -> dict[str, list]:
    """Per model: per joint and type the verdict fractions (records without a model's columns: skipped)."""
    out = {}
    for m in MODELS:
        have = [r for r in records if f"control.j1.{m}_verdict" in r]
        den = max(len(have), 1)
        out[m] = [{kind: {v: sum(r[f"{kind}.j{i}.{m}_verdict"] == v for r in have) / den for v in VERDICTS}
                   for kind in KINDS} for i in range(1, n_joints + 1)]
    return out


def _false_hold(rec: Mapping[str, Any], kind: str, n_joints: int) -> bool:
    """The analysis says ``kind`` holds and the run diverged or missed the predicted converged error."""
    return bool(rec[f"{kind}.holds"]) and (bool(rec["diverged"]) or not all(
        rec[f"{kind}.j{i}.converged_ok"] for i in range(1, n_joints + 1)))


def summarize(spec: CampaignSpec, records: Sequence[Mapping[str, Any]],
              failures: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The ``--json`` object: ``points``, ``finished``, ``by_joint``, ``false_holds``, ``failures``, then details."""
    n = n_joints_of(records[0]) if records else 0
    by_kind = {kind: sum(_false_hold(r, kind, n) for r in records) for kind in KINDS}
    false_points = sum(any(_false_hold(r, kind, n) for kind in KINDS) for r in records)
    wall = [r["wall_s.analysis"] + r["wall_s.run"] for r in records]
    return {"points": len(spec.points()), "finished": len(records), "by_joint": _fractions(records, n),
            "false_holds": false_points, "failures": list(failures),
            "model": sorted({r.get(f"{k}.model", "lti") for r in records for k in KINDS} - {""}),
            "by_model": _fractions_by_model(records, n),
            "false_holds_by_kind": by_kind, "holds_points": {k: sum(bool(r[f"{k}.holds"]) for r in records)
                                                            for k in KINDS},
            "analysis_holds_points": sum(bool(r["analysis.holds"]) for r in records),
            "failing_points": sum(bool(signature(r, n)) for r in records),
            "diverged_points": sum(bool(r["diverged"]) for r in records),
            "mean_point_wall_s": float(np.mean(wall)) if wall else None,
            "spec_hash": spec.spec_hash(), "spec": spec.to_dict()}


def _shrink_all(spec: CampaignSpec, records: Sequence[Mapping[str, Any]], pmap: Callable[..., list], *,
                shrink: bool) -> list[dict]:
    n = n_joints_of(records[0]) if records else 0
    defaults = knob_defaults(spec)
    groups: dict[tuple[str, ...], list[Mapping[str, Any]]] = {}
    for r in records:
        sig = signature(r, n)
        if sig:
            groups.setdefault(sig, []).append(r)
    order = sorted(groups, key=lambda s: (-len(groups[s]), groups[s][0]["index"]))[:spec.max_counterexamples]
    knobs_of = lambda r: {k.key: r[f"knob.{k.key}"] for k in spec.knobs}  # noqa: E731
    starts = [min(groups[s], key=lambda r: (_complexity(knobs_of(r), spec, defaults), r["index"])) for s in order]
    shrunk = pmap(shrink_failure, [spec] * len(starts), [knobs_of(r) for r in starts], list(order),
                  [n] * len(starts)) if shrink and starts else [None] * len(starts)
    out = []
    for sig, start, res in zip(order, starts, shrunk):
        out.append({"failed": list(sig), "n_points": len(groups[sig]), "shrunk_from": start["index"],
                    "point_knobs": knobs_of(start), "knobs": None if res is None else res["knobs"],
                    "evaluations": 0 if res is None else res["evaluations"],
                    "base_values": {k: defaults[k] for k in knobs_of(start)}})
    return out


# ---------------------------------------------------------------- campaign
@dataclass(frozen=True)
class CampaignResult:
    """A campaign's finished records (by index), its shrunk failures and how it ran.

    Attributes
    ----------
    spec : CampaignSpec
    records : tuple of dict
        Flat per-point records, in index order (module docstring).
    failures : tuple of dict
        Shrunk failures: ``failed`` (signature), ``n_points``, ``shrunk_from``
        (index), ``point_knobs``, ``knobs`` (shrunk; the others at
        ``base_values``), ``evaluations``.
    computed : int
        Points run by this call (the others were resumed).
    executor : str
    workers : int or None
    wall_s : float
    files : tuple of str
    damaged : tuple of (str, str)
        Part files that could not be read (relative path, reason): kept, their points run again.
    """

    spec: CampaignSpec
    records: tuple[dict[str, Any], ...]
    failures: tuple[dict[str, Any], ...]
    computed: int
    executor: str
    workers: int | None
    wall_s: float
    files: tuple[str, ...] = field(default=())
    damaged: tuple[tuple[str, str], ...] = field(default=())

    @property
    def complete(self) -> bool:
        """Every point finished."""
        return len(self.records) == len(self.spec.points())

    @property
    def all_validated(self) -> bool:
        """Every point finished and every joint of both types validated."""
        return self.complete and all(r[k] == "validated" for r in self.records for k in r if k.endswith(".verdict"))

    def summary(self) -> dict[str, Any]:
        """The ``--json`` contract object (:func:`summarize`) plus how this call ran."""
        out = summarize(self.spec, self.records, self.failures)
        out["run"] = {"computed": self.computed, "resumed": len(self.records) - self.computed,
                      "executor": self.executor, "workers": self.workers, "wall_s": self.wall_s}
        out["damaged_parts"] = [{"file": f, "reason": why} for f, why in self.damaged]
        return out


def run_campaign(spec: CampaignSpec, *, out: str | Path | None = None, executor: str = "local",
                 workers: int | None = None, scheduler: str | None = None, max_new_points: int | None = None,
                 progress: Callable[[str], None] | None = None) -> CampaignResult:
    """Run every unfinished point of ``spec``, stream records to ``out``, shrink the failures.

    Parameters
    ----------
    spec : CampaignSpec
    out : str or Path, keyword-only, optional
        Folder of ``points/part-*.parquet`` and ``summary.json`` (resumed when it holds this spec's records).
    executor : {"local", "dask"}, keyword-only
    workers : int, keyword-only
        Worker processes (default: the CPU count; 0: in this process, local only).
    scheduler : str, keyword-only
        Address of a dask scheduler (default: a LocalCluster of ``workers``).
    max_new_points : int, keyword-only, optional
        Stop after this many new points (the campaign stays resumable).  Failures are shrunk when
        every point is finished, or with ``max_new_points=0`` (summarize an incomplete campaign's
        finished points).
    progress : callable, keyword-only, optional
        Receives one-line progress messages.
    """
    say = progress or (lambda m: None)
    t0 = time.perf_counter()
    n_workers = (os.cpu_count() or 1) if workers is None else workers
    folder = None if out is None else Path(out)
    done, scan = _resume(folder, spec)
    part = scan.next_part if scan is not None else 0
    points = spec.points()
    todo = [i for i in range(len(points)) if i not in done][:max_new_points]
    say(f"{len(done)} of {len(points)} points finished before; running {len(todo)}")
    chunk = max(2 * n_workers, 1)
    with _mapper(executor, n_workers, scheduler) as pmap:
        for s in range(0, len(todo), chunk):
            idx = todo[s:s + chunk]
            recs = pmap(evaluate_point, [spec] * len(idx), idx, [points[i] for i in idx])
            done.update({r["index"]: r for r in recs})
            if folder is not None:
                write_bytes(folder / "points" / f"part-{part:05d}.parquet", _to_parquet(recs))
                part += 1
            say(f"{len(done)}/{len(points)} points")
        records = tuple(done[i] for i in sorted(done))
        finished = len(records) == len(points)
        failures = _shrink_all(spec, records, pmap, shrink=spec.shrink and (finished or max_new_points == 0))
    result = CampaignResult(spec, records, tuple(failures), len(todo), executor, None if scheduler else n_workers,
                            time.perf_counter() - t0, damaged=scan.damaged if scan is not None else ())
    if folder is not None:
        write_json(folder / "summary.json", result.summary())
    return result
