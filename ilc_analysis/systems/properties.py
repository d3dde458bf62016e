"""Structural properties of a SISO LTI system, each verdict with its reason.

Tolerance
---------
A root is called *on the boundary* (imaginary axis, or unit circle) when
its distance to it is at most ``tol`` (default ``1e-10``, in units of
rad/s for continuous systems and of |z| for discrete ones).  Root errors
from the QZ algorithm are about machine epsilon times the norm of the
pencil (~1e-15 for the PD loops here); the smallest genuine distance met
in the paper's range (Gr's zero at x = sqrt(kp) T = 1e-6 sits 5e-7 inside
the unit circle) is far larger, so 1e-10 separates the two with margin.
A boundary root makes a system *not* stable / *not* minimum phase: the
verdict says "marginal" in its reason.

Repeated roots are ill-conditioned (an m-fold root computed with error
eps splits by about eps^(1/m): a double zero at z = -1 from a Tustin map
comes out at -1 +/- 1e-6).  The centroid of such a cluster is accurate to
O(eps), so roots closer than ``CLUSTER_RADIUS`` (1e-5, relative to
1 + |root|) are grouped and each group is judged by its centroid.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ilc_analysis.systems.lti import as_lti
from ilc_analysis.results import ShortRepr

__all__ = ["Verdict", "SystemProperties", "system_properties", "stability_verdict", "DEFAULT_TOL", "fmt_root"]

DEFAULT_TOL = 1e-10
CLUSTER_RADIUS = 1e-5


@dataclass(frozen=True, repr=False)
class Verdict(ShortRepr):
    """A yes/no answer with the reason that decided it.

    Attributes
    ----------
    holds : bool
        The verdict.
    reason : str
        One sentence naming the decisive fact (e.g. the offending zero).
    tolerance : float
        The boundary tolerance used.
    """

    holds: bool
    reason: str
    tolerance: float = DEFAULT_TOL

    def __bool__(self) -> bool:
        return self.holds

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


def fmt_root(x: complex) -> str:
    """Format a root compactly: real roots as a real, others as a+bj."""
    x = complex(x)
    if abs(x.imag) <= 1e-14 * max(1.0, abs(x)):
        return f"{x.real:.10g}"
    return f"{x.real:.10g}{x.imag:+.10g}j"


def _distance(roots: np.ndarray, discrete: bool) -> np.ndarray:
    """Signed distance to the stability boundary: > 0 means outside/right."""
    return (np.abs(roots) - 1.0) if discrete else np.real(roots)


def cluster_centroids(roots: np.ndarray, *, radius: float = CLUSTER_RADIUS) -> np.ndarray:
    """Replace groups of roots closer than ``radius`` (relative) by their centroid."""
    remaining = list(np.asarray(roots, dtype=np.complex128))
    out: list[complex] = []
    while remaining:
        seed = remaining.pop(0)
        group = [seed]
        changed = True
        while changed:
            changed = False
            for r in list(remaining):
                if any(abs(r - g) <= radius * (1.0 + abs(g)) for g in group):
                    group.append(r)
                    remaining.remove(r)
                    changed = True
        out.append(complex(np.mean(group)))
    return np.asarray(out, dtype=np.complex128)


def _region_verdict(roots: np.ndarray, discrete: bool, tol: float, what: str) -> Verdict:
    roots = cluster_centroids(roots)
    region = "inside the unit circle" if discrete else "in the open left half-plane"
    if roots.size == 0:
        return Verdict(True, f"no finite {what}s", tol)
    dist = _distance(roots, discrete)
    worst = int(np.argmax(dist))
    r = roots[worst]
    where = f"|{what}| = {abs(r):.10g}" if discrete else f"Re = {r.real:.10g}"
    if dist[worst] > tol:
        side = "outside the unit circle" if discrete else "in the right half-plane"
        return Verdict(False, f"{what} at {fmt_root(r)} {side} ({where})", tol)
    if dist[worst] >= -tol:
        edge = "on the unit circle" if discrete else "on the imaginary axis"
        return Verdict(False, f"{what} at {fmt_root(r)} {edge} within tol {tol:g} (marginal)", tol)
    return Verdict(True, f"all {what}s {region}; outermost at {fmt_root(r)} ({where})", tol)


@dataclass(frozen=True, repr=False)
class SystemProperties(ShortRepr):
    """Poles, zeros and the structural verdicts of one system.

    Attributes
    ----------
    label, method : str
        Copied from the system (how it was made).
    dt_s : float or None
        Sampling period in seconds, ``None`` for continuous time.
    poles, zeros : ndarray of complex
        Eigenvalues and finite invariant zeros.
    relative_degree : int
        Number of poles minus number of finite zeros.
    proper, strictly_proper, biproper : bool
        relative degree >= 0, > 0 and == 0.
    stable, minimum_phase : Verdict
        Asymptotic stability and "all finite zeros strictly inside the
        stability region" (the relative degree is reported separately).
    """

    label: str
    method: str
    dt_s: float | None
    poles: np.ndarray
    zeros: np.ndarray
    relative_degree: int
    proper: bool
    strictly_proper: bool
    biproper: bool
    stable: Verdict
    minimum_phase: Verdict

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; roots as ``[re, im]`` pairs."""
        return {
            "label": self.label, "method": self.method, "dt_s": self.dt_s,
            "poles": [[float(p.real), float(p.imag)] for p in self.poles],
            "zeros": [[float(z.real), float(z.imag)] for z in self.zeros],
            "relative_degree": self.relative_degree, "proper": self.proper,
            "strictly_proper": self.strictly_proper, "biproper": self.biproper,
            "stable": self.stable.holds, "stable_reason": self.stable.reason,
            "minimum_phase": self.minimum_phase.holds, "minimum_phase_reason": self.minimum_phase.reason,
        }


def stability_verdict(system: Any, *, tol: float = DEFAULT_TOL) -> Verdict:
    """Asymptotic stability alone (poles only; no zeros are computed)."""
    sys = as_lti(system)
    return _region_verdict(sys.poles(), sys.is_discrete, tol, "pole")


def system_properties(system: Any, *, tol: float = DEFAULT_TOL) -> SystemProperties:
    """Poles, zeros, relative degree, properness, stability, minimum phase.

    Parameters
    ----------
    system : Lti or python-control / scipy system
        SISO system, continuous or discrete.
    tol : float, keyword-only
        Boundary tolerance (see the module docstring).

    Returns
    -------
    SystemProperties

    Examples
    --------
    >>> from ilc_analysis.systems.pd_loops import loop_Gr
    >>> from ilc_analysis.systems.discretize import impulse_invariant
    >>> p = system_properties(impulse_invariant(loop_Gr(kp=3600, kd=120), 1e-3))
    >>> p.relative_degree, p.minimum_phase.holds
    (0, True)
    """
    sys = as_lti(system)
    poles, zeros = sys.poles(), sys.zeros()
    rel = int(poles.size - zeros.size)
    # A state-space realization is always proper; relative degree < 0
    # cannot arise, but is kept general for zpk inputs.
    return SystemProperties(
        label=sys.label, method=sys.method, dt_s=sys.dt_s, poles=poles, zeros=zeros,
        relative_degree=rel, proper=rel >= 0, strictly_proper=rel > 0, biproper=rel == 0,
        stable=stability_verdict(sys, tol=tol),
        minimum_phase=_region_verdict(zeros, sys.is_discrete, tol, "zero"),
    )

