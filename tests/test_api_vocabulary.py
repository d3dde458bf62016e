"""One vocabulary across the Python API and the CLI, and an API that extends.

* verdicts say ``holds``; the old names (``passes``, ``usable``, ``kind``)
  still work, warn, and give the same values;
* laws say ``ilc_type`` (control/command, or None for a plain SISO plant);
  the JSON of a law keeps its ``kind`` key (a contract);
* result objects have a short ``repr`` and an HTML summary;
* systems convert to python-control explicitly (``to_control``);
* arguments are named as the function calls them, a wrong unit warns;
* the CLI says ``--dt-s`` / ``--duration-s`` / ``--ilc-type``; the old
  flags are hidden aliases that give identical results; every ``--help``
  is plain text with one example that parses.
"""

from __future__ import annotations

import io
import json
import re
import warnings

import control
import numpy as np
import pytest
import scipy.signal as sig

import ilc_analysis as ia
from ilc_analysis.exceptions import CtilcDeprecationWarning, ImplausibleSamplingWarning, InvalidParameter
from ilc_analysis.verdicts.operating_point import PointParams, evaluate_point

DT = 1e-3


def _law_and_plants():
    g = ia.PdGains(3600, 120)
    dob = ia.discretize_dob(ia.design_q(2, 15.0), dt_s=DT)
    law = ia.make_law("control", ia.impulse_invariant(ia.loop_G(g), DT), ia.robust_filter(2, 20.0, DT))
    ratios = (0.6, 1.0, 1.6, 2.4)
    return law, [ia.sampled_loop(g, dob, dt_s=DT, alpha=a) for a in ratios], ratios


# ------------------------------------------------------------------ verdict vocabulary
def test_gain_check_says_holds_and_the_old_names_warn_but_agree():
    ok, bad = ia.check_gain_pair(3600, 120, DT), ia.check_gain_pair(1.0, 0.05, 1.0)
    for c in (ok, bad):
        with pytest.warns(CtilcDeprecationWarning, match="passes is deprecated; use .lemma_holds"):
            assert c.passes == c.lemma_holds
        with pytest.warns(CtilcDeprecationWarning, match="usable is deprecated; use .holds"):
            assert c.usable == c.holds
    assert ok.holds and ok.lemma_holds
    # the JSON contract keeps its keys, with the new attributes behind them
    assert ok.to_dict()["passes"] is True and ok.to_dict()["usable"] is True
    assert bad.to_dict()["usable"] is bad.holds and bad.to_dict()["passes"] is bad.lemma_holds


def test_point_verdicts_say_holds():
    p = evaluate_point(PointParams(kp=3600.0, kd=120.0, dt_s=1e-3, dob_order=2, dob_cutoff_hz=15.0,
                                   robust_order=2, robust_cutoff_hz=20.0))
    with pytest.warns(CtilcDeprecationWarning):
        assert p.passes is p.holds
    assert p.to_dict()["passes"] is p.holds and p.holds == (not p.failed)


# ------------------------------------------------------------------ ilc_type
def test_laws_say_ilc_type_and_kind_is_a_deprecated_alias():
    q = ia.robust_filter(2, 20.0, DT)
    plant = ia.from_zpk([], [0.5], 0.5, dt_s=DT)
    law = ia.p_law(plant, q, gain=0.5, ilc_type="command")
    assert law.ilc_type == "command" and law.to_dict()["kind"] == "command"
    with pytest.warns(CtilcDeprecationWarning, match="kind is deprecated; use .ilc_type"):
        assert law.kind == "command"
    with pytest.warns(CtilcDeprecationWarning, match="the law argument kind is deprecated; use ilc_type"):
        old = ia.pd_law(plant, q, gain=0.5, gain_d=0.1, kind="control")
    assert old.ilc_type == "control"
    with pytest.warns(CtilcDeprecationWarning):
        siso = ia.gradient_law(plant, q, beta=0.5, kind="siso")
    assert siso.ilc_type is None and siso.to_dict()["kind"] == "siso"     # the JSON keeps "siso"
    assert ia.norm_optimal_law(plant, q, w_dv=1e-3).to_dict()["kind"] == "siso"
    with pytest.raises(InvalidParameter, match=r"^ilc_type: expected 'control', 'command' or None, got 'ctrl'$"):
        ia.p_law(plant, q, gain=0.5, ilc_type="ctrl")
    with pytest.raises(InvalidParameter, match=r"^ilc_type: expected 'control' or 'command', got None$"):
        ia.make_law(None, plant, q)


