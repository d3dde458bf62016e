"""Benchmark the ILC laws of issue 13 on joint 1 of the paper's setup.

Targets: one norm-optimal update for a 10 s trial at 1 kHz (N = 1e4) <= 0.5 s;
the lifted sigma_max of every law at N = 1e4 <= 2 s (the slowest is reported).
The plant is the sampled control-based loop of joint 1, the nominal its
impulse-invariant G_bar.  With ``--json`` one JSON object with a ``targets`` entry.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ilc_analysis.analysis import joint_plants
from ilc_analysis.config.schema import load_config
from ilc_analysis.systems.discretize import impulse_invariant
from ilc_analysis.ilc.convergence import default_law
from ilc_analysis.ilc.filters import robust_filter, unit_filter
from ilc_analysis.ilc.laws import gradient_law, p_law, pd_law
from ilc_analysis.ilc.lifted import _sigma_max, lifted_operator
from ilc_analysis.systems.pd_loops import loop_G
from ilc_analysis.ilc.norm_optimal import norm_optimal_law
from _targets import emit, judge

N = 10_000


def _best(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def measure() -> dict[str, float]:
    config = load_config()
    loop, gains = joint_plants(config, 0)
    dt = 1e-3
    nominal = impulse_invariant(loop_G(gains), dt)
    plant = loop.lti("u_ilc")
    q = robust_filter(2, 20.0, dt)
    no = norm_optimal_law(nominal, unit_filter(dt), w_e=1.0, w_dv=1e-6, w_v=0.0)
    rng = np.random.default_rng(0)
    v, e = rng.standard_normal(N), rng.standard_normal(N + no.advance)
    out = {"norm_optimal_update_N1e4_s": _best(lambda: no.update(v, e), 3)}
    laws = {"inversion": default_law("control", nominal, order=2, cutoff_hz=20.0),
            "p": p_law(nominal, q, gain=1.0 / float(nominal.freqresp([0.0])[0].real)),
            "pd": pd_law(nominal, q, gain=1.0 / float(nominal.freqresp([0.0])[0].real), gain_d=10.0),
            "gradient": gradient_law(nominal, q, beta=0.5), "norm_optimal": no}
    for name, law in laws.items():
        op = lifted_operator(law, plant, N)
        out[f"sigma_max_{name}_N1e4_s"] = _best(lambda: _sigma_max(op, law, plant, np.random.default_rng(0)), 1)
    out["sigma_max_slowest_law_N1e4_s"] = max(v for k, v in out.items() if k.startswith("sigma_max_"))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = measure()
    targets = {"norm_optimal_update_N1e4_s": ("<=", 0.5), "sigma_max_slowest_law_N1e4_s": ("<=", 2.0)}
    emit(judge(res, targets), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
