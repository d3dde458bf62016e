"""Benchmark the certified H-infinity norm on the paper's 132 error-operator loops (issue 26).

The loops are those ``analyze`` certifies on the paper's arm (per joint and ILC type: the nominal model,
the sampled loop at 5 inertia ratios of the plant set, the 5 perturbations at the worst ratio), taken
from one ``analyze`` run.  Three methods are timed on each loop, interleaved, in the same run:

* ``linf_norm`` as ``analyze`` calls it: the warm-started level-set certificate with its cross-checks
  (AB13DD, the independent 1000-point grid) and the roundoff bound -- a verified interval that fails
  closed when the methods disagree;
* ``control.linfnorm`` (SLICOT AB13DD): a value without a certificate;
* a plain level-set bisection written here (Bruinsma-Steinbuch two-step iteration on the symplectic
  pencil, scipy's ``eigvals``, balanced realization, upper end verified by the level test: no pencil
  eigenvalue within 1e-6 of the unit circle, or sigma_max below the level at those within it).

CPU time of this process (``time.process_time``) with BLAS on one thread; per loop the minimum over
``--repeats`` (the machine may be shared), then the mean over the loops.  Target
(``_targets.HINF_SPEED``): the certificate <= 2x the bisection; its ratio to ``linfnorm`` is printed.
The certified core alone (the grid cross-check given) is printed beside it.  With ``--json`` one JSON
object with a ``targets`` entry.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any, Callable

import control
import numpy as np
import scipy.linalg as sla

from _targets import HINF_SPEED, emit, judge
from ilc_analysis.analysis import analyze
from ilc_analysis.compute.blas_threads import single_threaded_blas
from ilc_analysis.norms.certified import certified_hinf, grid_norm, linf_norm
from ilc_analysis.systems.lti import Lti
from ilc_analysis.systems.operators import Advanced

from ctilc_runtime.experiment.arm_plants import arm_plant_set
from ctilc_runtime.experiment.runtime_config import load_runtime_config


def paper_loops() -> list[Lti]:
    """The causal error operators ``analyze`` certifies on the paper's arm, in its order (132 of them)."""
    convergence = sys.modules["ilc_analysis.ilc.convergence"]
    real, seen = convergence.linf_norm, []

    def spy(system: Any, **kwargs: Any) -> Any:
        seen.append(system.causal if isinstance(system, Advanced) else system)
        return real(system, **kwargs)

    config = load_runtime_config()
    plant_set = arm_plant_set(config)
    convergence.linf_norm = spy
    try:
        analyze(config, plant_set=plant_set, workers=1)
    finally:
        convergence.linf_norm = real
    return seen


def _sigma(a, b, c, d, dt_s: float, w_rad_s) -> np.ndarray:
    """|C (zI - A)^-1 B + D| at z = exp(j w T), one LU per frequency (numpy's batched solve)."""
    z = np.exp(1j * np.asarray(w_rad_s, float) * dt_s)
    m = z[:, None, None] * np.eye(a.shape[0]) - a
    return np.abs((c @ np.linalg.solve(m, np.broadcast_to(b, (z.size,) + b.shape)) + d)[:, 0, 0])


