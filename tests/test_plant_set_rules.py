"""The inertia-ratio set of a joint: its grid and the worst case over it, on constructed plant sets.

Joint 1 of the paper's setup over two ranges of alpha = 1/W_11:

* [0.02, 1]: the sampled PD + DOB loop is unstable at alpha = 0.02 (spectral radius 1.8) and stable at
  the other four grid points (the reference: :func:`ilc_analysis.dob.sampled_loop.sampled_loop_ss` per
  ratio), so the joint's stability verdict must be the least stable ratio's;
* [1, 2]: every loop is stable and the certified ILC norms differ across the set, so the ILC verdict must
  be the largest norm's ratio, not the smallest's.

The grid spans the range with both ends (linspace of N_ALPHA_POINTS = 5 points); the upper end is where
the norms here are largest, so a grid without it would under-report the worst case.

Mutations these tests kill (tools/mutations.toml): M28 (stability at the most stable ratio), M29 (the ILC
verdict at the smallest norm), M30 (the grid without its upper end).
"""

from __future__ import annotations

import numpy as np
import pytest

from ilc_analysis import analysis as A
from ilc_analysis.config import load_config
from ilc_analysis.dob.sampled_loop import sampled_loop_ss
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.verdicts.plant_set import PlantSet


def _set(lo: float, hi: float) -> PlantSet:
    """Joint 1 spans [lo, hi]; the others a point (they are not analysed here)."""
    return PlantSet((lo,) + (1.0,) * 5, (hi,) + (1.0,) * 5, np.eye(6)[None], np.zeros(1), 1, "constructed")


def test_the_grid_has_both_ends():
    assert _set(1.0, 2.0).ratios(0, 5) == (1.0, 1.25, 1.5, 1.75, 2.0)
    assert _set(0.02, 1.0).ratios(0, 3) == (0.02, 0.51, 1.0)
    assert _set(1.3, 1.3).ratios(0, 5) == (1.3,)                   # a point range is one ratio


@pytest.fixture(scope="module")
def config():
    return load_config(None, [])


def test_stability_is_the_least_stable_ratio(config):
    dt = config.get("sampling.T_s")
    gains = PdGains(config.joint("pd.kp", 0), config.joint("pd.kd", 0))
    dob = A._discrete_dob(config.get("dob.order"), config.joint("dob.cutoff_hz", 0), dt, config.get("dob.method"))
    ratios = _set(0.02, 1.0).ratios(0, A.N_ALPHA_POINTS)
    rho = [sampled_loop_ss(gains, dob, dt_s=dt, alpha=a, delay_samples=config.get("plant.delay_samples"))
           .spectral_radius() for a in ratios]
    assert rho[0] > 1.0 and max(rho[1:]) < 1.0                    # the reference: unstable only at 0.02
    j = A.analyze_joint(config, 0, plant_set=_set(0.02, 1.0))
    assert j.plant["inertia_ratios_evaluated"] == list(ratios)
    assert not j.sampled_stable.holds and not j.holds
    assert j.sampled_spectral_radius == pytest.approx(rho[0], rel=1e-12)         # the same loop's eigenvalues


def test_the_ilc_verdict_is_the_largest_norm_of_the_set(config):
    j = A.analyze_joint(config, 0, plant_set=_set(1.0, 2.0))
    assert j.sampled_stable.holds
    for kind in ("control", "command"):
        v = j.ilc[kind]
        over = v.sampled_over_set
        assert sorted(over) == [1.0, 1.25, 1.5, 1.75, 2.0]
        worst = max(over, key=over.get)
        assert max(over.values()) > 1.01 * min(over.values())        # the set's norms differ: min != max
        assert v.worst_inertia_ratio == worst and v.sampled.hinf == over[worst]
        assert worst == 2.0                                           # the largest mismatch: the upper end