def test_every_law_is_exported_from_the_package_and_from_ilc():
    import ilc_analysis.ilc as ilc

    for name in ("make_law", "p_law", "pd_law", "lti_law", "gradient_law", "norm_optimal_law", "configured_law"):
        assert name in ilc.__all__, name
    for name in ("make_law", "p_law", "pd_law", "lti_law", "gradient_law", "norm_optimal_law"):
        assert name in ia.__all__ and getattr(ia, name).__doc__, name


# ------------------------------------------------------------------ results
def test_result_objects_have_a_short_repr_and_an_html_summary():
    law, plants, _ = _law_and_plants()
    objects = [ia.check_gain_pair(3600, 120, DT), ia.analyze(), ia.convergence(law, plants[0]),
               ia.worst_case(law, plants), ia.law_verdicts(law, plants[0], 300), law]
    for obj in objects:
        text = repr(obj)
        # one line, at most MAX_REPR_CHARS, no array printed element by element
        assert "\n" not in text and len(text) <= 300 and "array(" not in text, text
        assert text.startswith(type(obj).__name__ + "("), text
        page = obj._repr_html_()
        assert page.startswith("<table>") and type(obj).__name__ in page
    c = objects[0]
    assert repr(c) == "GainCheck(kp=3600, kd=120, dt_s=0.001, zeta=1, lemma_holds=True, holds=True)"


def test_analyze_defaults_to_the_papers_setup_and_refuses_a_dict():
    assert len(ia.analyze().joints) == 6
    with pytest.raises(TypeError, match=r"^config: expected a Config \(ilc_analysis.load_config\), got dict$"):
        ia.analyze({"pd": {}})


def test_help_of_load_config_is_short():
    import pydoc

    assert len(pydoc.render_doc(ia.load_config)) < 3000         # was 8 KB: the schema sat in the signature


def test_version_is_one_figure_for_both_packages():
    import ctilc_runtime

    assert re.fullmatch(r"\d+\.\d+\.\d+", ia.__version__)
    assert ctilc_runtime.__version__ == ia.__version__


# ------------------------------------------------------------------ conversions
def test_control_tf_of_to_control_has_the_same_response():
    """``control.tf`` refuses foreign objects; ``to_control()`` is the documented conversion.  The response
    is compared with scipy's own evaluation of the realization (independent of ``Lti.freqresp``)."""
    g = ia.sampled_loop(ia.PdGains(3600, 120), ia.discretize_dob(ia.design_q(2, 15.0), dt_s=DT), dt_s=DT)
    with pytest.raises(TypeError):
        control.tf(g)
    tf = control.tf(g.to_control())
    w = np.geomspace(1.0, 0.9 * np.pi / DT, 50)
    _, ref = sig.dfreqresp(g.to_scipy(), w * DT)
    got = np.array([complex(tf(np.exp(1j * x * DT))) for x in w])
    # polynomial (tf) form of an order-5 loop with poles near z = 1: agreement to ~1e-7 relative is what
    # double precision leaves after ss2tf (the state-space forms agree to ~1e-12)
    assert np.allclose(got, ref, rtol=1e-6, atol=1e-9)
    back = ia.Lti.from_control(tf)
    assert np.allclose(back.freqresp(w), ref, rtol=1e-6, atol=1e-9)


