"""Models of the arm's trial-to-trial response: ``lti``, ``lti_friction``, ``ltv``; the coupled transient.

* :mod:`.ltv` -- the lifted LTV operator of the whole arm linearized along a
  trial, applied matrix-free (the Jacobians come from the runtime,
  :mod:`ctilc_runtime.sim.linearize`);
* :mod:`.friction` -- the coupled sampled loops with the arm's viscous
  damping and an equivalent damping of its Coulomb friction;
* :mod:`.band` -- the contraction band and its derivation;
* :mod:`.transient` -- certified bounds of ||E^j||_inf of the coupled
  trial-to-trial operator and how the coupled arm converges.
"""

from .ltv import ControllerMatrices, LtvLoop, ltv_loop

__all__ = ["ControllerMatrices", "LtvLoop", "ltv_loop"]
