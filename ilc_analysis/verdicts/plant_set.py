"""The set of plants an arm presents to the per-joint loops: data, no robot model.

On an arm under computed torque with a nominal model M0, the commanded
accelerations a become q'' = W a with W(q) = M(q)^-1 M0(q); joint i alone
sees the inertia ratio alpha_i(q) = 1 / W_ii(q).  The runtime computes W
along the desired trajectory (:mod:`ctilc_runtime.experiment.arm_plants`);
the analysis takes the result as data (:func:`ilc_analysis.analysis.analyze`),
so that it never depends on a simulator.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.results import ShortRepr

__all__ = ["PlantSet"]


@dataclass(frozen=True, eq=False, repr=False)
class PlantSet(ShortRepr):
    """Per-joint inertia-ratio ranges and coupling samples of one arm.

    Attributes
    ----------
    alpha_min, alpha_max : tuple of float
        Per joint, min and max of alpha_i = 1/W_ii over the ``n_alpha_samples``
        trajectory samples (dimensionless).
    couplings : ndarray, shape (n, J, J)
        W = M^-1 M0 at ``n`` trajectory samples (for the coupled condition).
    coupling_times_s : ndarray, shape (n,)
        Trajectory time of each coupling sample (s).
    n_alpha_samples : int
        Number of trajectory samples the ranges were taken over.
    source : str
        Where the set came from (named in every report).
    override : bool
        True when the ranges are the configured ``plant.inertia_ratio``
        rather than the arm's (the couplings are then still the arm's).
    joint_sources : tuple of str, optional
        Per joint, where its range came from when it differs from ``source``
        (e.g. the coupled modes' ratios 1/lambda(W) of a joint whose W_ii <= 0); "" for ``source``.
    """

    alpha_min: tuple[float, ...]
    alpha_max: tuple[float, ...]
    couplings: NDArray[np.float64] = field(repr=False)
    coupling_times_s: NDArray[np.float64] = field(repr=False)
    n_alpha_samples: int
    source: str
    override: bool = False
    joint_sources: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.alpha_min)
        if len(self.alpha_max) != n:
            raise InvalidParameter(f"alpha_max: expected {n} values like alpha_min, got {len(self.alpha_max)}")
        for i, (lo, hi) in enumerate(zip(self.alpha_min, self.alpha_max)):
            if not (np.isfinite(lo) and 0.0 < lo <= hi):
                raise InvalidParameter(f"alpha_min[{i}], alpha_max[{i}]: expected 0 < min <= max, got {lo!r}, {hi!r}")
        w = np.asarray(self.couplings)
        if w.ndim != 3 or w.shape[1:] != (n, n) or w.shape[0] != np.asarray(self.coupling_times_s).size:
            raise InvalidParameter(f"couplings: expected shape (n, {n}, {n}) with one time per sample, "
                                   f"got {w.shape} and {np.asarray(self.coupling_times_s).shape}")

    def ratios(self, joint: int, n_points: int) -> tuple[float, ...]:
        """``n_points`` inertia ratios spanning joint's range, endpoints included (one if the range is a point)."""
        lo, hi = self.alpha_min[joint], self.alpha_max[joint]
        if hi - lo <= 1e-12 * hi:
            return (float(lo),)
        return tuple(float(a) for a in np.linspace(lo, hi, n_points))

    def joint_dict(self, joint: int) -> dict[str, Any]:
        """The ``joints[i].plant`` entry of the analyze contract."""
        own = self.joint_sources[joint] if joint < len(self.joint_sources) else ""
        return {"inertia_ratio_range": [float(self.alpha_min[joint]), float(self.alpha_max[joint])],
                "inertia_ratio_source": own or self.source, "inertia_ratio_override": self.override,
                "trajectory_samples": self.n_alpha_samples}