# ------------------------------------------------------------------ arguments
def test_function_errors_name_the_functions_arguments():
    with pytest.raises(InvalidParameter, match=r"^cutoff_hz: expected below the Nyquist frequency 500 Hz, got 600$"):
        ia.robust_filter(2, 600.0, DT)
    with pytest.raises(InvalidParameter, match=r"^order: "):
        ia.robust_filter(0, 10.0, DT)
    with pytest.raises(InvalidParameter, match=r"^dt_s: "):
        ia.robust_filter(2, 10.0, -1.0)
    with pytest.raises(InvalidParameter, match=r"^dt_s: expected a finite number > 0, got -1"):
        ia.check_gain_pair(3600, 120, -1.0)
    # through the configuration, the message names the configuration keys instead
    from ilc_analysis.analysis import _q_of

    cfg = ia.load_config(None, ["ilc.robust_order=2", "ilc.robust_cutoff_hz=0.001"])
    with pytest.raises(InvalidParameter, match=r"^ilc\.robust_order, ilc\.robust_cutoff_hz\[0\]: expected a "
                                               r"Butterworth Q of order 2 realizable at 0.001 Hz"):
        _q_of(cfg, 0)


def test_a_period_in_the_wrong_unit_warns_and_a_plausible_one_does_not():
    with pytest.warns(ImplausibleSamplingWarning, match=r"^dt_s: wn\*T = 120 > 1 .*is T in seconds\?$"):
        ia.check_gain_pair(3600, 120, 2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ImplausibleSamplingWarning)
        ia.check_gain_pair(3600, 120, DT)               # wn T = 0.06, the paper's
        ia.check_gain_pair(1e6, 2e3, 1e-3)              # wn T = 1.0 exactly: the boundary is allowed


# ------------------------------------------------------------------ worst case over plants
def _independent_peak(law, plant, w):
    """max |Q (1 - P / P_nom)| on a grid, with scipy alone (the inversion law: z L P = P / P_nom)."""
    _, q = sig.sosfreqz(law.q.sos, worN=w * DT)
    _, p = sig.dfreqresp(plant.to_scipy(), w * DT)
    nominal = ia.impulse_invariant(ia.loop_G(ia.PdGains(3600, 120)), DT)
    _, pn = sig.dfreqresp(nominal.to_scipy(), w * DT)
    return float(np.max(np.abs(q * (1.0 - p / pn))))


def test_worst_case_is_the_largest_and_each_bound_is_above_an_independent_grid():
    law, plants, ratios = _law_and_plants()
    wc = ia.worst_case(law, plants, labels=[f"alpha = {a:g}" for a in ratios])
    w = np.geomspace(0.1, 0.999 * np.pi / DT, 4000)
    peaks = [_independent_peak(law, p, w) for p in plants]
    # the ratios were chosen so that the smallest and the largest peak are different plants
    assert int(np.argmin(peaks)) != int(np.argmax(peaks))
    assert wc.worst == int(np.argmax(peaks)) and wc.worst_label == f"alpha = {ratios[int(np.argmax(peaks))]:g}"
    for peak, cond in zip(peaks, wc.conditions):
        # a certified upper end is never below a grid value (1e-9: the norm's own stated gap)
        assert cond.hinf_upper >= peak * (1 - 1e-9)
        assert cond.hinf_upper <= peak * (1 + 1e-2)     # and the grid is dense enough to be within 1 %
    assert wc.holds == all(c.hinf_upper < 1 for c in wc.conditions)
    with pytest.raises(InvalidParameter, match=r"^labels: expected one label per plant \(4\), got 1$"):
        ia.worst_case(law, plants, labels=["one"])


def test_law_condition_figure_draws_every_plant_and_marks_the_worst():
    from ctilc_runtime.report.plots_law import law_condition_figure

    law, plants, ratios = _law_and_plants()
    fig, wc = law_condition_figure(law, plants, labels=[f"alpha = {a:g}" for a in ratios])
    lines = fig.axes[0].lines
    assert len(lines) == len(plants) + 1                      # one per plant and the 0 dB limit
    widths = [ln.get_linewidth() for ln in lines[:-1]]
    assert widths.index(max(widths)) == wc.worst and widths.count(max(widths)) == 1
    assert np.all(np.asarray(lines[-1].get_ydata()) == 0.0)


# ------------------------------------------------------------------ CLI vocabulary and help
def _main(*argv):
    from ctilc_runtime.cli import main

    out = io.StringIO()
    return main(list(argv), out=out), out.getvalue()


