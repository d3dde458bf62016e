"""One SISO ILC case from coefficient lists: validate, build the law, return its verdicts.

The textbook convention: the plant P maps the learned input v to the output
y, e = r - y and v^{j+1} = Q (v^j + L e^j) (see :mod:`ilc_analysis.ilc.laws`).
Coefficients are in descending powers of z (scipy.signal).  Every input is
validated here, with a one-line message naming the flag.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ilc_analysis.exceptions import InvalidParameter
from ilc_analysis.ilc.convergence import LearningLaw, lti_filter
from ilc_analysis.ilc.filters import RobustFilter, learning_operator, robust_filter, unit_filter
from ilc_analysis.verdicts.law_convergence import MAX_TRIAL_SAMPLES, LawVerdicts, law_verdicts
from ilc_analysis.ilc.laws import gradient_law, lti_law, p_law, pd_law, relative_degree, tf_to_lti
from ilc_analysis.limits import FILTER_ORDER, ILC_ADVANCE, ILC_GAIN, MIN_CUTOFF_T, T_S
from ilc_analysis.ilc.norm_optimal import norm_optimal_law
from ilc_analysis.systems.properties import stability_verdict
from ilc_analysis.arguments import as_float, bounded_float, bounded_int

__all__ = ["MAX_COEFFICIENTS", "MAX_ADVANCE", "MAX_GAIN", "CLI_LAWS", "parse_coefficients", "build_q", "build_law",
           "siso_case"]

#: Coefficients of one polynomial (the configuration's bound for ilc.l_num / l_den as well; a list whose
#: roots do not reproduce it is refused whatever its length, see ilc_analysis.ilc.laws.tf_to_lti).
MAX_COEFFICIENTS = 64
#: Largest |coefficient| of a polynomial (the configuration's bound for ilc.l_num / l_den).
MAX_COEFFICIENT = 1e12
#: Largest advance of L (samples), from :mod:`ilc_analysis.limits`.
MAX_ADVANCE = ILC_ADVANCE[1]
#: Largest |gain| and weight, from :mod:`ilc_analysis.limits`.
MAX_GAIN = ILC_GAIN[1]
#: The options each law uses (any other given option is refused, not ignored).
LAW_OPTIONS = {"inversion": set(), "p": {"--gain", "--advance"}, "pd": {"--gain", "--gain-d", "--advance"},
               "lti": {"--l-num", "--l-den", "--advance", "--gain"}, "gradient": {"--gain"},
               "norm_optimal": {"--weights"}}
#: ``--law`` spellings of the CLI and the library names they map to.
CLI_LAWS = {"inversion": "inversion", "p": "p", "pd": "pd", "lti": "lti", "norm-optimal": "norm_optimal",
            "gradient": "gradient"}


def parse_coefficients(flag: str, text: Any) -> list[float]:
    """``"1,-0.9"`` (or a sequence) -> floats, at most ``MAX_COEFFICIENTS``, finite, not all zero."""
    items = [s.strip() for s in text.split(",")] if isinstance(text, str) else list(text)
    if not items or any(s == "" for s in items):
        raise InvalidParameter(f"{flag}: expected comma-separated real coefficients, got {text!r}")
    if len(items) > MAX_COEFFICIENTS:
        raise InvalidParameter(f"{flag}: expected at most {MAX_COEFFICIENTS} coefficients, got {len(items)}")
    out = [as_float(flag, s) for s in items]
    if not any(out):
        raise InvalidParameter(f"{flag}: expected a non-zero polynomial, got all zeros")
    big = max(abs(c) for c in out)
    if big > MAX_COEFFICIENT:
        # beyond it the loop's sums lose every digit of the other terms (review finding: a plant gain of
        # 1e20 gave ||E|| 'verified' at 10 instead of 0)
        raise InvalidParameter(f"{flag}: expected coefficients of magnitude <= {MAX_COEFFICIENT:g} (as ilc.l_num), "
                               f"got {big:g}")
    return out


def build_q(dt_s: float, *, q: str | None, order: int | None, cutoff_hz: float | None,
            zero_phase: bool) -> RobustFilter:
    """Q = 1 (``q="none"`` or nothing given) or a Butterworth of (order, cutoff), causal or zero-phase."""
    if q not in (None, "none"):
        raise InvalidParameter(f"--q: expected 'none' (or --q-order with --q-cutoff-hz), got {q!r}")
    if order is None and cutoff_hz is None:
        if zero_phase:
            raise InvalidParameter("--zero-phase: expected --q-order and --q-cutoff-hz with it, got Q = none")
        return unit_filter(dt_s)
    if q == "none":
        raise InvalidParameter("--q: expected either 'none' or --q-order/--q-cutoff-hz, got both")
    if order is None or cutoff_hz is None:
        raise InvalidParameter(f"--q-order/--q-cutoff-hz: expected both, got only "
                               f"{'--q-order' if order is not None else '--q-cutoff-hz'}")
    n = bounded_int("--q-order", order, *FILTER_ORDER)
    fc = bounded_float("--q-cutoff-hz", cutoff_hz, MIN_CUTOFF_T / dt_s, np.inf, unit="Hz")
    if fc >= 0.5 / dt_s:                  # an open bound: "[.., 500]" read wrongly with 500 refused (review)
        raise InvalidParameter(f"--q-cutoff-hz: expected below the Nyquist frequency {0.5 / dt_s:g} Hz, got {fc:g}")
    try:
        return robust_filter(n, fc, dt_s, zero_phase=zero_phase)
    except InvalidParameter as exc:         # name the flags the arguments came from
        flags = {"order": "--q-order", "cutoff_hz": "--q-cutoff-hz", "dt_s": "--dt-s"}
        arg, _, rest = str(exc).partition(":")
        raise InvalidParameter(", ".join(flags.get(a.strip(), a.strip()) for a in arg.split(",")) + ":" + rest) from None


def _weights(text: Any) -> tuple[float, float, float]:
    w = parse_coefficients("--weights", "1,1e-3,0" if text is None else text)
    if len(w) != 3:
        raise InvalidParameter(f"--weights: expected three weights w_e,w_dv,w_v, got {len(w)}")
    for name, x, low in (("w_e", w[0], 0.0), ("w_dv", w[1], 0.0), ("w_v", w[2], -1.0)):
        if not (low < x <= MAX_GAIN) and not (name == "w_v" and x == 0.0):
            raise InvalidParameter(f"--weights: expected {name} in {'(0' if low == 0 else '[0'}, {MAX_GAIN:g}], got {x:g}")
    if w[2] < 0:
        raise InvalidParameter(f"--weights: expected w_v >= 0, got {w[2]:g}")
    return w[0], w[1], w[2]


def _gain(flag: str, value: Any) -> float:
    if value is None:
        raise InvalidParameter(f"{flag}: expected a learning gain for this law, got none")
    return bounded_float(flag, value, -MAX_GAIN, MAX_GAIN) + 0.0          # + 0.0: no -0.0 in the law's JSON


def build_law(law: str, nominal: Any, q: RobustFilter, *, gain: float | None = None, gain_d: float | None = None,
              advance: int | None = None, l_num: Any = None, l_den: Any = None, weights: Any = None) -> Any:
    """The law named ``law`` (CLI spelling) on the nominal plant, with its options validated."""
    name = CLI_LAWS.get(law, CLI_LAWS.get(str(law).replace("_", "-")))   # norm_optimal as in ilc.law
    if name is None:
        raise InvalidParameter(f"--law: expected one of {', '.join(CLI_LAWS)}, got {law!r}")
    given = {"--gain": gain, "--gain-d": gain_d, "--advance": advance, "--l-num": l_num, "--l-den": l_den,
             "--weights": weights}
    for flag, value in given.items():
        if value is not None and flag not in LAW_OPTIONS[name]:
            users = [k for k, v in LAW_OPTIONS.items() if flag in v]
            raise InvalidParameter(f"{flag}: expected only with --law {' or '.join(u.replace('_', '-') for u in users)}, "
                                   f"got it with --law {law}")    # an ignored option would mislead (review)
    m = None if advance is None else bounded_int("--advance", advance, 0, MAX_ADVANCE)
    if name == "inversion":
        k = learning_operator(nominal)
        return LearningLaw(None, q, k, lti_filter(k.causal), -1.0, "inversion", ())
    if name == "p":
        gamma = _gain("--gain", gain)
        if gamma == 0.0:                                  # L = 0 learns nothing (as ilc.gain = 0 on the arm)
            raise InvalidParameter("--gain: expected a non-zero learning gain, got 0")
        return p_law(nominal, q, gain=gamma, advance=m)
    if name == "pd":
        gp, gd = _gain("--gain", gain), _gain("--gain-d", gain_d)
        if gp == 0.0 and gd == 0.0:
            raise InvalidParameter("--gain, --gain-d: expected a non-zero gain of the two, got both 0")
        return pd_law(nominal, q, gain=gp, gain_d=gd, advance=m)
    if name == "lti":
        if l_num is None or l_den is None:
            raise InvalidParameter("--l-num/--l-den: expected both for --law lti, got "
                                   f"{'neither' if l_num is None and l_den is None else 'only one'}")
        factor = 1.0 if gain is None else _gain("--gain", gain)             # a factor on L, as ilc.gain on the arm
        if factor == 0.0:
            raise InvalidParameter("--gain: expected a non-zero factor on L, got 0")
        num = [factor * c for c in parse_coefficients("--l-num", l_num)]
        if max(abs(c) for c in num) > MAX_COEFFICIENT:                   # the bound holds for the scaled L too
            raise InvalidParameter(f"--gain: expected --gain x --l-num of magnitude <= {MAX_COEFFICIENT:g}, got "
                                   f"{max(abs(c) for c in num):g}")
        num = [c + 0.0 for c in num]                                       # no -0.0 in the law's JSON
        # the default advance is the nominal's relative degree, as ilc.advance on the arm (review finding: 0)
        return lti_law(q, num=num, den=parse_coefficients("--l-den", l_den),
                       advance=relative_degree(nominal) if m is None else m)
    if name == "gradient":
        beta = _gain("--gain", gain)
        if beta <= 0:
            raise InvalidParameter(f"--gain: expected a step size beta > 0 for the gradient law, got {beta:g}")
        return gradient_law(nominal, q, beta=beta)
    we, wdv, wv = _weights(weights)
    return norm_optimal_law(nominal, q, w_e=we, w_dv=wdv, w_v=wv)


def siso_case(*, plant_num: Any, plant_den: Any, dt_s: float, law: str, trial_samples: int,
              nominal_num: Any = None, nominal_den: Any = None, q: str | None = None, q_order: int | None = None,
              q_cutoff_hz: float | None = None, zero_phase: bool = False, **law_options: Any) -> LawVerdicts:
    """Validate a SISO case and return its :class:`~ilc_analysis.verdicts.law_convergence.LawVerdicts`.

    The nominal plant (from which the law is built) defaults to the plant.
    ``law_options`` are those of :func:`build_law` (gain, gain_d, advance, l_num, l_den, weights).
    """
    dt = bounded_float("dt_s", dt_s, *T_S, unit="s")
    n = bounded_int("--trial-samples", trial_samples, 2, MAX_TRIAL_SAMPLES)
    plant = _tf("--plant-num", plant_num, "--plant-den", plant_den, dt)
    if (nominal_num is None) != (nominal_den is None):
        raise InvalidParameter("--nominal-num/--nominal-den: expected both or neither, got only one")
    nominal = plant if nominal_num is None else _tf("--nominal-num", nominal_num, "--nominal-den", nominal_den, dt)
    filt = build_q(dt, q=q, order=q_order, cutoff_hz=q_cutoff_hz, zero_phase=zero_phase)
    the_law = build_law(law, nominal, filt, **law_options)
    if law != "inversion" and not stability_verdict(nominal).holds and law in ("gradient", "norm-optimal"):
        raise InvalidParameter(f"--nominal-den: expected a stable nominal plant for the {law} law, got "
                               f"{stability_verdict(nominal).reason}")
    return law_verdicts(the_law, plant, n, plant_label="the given plant (--plant-num/--plant-den)")


def _tf(num_flag: str, num: Any, den_flag: str, den: Any, dt: float) -> Any:
    if num is None or den is None:
        raise InvalidParameter(f"{num_flag}/{den_flag}: expected both, got {'neither' if num is den else 'only one'}")
    b, a = parse_coefficients(num_flag, num), parse_coefficients(den_flag, den)
    if a[0] == 0.0:
        raise InvalidParameter(f"{den_flag}: expected a non-zero leading coefficient, got {a[0]:g}")
    return tf_to_lti(num_flag, b, den_flag, a, dt)
