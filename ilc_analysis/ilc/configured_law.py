"""The learning law of a configuration's ``ilc`` section for one joint and ILC type.

One implementation shared by the analysis (:mod:`ilc_analysis.analysis`) and the runtime
(:func:`ctilc_runtime.experiment.jobs.learning_laws`): ``ilc.law`` selects one of
:data:`ilc_analysis.ilc.laws.LAW_NAMES` (``norm-optimal`` is accepted for ``norm_optimal``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ilc_analysis.exceptions import ConfigError, InvalidParameter
from ilc_analysis.ilc.convergence import make_law
from ilc_analysis.ilc.filters import RobustFilter
from ilc_analysis.ilc.laws import _advance_of, gradient_law, lti_law, p_law, pd_law
from ilc_analysis.ilc.norm_optimal import norm_optimal_law

__all__ = ["configured_law"]


def configured_law(ilc_type: str, nominal: Any, q: RobustFilter, config: Any, joint: int, *,
                   variant: str = "derived") -> Any:
    """The law of ``config``'s optional ``ilc.law`` (default: plant inversion, the paper) for one joint.

    Every per-joint key has a command-based twin ``<key>_command`` (default: the control one):
    ``ilc.gain`` / ``ilc.gain_d`` (P/PD-type; for ``lti`` an optional factor on L, default 1),
    ``ilc.l_num`` / ``ilc.l_den`` (``lti``: one L for every joint, descending powers of z),
    ``ilc.beta`` (``gradient``), ``ilc.w_e`` / ``ilc.w_dv`` / ``ilc.w_v`` (``norm-optimal``: defaults
    1, required, 0).  ``ilc.advance`` defaults to the nominal plant's relative degree (``lti``: 0 is
    not a sensible default, so it is the relative degree as well); gradient and norm-optimal use the
    relative degree.  Returns a :class:`~ilc_analysis.ilc.convergence.LearningLaw`, :class:`~ilc_analysis.ilc.laws.GradientLaw` or
    :class:`~ilc_analysis.ilc.norm_optimal.NormOptimalLaw`.
    """
    ilc = config["ilc"]
    name = ilc.get("law", "inversion").replace("-", "_")
    if name == "inversion":
        return make_law(ilc_type, nominal, q, variant=variant)
    if variant != "derived":
        raise ConfigError(f"ilc.learning: expected 'derived' with ilc.law = {name!r}, got {variant!r}")
    suffix = "_command" if ilc_type == "command" else ""          # command-based keys default to the control ones

    def key(k: str, default: Any = None, *, per_joint: bool = True) -> Any:
        value = ilc.get(k + suffix, ilc.get(k))
        if value is None:
            if default is None:
                raise ConfigError(f"ilc.{k}: expected a value{' per joint' if per_joint else ''} for "
                                  f"ilc.law = {ilc['law']!r}, got none")
            return default
        return value[joint] if per_joint else value

    adv = ilc.get("advance")
    if name == "gradient":
        return gradient_law(nominal, q, beta=key("beta"), ilc_type=ilc_type)
    if name == "norm_optimal":
        return norm_optimal_law(nominal, q, w_e=key("w_e", 1.0), w_dv=key("w_dv"), w_v=key("w_v", 0.0),
                                ilc_type=ilc_type)
    if name == "lti":
        num = np.asarray(key("l_num", per_joint=False), float) * key("gain", 1.0)
        try:
            return lti_law(q, num=num, den=key("l_den", per_joint=False), advance=_advance_of(nominal, adv),
                           ilc_type=ilc_type)
        except InvalidParameter as exc:                   # name the configuration key the value came from
            arg, _, rest = str(exc).partition(":")
            if arg.startswith("ilc."):                     # already a configuration key (review finding)
                raise
            used = arg + suffix if arg + suffix in ilc else arg
            raise ConfigError(f"ilc.{used}:{rest}") from None
    if name == "p":
        return p_law(nominal, q, gain=key("gain"), advance=adv, ilc_type=ilc_type)
    return pd_law(nominal, q, gain=key("gain"), gain_d=key("gain_d"), advance=adv, ilc_type=ilc_type)