@pytest.mark.parametrize("new,old", [
    (["check", "--kp", "3600", "--kd", "120", "--dt-s", "0.001", "--json"],
     ["check", "--kp", "3600", "--kd", "120", "--T", "0.001", "--json"]),
    (["dob", "--order", "2", "--cutoff-hz", "20", "--dt-s", "0.002", "--json"],
     ["dob", "--order", "2", "--cutoff-hz", "20", "--T", "0.002", "--json"]),
    (["ilc", "--plant-num", "0,1", "--plant-den", "1,-0.9", "--dt-s", "0.001", "--law", "p", "--gain", "0.5",
      "--trial-samples", "200", "--json"],
     ["ilc", "--plant-num", "0,1", "--plant-den", "1,-0.9", "--dt", "0.001", "--law", "p", "--gain", "0.5",
      "--trial-samples", "200", "--json"]),
])
def test_old_flags_are_hidden_aliases_with_identical_results(new, old):
    assert _main(*new) == _main(*old)


def test_old_and_new_flag_together_are_refused(capsys):
    with pytest.raises(SystemExit) as exc:
        _main("check", "--kp", "3600", "--kd", "120", "--T", "0.001", "--dt-s", "0.001")
    assert exc.value.code == 2
    assert "argument --dt-s: not allowed with argument --T" in capsys.readouterr().err


def test_a_message_names_the_flag_the_user_typed(capsys):
    from ctilc_runtime.cli import main

    for flag in ("--dt-s", "--T"):
        assert main(["check", "--kp", "3600", "--kd", "120", flag, "-1"], out=io.StringIO()) == 2
        assert capsys.readouterr().err == f"ctilc check: error: {flag}: expected a finite number > 0, got -1\n"
    with pytest.raises(SystemExit):
        main(["check", "--kp", "3600", "--kd", "120"], out=io.StringIO())
    assert capsys.readouterr().err.endswith("error: the following arguments are required: --dt-s\n")


def test_every_help_is_plain_text_with_an_example_that_parses():
    from ctilc_runtime.cli import COMMANDS, EXAMPLES, build_parser

    parser = build_parser()
    subs = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices
    assert set(EXAMPLES) == set(COMMANDS)
    for name in COMMANDS:
        text = subs[name].format_help()
        assert re.search(r"``|:(func|mod|class|meth|attr|data):`", text) is None, name
        assert f"example:\n  {EXAMPLES[name]}" in text, name
        for hidden in ("--T ", "--dt ", "--duration ", "--kind ", "--type "):
            assert hidden not in text.split("example:")[0], (name, hidden)
        argv = EXAMPLES[name].split()
        assert argv[:2] == ["ctilc", name]
        parser.parse_args(argv[1:])                  # exits 2 (SystemExit) on a broken example


def test_design_q_and_import_bag_take_the_new_names():
    from ctilc_runtime.cli import build_parser

    p = build_parser()
    a = p.parse_args(["design-q", "--ilc-type", "control", "--duration-s", "1"])
    b = p.parse_args(["design-q", "--type", "control", "--duration", "1"])
    assert (a.ilc_type, a.duration_s) == (b.ilc_type, b.duration_s) == ("control", "1")
    c = p.parse_args(["import-bag", "x.mcap", "--ilc-input", "/u", "--trial-marker", "/m", "--ilc-type", "command",
                      "--dt-s", "0.001", "--out", "o"])
    d = p.parse_args(["import-bag", "x.mcap", "--ilc-input", "/u", "--trial-marker", "/m", "--kind", "command",
                      "--dt-s", "0.001", "--out", "o"])
    assert c.ilc_type == d.ilc_type == "command"


