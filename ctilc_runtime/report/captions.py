"""Figure captions in words: what each figure of the report shows and what to look at."""

from __future__ import annotations

__all__ = ["CAPTIONS", "caption"]

CAPTIONS: dict[str, str] = {
    "ilc_condition.png": (
        "Magnitude of the ILC error operator Q(1 - zLP) against frequency, one panel per joint, control-based "
        "(blue) and command-based (red). Solid and dashed: the sampled PD + DOB loop at the largest and smallest "
        "inertia ratio of the joint's range; dotted: the nominal impulse-invariant plant, where zLP = 1 makes the "
        "operator vanish (drawn at the axis floor, listed as 'below axis floor'). Monotone convergence needs every "
        "curve below the black line |.| = 1 at every frequency."),
    "robust_filters.png": (
        "Left: gain of each joint's robust filter Q. Right: gain of 1 - Q, the fraction of a repetitive error the "
        "converged ILC leaves; it is small below the cutoff and reaches 1 above it, where ILC stops learning."),
    "pole_zero.png": (
        "Poles (x) and zeros (o) of the sampled loop u_ILC -> q~ in the z-plane, one panel per joint, with the unit "
        "circle. The inset zooms on z = 1, where the PD double pole, the DOB poles and the lemma's zero z0 sit "
        "close together; every pole must lie strictly inside the circle."),
    "dob_sensitivity.png": (
        "Gain of the DOB filter Q and of 1 - Q (the disturbance sensitivity) for each configured cutoff; joints "
        "with the same cutoff share one curve (the legend lists the joints). Below the cutoff the DOB rejects the "
        "disturbance by |1 - Q|."),
    "dob_margins.png": (
        "Worst phase margin of the sampled PD + DOB loop over the inertia ratio range, against the DOB cutoff, per "
        "joint, with the 30 deg threshold (dashed) and the configured cutoffs (dotted). The sweep extends past the "
        "largest stable cutoff; a curve ends where the loop is no longer stable for every inertia ratio (marked x)."),
    "fig7_rms_vs_iteration.png": (
        "Paper Fig. 7: RMS tracking error of each joint against the ILC iteration. CT (dotted) and CT+DOB (dashed) "
        "do not learn and are drawn as horizontal lines; both ILC laws start at the CT+DOB error and drop within "
        "one or two iterations to a plateau above the non-repetitive floor (dash-dotted); thin lines with + are "
        "the analysis' prediction. Ctrl-ILC (filled circles) and Cmd-ILC (open squares) are offset by 0.08 "
        "iteration so that equal values stay visible."),
    "fig8_error_vs_time.png": (
        "Paper Fig. 8: tracking error against time at the table's iteration, one panel per joint. CT (grey) is "
        "largest; CT+DOB (dash-dotted) removes most of it; the two ILC laws (Cmd-ILC dashed, Ctrl-ILC dotted, "
        "drawn on top) remove most of the rest and nearly coincide."),
    "laws_rms_vs_iteration.png": (
        "Every ILC law on the simulated arm (section laws): RMS tracking error against the iteration, top row "
        "control-based, bottom row command-based ILC, one column per joint, log scale; the dotted grey line is "
        "the joint's non-repetitive floor. Gains come from stated rules on the nominal model (not tuned on these "
        "runs); a law whose curve flattens higher leaves more repetitive error, one that rises is not monotone."),
    "table1.png": "Paper Table 1 as computed here: RMS and maximum tracking error per joint and configuration.",
    "region.png": (
        "Stability region of the ILC condition over the gain plane: colour is the certified upper bound of "
        "||Q(1 - zLP)||; the contour at 1 separates convergent from non-convergent gains."),
}


def caption(name: str) -> str:
    """The caption of figure ``name`` (its file name), or a neutral sentence for a figure without one."""
    return CAPTIONS.get(name, f"Figure {name.rsplit('.', 1)[0].replace('_', ' ')}.")
