"""Domain errors of ctilc.

Every error subclasses a built-in so that callers can catch either the
domain error or the built-in they already expect.  Messages are one line:
they name the argument, what was expected and what was received.
"""

from __future__ import annotations

__all__ = [
    "CtilcError",
    "InvalidParameter",
    "InvalidType",
    "ConfigError",
    "ConditionViolated",
    "SimulationDiverged",
    "ILCDiverged",
    "CtilcDeprecationWarning",
    "ImplausibleSamplingWarning",
]


class CtilcError(Exception):
    """Base class of every ctilc domain error."""


class InvalidParameter(CtilcError, ValueError):
    """A value is outside its allowed domain (wrong sign, non-finite, ...)."""


class InvalidType(CtilcError, TypeError):
    """An argument has a type the function cannot use."""


class ConfigError(InvalidParameter):
    """A configuration file or override names an unknown or invalid key."""


class ConditionViolated(CtilcError, ArithmeticError):
    """A stability or convergence condition that was required does not hold."""


class SimulationDiverged(CtilcError, RuntimeError):
    """A simulation produced a non-finite state, a warning or saturation.

    Parameters
    ----------
    message : str
        What happened.
    joint : int or None
        1-based joint index, when one joint is to blame.
    iteration : int or None
        0-based ILC iteration (trial) index.
    time_s : float or None
        Simulated time of the event in seconds.
    """

    def __init__(self, message: str, *, joint: int | None = None,
                 iteration: int | None = None, time_s: float | None = None) -> None:
        where = []
        if joint is not None:
            where.append(f"joint {joint}")
        if iteration is not None:
            where.append(f"iteration {iteration}")
        if time_s is not None:
            where.append(f"t = {time_s:.4f} s")
        super().__init__(message + (f" ({', '.join(where)})" if where else ""))
        self.joint = joint
        self.iteration = iteration
        self.time_s = time_s


class ILCDiverged(SimulationDiverged):
    """The trial-to-trial error of an ILC grows instead of contracting."""


class CtilcDeprecationWarning(DeprecationWarning):
    """A name, argument or flag that was renamed still works, but is deprecated (the warning says the new one)."""


class ImplausibleSamplingWarning(UserWarning):
    """A sampling period that is implausible for the given gains (wn * T > 1: T given in ms instead of s?)."""
