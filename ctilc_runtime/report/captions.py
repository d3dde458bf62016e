"""Figure captions in words: what each figure of the report shows and what to look at.

A caption names the curves it describes by their legend labels in single
typographic quotes, optionally followed by their line style in parentheses:
``‘α = 1’ (solid)``.  :func:`named_curves` reads them back, and
tests/test_captions.py checks, for every figure of the report, that each
named curve is drawn (a line with data carries that label) in the style the
caption gives -- so a caption cannot describe curves the figure does not have.
"""

from __future__ import annotations

import re

__all__ = ["CAPTIONS", "KEY_FIGURES", "caption", "named_curves", "STYLES"]

#: Style words of captions and the matplotlib line styles they mean.
STYLES = {"solid": "-", "dashed": "--", "dotted": ":", "dash-dotted": "-."}
_NAMED = re.compile(r"‘([^’]+)’(?:\s*\((solid|dashed|dotted|dash-dotted)\b)?")

#: The figures the report shows first (after the verdict), in this order; the others stay in their sections.
KEY_FIGURES = ("loop_bode.png", "zlp_disc.png", "coupled_sigma.png", "contraction_prediction.png",
               "fig7_rms_vs_iteration.png")

CAPTIONS: dict[str, str] = {
    "loop_bode.png": (
        "Bode diagram of each joint's sampled PD + DOB loop broken at the plant input, L = −βH with β = 1/α, at "
        "the configured computation delay: magnitude (dB, upper panel) and phase (deg, lower panel) at ‘α = 1’ "
        "(solid) and at the ‘arm inertia ratio’ (dashed; the end of the joint's range with the smaller phase "
        "margin, named in the title). The phase does not depend on α, so the two phase curves coincide. Marked: "
        "the ‘gain margin’ (bar from |L| up to ‘0 dB’ at the phase crossover), the ‘gain-reduction margin’ (bar "
        "from 0 dB up to |L| at the low-frequency phase crossover: with three integrators the loop is "
        "conditionally stable, so its gain may not drop by more either) and the ‘phase margin’ (bar from "
        "‘−180 deg’ to the phase at the gain crossover); each panel's box gives the numbers."),
    "zlp_disc.png": (
        "zLP(e^{jωT}) on the complex plane from 0.1 Hz to Nyquist, per joint, on the sampled PD + DOB loop at the "
        "inertia ratio the analysis found worst (in the title), against the shaded ‘convergence disc’ "
        "|1 − zLP| < 1. Below the robust filter's cutoff, ‘control, f ≤ Q cutoff’ (solid) and ‘command, f ≤ Q "
        "cutoff’ (solid), |Q| ≈ 1 and the condition ‖Q(1 − zLP)‖∞ < 1 needs the locus inside the disc; above "
        "it, ‘control, f > Q cutoff’ (dotted) and ‘command, f > Q cutoff’ (dotted), |Q| < 1 widens the disc to "
        "the radius 1/|Q|, so the locus may leave it. On the paper's impulse-invariant model the derived law "
        "gives zLP = 1 at every frequency, the centre of the disc (‘nominal: zLP = 1’)."),
    "coupled_sigma.png": (
        "Largest singular value of the coupled trial-to-trial operator Q(I − zLP_W) in dB against frequency, one "
        "panel per ILC type, with W = M⁻¹M₀ of the arm frozen at each trajectory sample: the ‘worst W sample’ "
        "(solid, bold) and the ‘other W samples’ (solid, thin grey), the ‘0 dB limit’ (‖E‖∞ = 1) and the "
        "‘certified peak’ (triangle: the certified upper bound of ‖E‖∞ at its frequency). Above 0 dB the "
        "error can grow from one trial to the next; the panel titles give the certified ‖Eʲ‖∞ of the powers and "
        "the first trial from which every trial reduces the error. Curves below −50 dB are drawn at the floor."),
    "contraction_prediction.png": (
        "Trial-to-trial contraction c = ‖e² − e¹‖ / ‖e¹ − e⁰‖ of the noise-free trials, per joint and ILC type: "
        "the ‘measured’ contraction on the simulated arm (black bar) against each prediction model (‘lti’, "
        "‘lti_friction’, ‘ltv’: markers, offset per model) with its band (‘lti band’, ‘lti_friction band’, "
        "‘ltv band’: the prediction ± the tolerance of the verdict). A filled marker is a validated joint, an "
        "open one a refuted or inconclusive joint; the model named in the panel title decides the runs' "
        "verdicts."),
    "ilc_condition.png": (
        "|Q(1 − zLP)| in dB against frequency, one panel per joint, for the control-based (blue) and "
        "command-based (red) law on the sampled PD + DOB loop at both ends of the joint's inertia-ratio range: "
        "‘control, sampled, largest ratio’ (solid), ‘control, sampled, smallest ratio’ (dashed), ‘command, "
        "sampled, largest ratio’ (solid) and ‘command, sampled, smallest ratio’ (dashed). On the paper's "
        "impulse-invariant model the derived law makes zLP = 1, so |Q(1 − zLP)| lies below the axis floor "
        "(−120 dB) and is only marked there (‘control, nominal: below axis floor’, ‘command, nominal: below axis "
        "floor’, triangles). Monotone convergence needs every curve below the ‘limit 0 dB’ line at every "
        "frequency; the panel titles give the certified worst ‖Q(1 − zLP)‖∞, control / command."),
    "robust_filters.png": (
        "Left: gain of each joint's robust filter Q in dB; right: gain of 1 − Q in dB, the fraction of a "
        "repetitive error the converged ILC leaves: small below the cutoff, ‘0 dB’ above it, where ILC stops "
        "learning. Joints with the same cutoff share one curve; the legend names the joints and the cutoff."),
    "pole_zero.png": (
        "Poles (‘poles’, x) and zeros (‘zeros’, o) of the sampled loop u_ILC → q̃ in the z-plane, one panel per "
        "joint, with the ‘unit circle’. The inset zooms on z = 1, where the PD double pole, the DOB poles and "
        "the lemma's zero z₀ sit close together; every pole must lie strictly inside the circle."),
    "dob_sensitivity.png": (
        "Gain of 1 − Q_DOB in dB (the disturbance sensitivity of eq. (6)) against frequency for each configured "
        "DOB cutoff; joints with the same cutoff share one curve (the legend lists the joints). Below the "
        "cutoff the DOB attenuates a disturbance by |1 − Q_DOB|; above it the curve reaches ‘0 dB’."),
    "dob_margins.png": (
        "Phase margin of the sampled PD + DOB loop at the plant input against the DOB cutoff, per joint: ‘PM at "
        "α = 1’ (solid) and the worst over the inertia-ratio range (dashed), with the toolkit's threshold "
        "(dashed grey), the configured cutoff (dotted black) and the largest stable cutoff (solid red). The "
        "sweep extends past the largest stable cutoff; a curve ends where the loop is no longer stable for every "
        "inertia ratio (marked x)."),
    "fig7_rms_vs_iteration.png": (
        "Paper Fig. 7: RMS tracking error of each joint against the ILC iteration (log scale). ‘CT’ (dotted) and "
        "‘CT+DOB’ (dashed) do not learn and are drawn as horizontal lines at their first trial; ‘Ctrl-ILC "
        "measured’ (solid, filled circles) and ‘Cmd-ILC measured’ (dashed, open squares) are offset by ±0.08 "
        "iteration so that equal values stay visible, beside the analysis' prediction ‘Ctrl-ILC predicted’ "
        "(solid, thin, +) and ‘Cmd-ILC predicted’ (dashed, thin, +). The ‘non-repetitive floor’ (dash-dotted) "
        "is the part of the error no ILC can remove."),
    "fig8_error_vs_time.png": (
        "Paper Fig. 8: tracking error against time at the table's iteration, one panel per joint: ‘CT’ (solid, "
        "grey), ‘CT+DOB’ (dash-dotted), ‘CT+DOB+Cmd-ILC’ (dashed) and ‘CT+DOB+Ctrl-ILC’ (dotted, drawn last, so "
        "it stays visible where the two ILC laws coincide)."),
    "laws_rms_vs_iteration.png": (
        "Every ILC law on the simulated arm: RMS tracking error against the iteration (log scale), top row "
        "control-based, bottom row command-based ILC, one column per joint; ‘inversion’ (solid, black) is the "
        "paper's law and the dotted grey ‘floor’ (dotted) the joint's non-repetitive floor. Gains come from "
        "stated rules on the nominal model (not tuned on these runs); a law whose curve flattens higher leaves "
        "more repetitive error, one that rises is not monotone."),
    "table1.png": "Paper Table 1 as computed here: RMS and maximum tracking error per joint and configuration, ours "
                  "above the paper's (grey rows).",
    "region.png": (
        "Stability region of the ILC condition over the gain plane: colour is the certified upper bound of "
        "‖Q(1 − zLP)‖∞; the contour at 1 separates convergent from non-convergent gains."),
}


def caption(name: str) -> str:
    """The caption of figure ``name`` (its file name), or a neutral sentence for a figure without one."""
    return CAPTIONS.get(name, f"Figure {name.rsplit('.', 1)[0].replace('_', ' ')}.")


def named_curves(text: str) -> list[tuple[str, str | None]]:
    """(label, matplotlib line style or None) of every curve ``text`` names (module docstring).

    Examples
    --------
    >>> named_curves("‘α = 1’ (solid) and the ‘0 dB’ line")
    [('α = 1', '-'), ('0 dB', None)]
    """
    return [(m.group(1), STYLES.get(m.group(2)) if m.group(2) else None) for m in _NAMED.finditer(text)]
