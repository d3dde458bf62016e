"""The coupled condition at substituted cutoffs (ilc_analysis/design/q_coupled.py) and the coupled design rule.

Oracles: ``analyze``'s own code path (``ilc_analysis.analysis._coupled`` on the
configuration with the cutoffs substituted); with W = I (no coupling) the
per-joint SISO condition of each joint at inertia ratio 1, computed through
``ilc_analysis.ilc.convergence.convergence`` on the per-joint sampled loop
(``joint_plants``: a different realization, no coupling code); the segment
f(s) = f_c^(1-s) f_d^s worked here in numpy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ilc_analysis.config.schema import load_config
from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.verdicts.plant_set import PlantSet
from ilc_analysis.design.q_coupled import coupled_at, coupled_design, with_cutoffs

#: Cutoffs (Hz) away from the paper's 20, 13, 20, 10, 13, 13 (ilc_analysis/data/paper.toml).
CUTOFFS_HZ = (15.0, 10.0, 25.0, 8.0, 13.0, 11.0)


def _identity_set(n: int = 6) -> PlantSet:
    return PlantSet((1.0,) * n, (1.0,) * n, np.eye(n)[None], np.zeros(1), 1, "test: W = I")


def _arm():
    """The paper's runtime configuration and the arm's plant set with 2 coupling samples (small)."""
    from ctilc_runtime.experiment.arm_config import load_arm_config
    from ctilc_runtime.experiment.arm_plants import arm_plant_set

    config = load_arm_config(None, [])
    return config, arm_plant_set(config, n_coupling_samples=2)


def test_with_cutoffs_replaces_only_the_cutoffs():
    cfg = load_config()
    new = with_cutoffs(cfg, CUTOFFS_HZ)
    assert new.get("ilc.robust_cutoff_hz") == CUTOFFS_HZ and cfg.get("ilc.robust_cutoff_hz") != CUTOFFS_HZ
    a, b = new.to_dict(), cfg.to_dict()
    a["ilc"].pop("robust_cutoff_hz"), b["ilc"].pop("robust_cutoff_hz")
    assert a == b
    with pytest.raises(InvalidParameter, match="cutoffs_hz: expected 6 positive finite cutoffs"):
        with_cutoffs(cfg, CUTOFFS_HZ[:5])
    with pytest.raises(InvalidParameter, match="cutoffs_hz"):
        with_cutoffs(cfg, (float("nan"),) + CUTOFFS_HZ[1:])


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["control", "command"])
def test_decoupled_arm_is_the_worst_joint(kind):
    """W = I: the coupled norm is the largest per-joint norm at inertia ratio 1 (block-diagonal system)."""
    from ilc_analysis.analysis import _law_of, joint_plants
    from ilc_analysis.ilc.convergence import convergence
    from ilc_analysis.systems.pd_loops import PdGains

    cfg = with_cutoffs(load_config(), CUTOFFS_HZ)
    c = coupled_at(load_config(), _identity_set(), kind, CUTOFFS_HZ)
    inp = "u_ilc" if kind == "control" else "r"
    siso = []
    for j in range(6):
        law = _law_of(cfg, j, kind, PdGains(cfg.joint("pd.kp", j), cfg.joint("pd.kd", j)))[0]
        siso.append(convergence(law, joint_plants(cfg, j, alpha=1.0)[0].lti(inp)))
    lower, upper = max(v.hinf_lower for v in siso), max(v.hinf for v in siso)
    # both are verified intervals of the same number (tol 1e-10 relative): they must overlap
    assert c.hinf_lower <= upper * (1 + 1e-8) and lower <= c.hinf_upper * (1 + 1e-8)
    assert c.holds == (c.hinf_upper < 1.0)


@pytest.mark.slow
def test_coupled_at_is_analyze_coupled_with_the_cutoffs_substituted():
    from ilc_analysis.analysis import _coupled

    cfg, ps = _arm()
    ref = _coupled(with_cutoffs(cfg, CUTOFFS_HZ), ps)
    for kind in ("control", "command"):
        got = coupled_at(cfg, ps, kind, CUTOFFS_HZ)
        assert got.hinf_upper == ref[kind].hinf_upper and got.hinf_lower == ref[kind].hinf_lower
        assert got.holds == ref[kind].holds and got.per_sample_upper == ref[kind].per_sample_upper


@pytest.mark.slow
def test_coupled_rule_never_worse_and_on_the_segment():
    cfg, ps = _arm()
    f_c = np.asarray(cfg.get("ilc.robust_cutoff_hz"))
    f_d = tuple(float(x) for x in np.minimum(1.6 * f_c, 40.0))      # higher cutoffs: the coupled bound grows
    plain = coupled_design(cfg, ps, "control", f_d)
    assert plain.scale == 1.0 and plain.designed_cutoffs_hz == f_d and not plain.restricted
    rule = coupled_design(cfg, ps, "control", f_d, coupled=True, robot="ra605", n_bisect=3)   # 3 steps: small
    assert rule.configured.hinf_upper == plain.configured.hinf_upper
    # the accepted point was itself checked against the same number: <= exactly; 1e-12 only guards
    # against a future re-evaluation of the same bound in a different operation order
    assert rule.designed.hinf_upper <= rule.configured.hinf_upper * (1 + 1e-12)
    assert 0.0 <= rule.scale <= 1.0 and rule.restricted
    expected = np.exp((1 - rule.scale) * np.log(f_c) + rule.scale * np.log(np.asarray(f_d)))
    assert np.allclose(rule.designed_cutoffs_hz, expected, rtol=1e-12, atol=0)
    if plain.designed.hinf_upper > plain.configured.hinf_upper:
        assert rule.scale < 1.0 and math.isclose(rule.scale * 8, round(rule.scale * 8))   # 3 bisection steps
    d = rule.to_dict()
    assert {"configured_hinf_upper", "designed_hinf_upper", "configured_holds", "designed_holds", "plant"} <= set(d)
    assert "ra605" in d["plant"] and "2 trajectory samples" in d["plant"]