def _changelog_moves() -> list[tuple[str, str]]:
    """The moved-module table of CHANGELOG.md (the documented promise, read independently of the code)."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "CHANGELOG.md").read_text()
    return [tuple(re.findall(r"`([^`]+)`", line)) for line in text.splitlines()
            if re.match(r"\| `(ilc_analysis|ctilc_runtime)\.[\w.]+` \| `", line)]


def test_every_moved_module_still_imports_as_the_new_one_with_a_warning():
    """Every old path of the table: a sub-package of its own now (ilc_analysis.dob, ...), or it imports as
    the new module itself after a CtilcDeprecationWarning (in a fresh interpreter: none imported before)."""
    import subprocess
    import sys

    moves = _changelog_moves()
    assert len(moves) >= 40
    script = "\n".join([
        "import importlib, importlib.util, warnings",
        "from ilc_analysis.exceptions import CtilcDeprecationWarning",
        f"moves = {moves!r}",
        "aliased = 0",
        "for old, new in moves:",
        "    if importlib.util.find_spec(old).origin is not None:",
        "        continue                      # a sub-package of the new layout has the name",
        "    with warnings.catch_warnings():",
        "        warnings.simplefilter('error')",
        "        try:",
        "            importlib.import_module(old)",
        "            raise SystemExit(f'no warning for {old}')",
        "        except CtilcDeprecationWarning as w:",
        "            assert new in str(w), (old, str(w))",
        "    with warnings.catch_warnings():",
        "        warnings.simplefilter('ignore')",
        "        assert importlib.import_module(old) is importlib.import_module(new), (old, new)",
        "    aliased += 1",
        "print('ok', aliased)",
    ])
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.split() == ["ok", "37"], proc.stdout + proc.stderr[-2000:]


@pytest.mark.parametrize("flag", ["--ilc-type", "--kind"])
def test_import_bag_names_the_ilc_type_flag_typed(flag, tmp_path, capsys):
    import io

    from ctilc_runtime.cli import main

    argv = ["import-bag", str(tmp_path / "x.mcap"), "--ilc-input", "/a", "--trial-marker", "/b", flag, "foo",
            "--dt-s", "0.001", "--out", str(tmp_path / "t")]
    assert main(argv, out=io.StringIO()) == 2
    err = capsys.readouterr().err
    assert f"error: {flag}: expected 'control' or 'command', got 'foo'" in err and len(err.splitlines()) == 1


def test_deprecation_warnings_point_at_the_users_line_and_show_by_default(tmp_path):
    """Python shows a DeprecationWarning by default only where __main__ triggers it: each warning must be
    attributed to the user's line, not to the toolkit's frame that raised it."""
    import subprocess
    import sys

    script = tmp_path / "user_script.py"
    script.write_text("from ilc_analysis import from_zpk, unit_filter, p_law, check_gain_pair\n"
                      "law = p_law(from_zpk([], [0.5], 0.5, dt_s=1e-3), unit_filter(1e-3), gain=0.8, kind='control')\n"
                      "g = check_gain_pair(3600.0, 120.0, 1e-3)\n"
                      "g.usable\n"
                      "import ilc_analysis.laws\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)   # default filters
    assert proc.returncode == 0, proc.stderr
    for line in (2, 4, 5):
        assert f"user_script.py:{line}: CtilcDeprecationWarning" in proc.stderr, proc.stderr


def test_importing_the_runtime_package_stays_light():
    """``import ctilc_runtime`` (what the console script does before it installs its signal handling) loads
    neither the analysis nor scipy or MuJoCo: a Ctrl-C during start-up must end in one line.  The old-path
    finder it installs defers its import until an old path is asked for."""
    import subprocess
    import sys

    code = "import ctilc_runtime, sys; print(sorted(m for m in ('ilc_analysis', 'scipy', 'mujoco') if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == "[]", proc.stdout + proc.stderr


def test_make_law_takes_its_old_keyword_and_convergence_names_the_plant():
    import warnings

    import control

    from ilc_analysis import convergence, from_zpk, make_law, robust_filter
    from ilc_analysis.exceptions import CtilcDeprecationWarning

    p = from_zpk([], [0.5], 0.5, dt_s=1e-3)
    q = robust_filter(order=2, cutoff_hz=50.0, dt_s=1e-3)
    with pytest.warns(CtilcDeprecationWarning, match=r"make_law\(kind=\.\.\.\)"):
        old = make_law(kind="control", plant_nominal=p, q=q)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = make_law("control", p, q)
    assert convergence(old, p).hinf == convergence(new, p).hinf          # the same law
    with pytest.raises(InvalidParameter, match=r"^plant: expected a discrete-time system"):
        convergence(new, control.tf([1], [1, 1]))
    with pytest.raises(InvalidParameter, match=r"^plant: expected the law's sampling period dt_s = 0.001 s, got 0.002 s"):
        convergence(new, control.tf([0.5], [1, -0.5], 0.002))
