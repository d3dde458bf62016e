"""Numbers of the paper's experimental setup (Section IV and Table 1).

These are data, not equations: the loops built from them are derived, not
transcribed.
"""

from __future__ import annotations

__all__ = [
    "SAMPLING_PERIOD_S", "KP", "KD", "NATURAL_FREQUENCY_RAD_S", "DOB_ORDER",
    "DOB_CUTOFF_HZ", "ROBUST_CUTOFF_HZ", "GEAR_RATIOS", "GEAR_RATIOS_VENDOR",
    "ENCODER_BITS", "TABLE1", "CONFIGURATIONS", "N_JOINTS",
]

N_JOINTS = 6
SAMPLING_PERIOD_S = 1e-3
KP: tuple[float, ...] = (3600.0, 1600.0, 1225.0, 2500.0, 5625.0, 11025.0)
KD: tuple[float, ...] = (120.0, 80.0, 70.0, 100.0, 150.0, 210.0)
#: The paper states these; a test checks that they follow from KP, KD.
NATURAL_FREQUENCY_RAD_S: tuple[float, ...] = (60.0, 40.0, 35.0, 50.0, 75.0, 105.0)
DOB_ORDER = 2
DOB_CUTOFF_HZ: tuple[float, ...] = (15.0, 15.0, 8.0, 15.0, 30.0, 30.0)
ROBUST_CUTOFF_HZ: tuple[float, ...] = (20.0, 13.0, 20.0, 10.0, 13.0, 13.0)
GEAR_RATIOS: tuple[float, ...] = (80.0, 100.0, 80.0, 81.0, 80.0, 50.0)
#: HIWIN driver configuration (J4 = 108 disagrees with the paper's 81).
GEAR_RATIOS_VENDOR: tuple[float, ...] = (80.0, 100.0, 80.0, 108.0, 80.0, 50.0)
ENCODER_BITS = 17

CONFIGURATIONS: tuple[str, ...] = ("CT", "CT+DOB", "CT+DOB+Ctrl-ILC", "CT+DOB+Cmd-ILC")

#: Table 1 of the paper: max and RMS tracking error in degrees per joint.
TABLE1: dict[str, dict[str, tuple[float, ...]]] = {
    "CT": {"max_deg": (0.041, 0.090, 0.409, 0.312, 0.293, 0.391),
           "rms_deg": (0.022, 0.025, 0.174, 0.131, 0.124, 0.098)},
    "CT+DOB": {"max_deg": (0.026, 0.058, 0.123, 0.156, 0.137, 0.115),
               "rms_deg": (0.008, 0.023, 0.051, 0.063, 0.047, 0.045)},
    "CT+DOB+Ctrl-ILC": {"max_deg": (0.031, 0.039, 0.092, 0.107, 0.114, 0.111),
                        "rms_deg": (0.006, 0.015, 0.030, 0.050, 0.039, 0.036)},
    "CT+DOB+Cmd-ILC": {"max_deg": (0.033, 0.040, 0.092, 0.109, 0.118, 0.123),
                       "rms_deg": (0.007, 0.015, 0.032, 0.049, 0.040, 0.036)},
}