def bisection_hinf(a, b, c, d, dt_s: float, *, rel_tol: float = 5e-7) -> tuple[float, float, int]:
    """Plain level-set iteration (Bruinsma and Steinbuch 1990), discrete SISO: (lower, verified upper, tests).

    gamma = (1 + 2 rel_tol) lower; the symplectic pencil's eigenvalues within 1e-6 of the unit circle are
    the candidate crossings; sigma_max at them and at the midpoints of consecutive ones raises ``lower``.
    gamma is verified when no eigenvalue is within 1e-6, or when those within it are not within 1e-8 and
    sigma_max stays below gamma there (roundoff moves eigenvalues of these ill-conditioned pencils off
    the circle by up to ~1e-8: a tolerance of 1e-8 alone verified levels 1e-5 below the peak here).
    """
    n, m = b.shape
    a, (scale, _) = sla.matrix_balance(a, permute=False, separate=True)
    b, c = b / scale[:, None], c * scale[None, :]
    w0 = np.concatenate([[0.0, np.pi / dt_s], np.abs(np.angle(np.linalg.eigvals(a))) / dt_s])
    lower, z = float(_sigma(a, b, c, d, dt_s, w0).max()), np.zeros
    for it in range(1, 101):
        gamma = (1 + 2 * rel_tol) * lower
        cg, dg = c / gamma, d / gamma
        e = np.block([[np.eye(n), z((n, n)), z((n, m))], [cg.T @ cg, a.T, cg.T @ dg], [z((m, n)), z((m, n)), z((m, m))]])
        f = np.block([[a, z((n, n)), b], [z((n, n)), np.eye(n), z((n, m))], [-dg.T @ cg, -b.T, np.eye(m) - dg.T @ dg]])
        lam = sla.eigvals(f, e)
        lam = lam[np.isfinite(lam)]
        dist = np.abs(np.abs(lam) - 1.0)
        theta = np.sort(np.abs(np.angle(lam[dist < 1e-6])))
        if theta.size == 0:
            return lower, gamma, it
        probes = np.concatenate([theta, 0.5 * (theta[1:] + theta[:-1])]) / dt_s
        peak = float(_sigma(a, b, c, d, dt_s, probes).max())
        if peak < gamma and not np.any(dist < 1e-8):
            return lower, gamma, it
        if peak < gamma:
            rel_tol *= 4.0                   # on the circle without a larger value: roundoff level, widen
        lower = max(lower, peak)
    return lower, float("inf"), 100


def _cpu_ms(fn: Callable[[], Any]) -> float:
    t0 = time.process_time()
    fn()
    return 1e3 * (time.process_time() - t0)


def measure(*, repeats: int = 5) -> dict[str, Any]:
    """Per-loop CPU ms (minimum over ``repeats``, mean over the loops) of each method, interleaved."""
    loops = paper_loops()
    grids = [grid_norm(s) for s in loops]
    methods = {
        "certified": lambda s, g: linf_norm(s),
        "certified_core": lambda s, g: certified_hinf(s.a, s.b, s.c, s.d, dt_s=s.dt_s, grid=g),
        "linfnorm": lambda s, g: control.linfnorm(control.ss(s.a, s.b, s.c, s.d, s.dt_s), tol=1e-10),
        "bisection": lambda s, g: bisection_hinf(s.a, s.b, s.c, s.d, s.dt_s),
    }
    best = {k: np.full(len(loops), np.inf) for k in methods}
    for _ in range(repeats):
        for i, (s, g) in enumerate(zip(loops, grids)):
            for k, fn in methods.items():
                best[k][i] = min(best[k][i], _cpu_ms(lambda: fn(s, g)))
    ours = [linf_norm(s) for s in loops]
    plain = [bisection_hinf(s.a, s.b, s.c, s.d, s.dt_s) for s in loops]
    # both are certified: each one's upper end must not be below the other's evaluated lower end
    consistent = all(p[1] >= r.lower - r.roundoff and r.upper >= p[0] for r, p in zip(ours, plain))
    ms = {k: float(v.mean()) for k, v in best.items()}
    return {"loops": len(loops), "hinf_ms_per_loop": ms["certified"], "hinf_core_ms_per_loop": ms["certified_core"],
            "bisection_ms_per_loop": ms["bisection"], "linfnorm_ms_per_loop": ms["linfnorm"],
            "hinf_median_ms_per_loop": float(np.median(best["certified"])),
            "hinf_ratio_to_bisection": ms["certified"] / ms["bisection"],
            "hinf_ratio_to_linfnorm": ms["certified"] / ms["linfnorm"],
            "hinf_level_tests_mean": float(np.mean([_tests(r.verified_by) for r in ours])),
            "bisection_level_tests_mean": float(np.mean([p[2] for p in plain])),
            "all_verified_and_consistent": float(consistent and all(r.disagreement == "" for r in ours)),
            "printed": ["hinf_ms_per_loop", "bisection_ms_per_loop", "linfnorm_ms_per_loop",
                        "hinf_ratio_to_linfnorm", "hinf_core_ms_per_loop"]}


def _tests(verified_by: str) -> int:
    """The number of level tests a NormResult's text names ("(k level tests ...")."""
    head = verified_by.split(" level tests")[0]
    return int(head.rsplit("(", 1)[-1]) if "(" in head else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    with single_threaded_blas():
        res = measure(repeats=args.repeats)
    emit(judge(res, HINF_SPEED), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
