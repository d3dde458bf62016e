"""The frequency responses behind the analysis' verdicts, per configuration (the report's engineering figures).

Where :func:`ilc_analysis.analysis.analyze` gives verdicts and certified
numbers, this module gives the curves an engineer reads them from, for the
same loops and laws:

* :func:`loop_bodes` -- Bode data and gain / phase margins of each joint's
  sampled PD + DOB loop (:mod:`ilc_analysis.dob.loop_bode`);
* :func:`learning_loci` -- zLP on the complex plane per joint and ILC type,
  on the sampled loop at the inertia ratio the analysis found worst
  (:mod:`ilc_analysis.ilc.learning_locus`);
* :func:`coupled_responses` -- sigma_max of the coupled operator
  Q (I - z L P_W) over frequency at each coupling sample
  (:mod:`ilc_analysis.ilc.coupled_response`).

The laws and loops are built by the analysis' own helpers, so a curve and
the verdict beside it always refer to the same system.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ilc_analysis.analysis import KINDS, Analysis, _coupled_inputs, _discrete_dob, _law_of, joint_plants
from ilc_analysis.config.schema import Config
from ilc_analysis.dob.loop_bode import LoopBode, loop_bode
from ilc_analysis.dob.sampled_loop import loop_factor
from ilc_analysis.ilc.convergence import LearningLaw
from ilc_analysis.ilc.coupled_response import CoupledResponse, coupled_response
from ilc_analysis.ilc.learning_locus import LearningLocus, learning_locus
from ilc_analysis.systems.pd_loops import PdGains
from ilc_analysis.verdicts.plant_set import PlantSet

__all__ = ["frequency_grid_hz", "loop_bodes", "learning_loci", "coupled_responses"]


def frequency_grid_hz(config: Config, n: int = 600) -> np.ndarray:
    """``n`` log-spaced frequencies from 0.1 Hz to Nyquist of ``sampling.T_s`` (Hz)."""
    return np.geomspace(0.1, 0.5 / config.get("sampling.T_s"), n)


def _factor(config: Config, joint: int) -> Any:
    dt = config.get("sampling.T_s")
    gains = PdGains(kp=config.joint("pd.kp", joint), kd=config.joint("pd.kd", joint))
    dob = None
    if config.get("dob.enabled"):
        dob = _discrete_dob(config.get("dob.order"), config.joint("dob.cutoff_hz", joint), dt, config.get("dob.method"))
    return loop_factor(gains, dob, dt_s=dt, delay_samples=config.get("plant.delay_samples"))


def loop_bodes(config: Config, *, plant_set: PlantSet | None = None) -> list[tuple[LoopBode, ...]]:
    """Per joint: the loop at alpha = 1, and (with ``plant_set``) at the end of the joint's inertia-ratio
    range with the smaller phase margin; at the configured ``plant.delay_samples``.

    A DOB whose filters of (5) are improper has no sampled loop: ``dob.order`` >= 2 is assumed
    (:func:`ilc_analysis.analysis.analyze` fails closed on it first).
    """
    out = []
    for j in range(len(config.get("pd.kp"))):
        fac = _factor(config, j)
        curves = [loop_bode(fac, alpha=1.0)]
        if plant_set is not None:
            ends = {float(plant_set.alpha_min[j]), float(plant_set.alpha_max[j])} - {1.0}
            arm = [loop_bode(fac, alpha=a) for a in sorted(ends)]
            if arm:
                pm = lambda b: b.phase_margin_deg if b.phase_margin_deg is not None else -np.inf  # noqa: E731
                curves.append(min(arm, key=pm))
        out.append(tuple(curves))
    return out


def learning_loci(config: Config, analysis: Analysis, *, f_hz: Any = None) -> list[dict[str, LearningLocus]]:
    """Per joint and ILC type: zLP on the sampled loop at the inertia ratio the analysis found worst
    (``IlcVerdicts.worst_inertia_ratio``; the configured ratio when it is not finite).  A type whose
    law cannot be built (a non-minimum-phase nominal model) is left out."""
    f = frequency_grid_hz(config) if f_hz is None else f_hz
    out = []
    for j, ja in enumerate(analysis.joints):
        per: dict[str, LearningLocus] = {}
        for kind in KINDS:
            law = _law_of(config, j, kind, ja.gains)[0]
            if law is None:
                continue
            alpha = ja.ilc[kind].worst_inertia_ratio
            loop = joint_plants(config, j, alpha=float(alpha) if np.isfinite(alpha) else None)[0]
            per[kind] = learning_locus(law, loop.lti("u_ilc" if kind == "control" else "r"), f_hz=f)
        out.append(per)
    return out


def coupled_responses(config: Config, plant_set: PlantSet, *, f_hz: Any = None) -> dict[str, CoupledResponse]:
    """Per ILC type: sigma_max of Q (I - z L P_W) at the plant set's coupling samples.  Types whose laws
    are not filter laws, or a configuration whose DOB is improper, give no entry (as the coupled
    condition fails closed there)."""
    inputs = _coupled_inputs(config)
    if inputs is None:
        return {}
    laws, factors = inputs
    f = frequency_grid_hz(config) if f_hz is None else f_hz
    return {k: coupled_response(laws[k], factors, plant_set.couplings, times_s=plant_set.coupling_times_s, f_hz=f)
            for k in KINDS if all(isinstance(x, LearningLaw) for x in laws[k])}
