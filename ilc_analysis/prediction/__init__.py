"""Models of the arm's trial-to-trial response: ``lti``, ``lti_friction``, ``ltv``; the coupled transient.

* :mod:`.ltv` -- the lifted LTV operator of the whole arm linearized along a
  trial, applied matrix-free (the Jacobians come from the runtime,
  :mod:`ctilc_runtime.sim.linearize`);
* :mod:`.friction` -- the coupled sampled loops with the arm's viscous
  damping and an equivalent damping of its Coulomb friction;
* :mod:`.band` -- the contraction band and its derivation;
* :mod:`.transient` -- certified bounds of ||E^j||_inf of the coupled
  trial-to-trial operator and how the coupled arm converges;
* :mod:`.figures` -- the per-model predicted contraction and one-step model error.

Imports :mod:`ilc_analysis.systems`, :mod:`ilc_analysis.norms`,
:mod:`ilc_analysis.dob`, :mod:`ilc_analysis.ilc` and the foundation; no
simulation (the runtime linearizes, this package only does the algebra).
"""

from ilc_analysis.prediction.band import BAND_FORMULA, contraction_band
from ilc_analysis.prediction.model_figures import MODELS, ModelFigures, model_figures
from ilc_analysis.prediction.friction import coulomb_equivalent_damping, damped_coupled_plant
from ilc_analysis.prediction.ltv import ControllerMatrices, LtvLoop, ltv_loop
from ilc_analysis.prediction.transient import CoupledTransient, coupled_transient

__all__ = ["ControllerMatrices", "LtvLoop", "ltv_loop", "contraction_band", "BAND_FORMULA", "MODELS", "ModelFigures",
           "model_figures", "coulomb_equivalent_damping", "damped_coupled_plant", "CoupledTransient",
           "coupled_transient"]
