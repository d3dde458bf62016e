"""Stated bounds of every user-facing number (the toolkit's numeric domain).

Inputs outside these closed ranges are refused at the boundary (CLI flags,
``--config``/``--set`` keys, sweep specs) before anything is computed or
allocated, with a one-line message naming the key.  The bounds are wide
enough for any physical robot-joint loop and narrow enough that the
double-precision computations stay meaningful:

* ``T_s`` in [1e-6, 1] s: below 1 µs the sampled poles e^{-wn T} of any
  gain in range sit within 1e-6 of z = 1 and the 1e-10 boundary
  tolerance of the verdicts (``properties.py``) is no longer small
  against their distance from the unit circle; subnormal periods (1e-320)
  would otherwise be evaluated as if T were 0.
* ``kp`` in [1e-6, 1e10] 1/s^2, ``kd`` in [1e-6, 1e5] 1/s: kp = 1e308
  overflows the balancing of the state-space loops; 1e10 is wn = 1e5 rad/s.
* cutoffs at least ``MIN_CUTOFF_T`` / T_s (wc T >= 2 pi 1e-6, poles of a
  Butterworth of order <= 10 still 1e-6 apart from z = 1) and below Nyquist.
* Runtime sizes (trial length, settle time, physics step, encoder bits,
  iterations, workers) are bounded so that one trial's records stay below
  a few hundred MB, and the whole experiment's cost below
  ``MAX_PHYSICS_STEPS`` (checked in ``ctilc_runtime.experiment.budget``).
"""

from __future__ import annotations

__all__ = ["T_S", "KP", "KD", "MIN_CUTOFF_T", "FILTER_ORDER", "INERTIA_RATIO", "DURATION_S", "SETTLE_S",
           "TIMESTEP_S", "MAX_SUBSTEPS", "ENCODER_BITS", "ITERATIONS", "WORKERS", "MAX_PHYSICS_STEPS",
           "GRID_POINTS", "MAX_SWEEP_POINTS", "ILC_GAIN", "ILC_ADVANCE", "TRIAL_SAMPLES", "TRIAL_SET_SAMPLES",
           "TRIAL_FILES", "TRIAL_VALUE_ABS", "SUBNORMAL", "DESIGN_DELAY_SAMPLES"]

#: Sampling period (s).
T_S = (1e-6, 1.0)
#: Proportional gain (1/s^2).
KP = (1e-6, 1e10)
#: Derivative gain (1/s).
KD = (1e-6, 1e5)
#: Smallest cutoff * T_s (dimensionless): cutoff_hz >= MIN_CUTOFF_T / T_s.
MIN_CUTOFF_T = 1e-6
#: Butterworth orders of Q_DOB and of the robust filter (``ilc_analysis.dob.observer.MAX_ORDER``).
FILTER_ORDER = (1, 10)
#: Inertia ratio alpha = M_true / M_nominal.
INERTIA_RATIO = (1e-3, 1e3)
#: Trial length (s), > 0 (multiple of T_s, >= 2 ramp_s: checked by the trajectory): 600 s at T = 1 ms is 6e5 samples, ~30 MB of records per trial.
DURATION_S = (0.0, 600.0)
#: Hold before a trial (s).
SETTLE_S = (0.0, 60.0)
#: MuJoCo physics step (s), at most one control period.
TIMESTEP_S = (1e-6, 1.0)
#: Physics steps per control period.
MAX_SUBSTEPS = 100
#: Encoder bits per motor revolution (2^bits counts held exactly in float64 up to 2^52).
ENCODER_BITS = (1, 32)
#: Trials per ILC configuration.
ITERATIONS = (2, 200)
#: Worker processes.
WORKERS = (1, 64)
#: Budget of one ``run``/``reproduce``: physics steps over every trial of every job
#: (1e6 steps are 250 s of simulated time at the default 0.25 ms step; the paper's
#: run, 37 trials of 4.5 s, needs 6.7e5).
MAX_PHYSICS_STEPS = 5_000_000
#: Points per axis of a grid flag (``region --n-zeta``, ...).
GRID_POINTS = (2, 2000)
#: Points of one sweep spec.
MAX_SWEEP_POINTS = 100_000
#: Learning gains of the P/PD-type laws and the gradient step (``ilc.gain``, ``ilc.gain_d``, ``ctilc ilc --gain``):
#: |gain| <= 1e12 (a larger gain overflows a trial's update within a few trials).
ILC_GAIN = (-1e12, 1e12)
#: Advance m of a learning filter (samples; ``ilc.advance``, ``ctilc ilc --advance``).
ILC_ADVANCE = (0, 50)
#: Samples of one logged trial (``learn``, ``validate``, ``import-bag``): 100 s at T = 1 ms.  Checked from the file's
#: size and line count before any number is parsed; the lifted identification of ``validate`` fits at most its
#: ``MAX_ENTRIES`` regression entries of a trial pair.
TRIAL_SAMPLES = (2, 100_000)
#: Samples of all trials of one set together (e.g. 1000 trials of 2 s at 1 kHz); ~400 MB of float64 cells for six joints.
TRIAL_SET_SAMPLES = 2_000_000
#: Trial files in one set.
TRIAL_FILES = 10_000
#: Largest |value| of a logged cell (rad, rad/s^2, N m) and of a coupling entry: beyond it no arm's data, and sums
#: of squares over a trial stay far from overflow.
TRIAL_VALUE_ABS = 1e6
#: Smallest normal double: non-zero magnitudes below it (subnormals) are refused everywhere.
SUBNORMAL = 2.2250738585072014e-308
#: Delay (samples) a gain design (``ctilc design``, the default gains of another arm) accepts: its exact
#: robust-stability test in the inertia ratio solves ~40 generalized eigenproblems of 2 n^2 states per joint,
#: n = 5 + delay loop states, a cost of O((5 + delay)^6): 0.04 s each at delay 10, 1 s at 20, ~2 min at 50
#: (measured; issue 27: delay 20 took 274 s, 50 ran past 300 s inside one uninterruptible LAPACK call).  At 12
#: the RA605's design takes ~30 s.  Larger delays need the gains given (pd.kp, pd.kd, dob.cutoff_hz,
#: ilc.robust_cutoff_hz); ``analyze`` and ``run`` accept the full [0, 50].
DESIGN_DELAY_SAMPLES = (0, 12)
