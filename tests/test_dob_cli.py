"""``ctilc dob``: the JSON contract, exit codes and one-line errors.

Numbers are checked against closed forms (Butterworth order 2: the filters'
pole -sqrt(2) wc) or against the library call the command wraps; the
analysis itself is tested in test_dob_numeric.py.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from ctilc_runtime.cli import main


def _exit_code(argv: list[str]) -> int:
    """``main``'s exit status, as ``sys.exit(main())`` gives it (argparse's own errors exit through SystemExit)."""
    try:
        return main(argv, out=io.StringIO())
    except SystemExit as exc:
        return int(exc.code)


def run(argv: list[str]) -> tuple[int, str]:
    buf = io.StringIO()
    code = main(["dob", *argv], out=buf)
    return code, buf.getvalue()


def test_filter_contract_for_the_paper_filter() -> None:
    code, text = run(["--order", "2", "--cutoff-hz", "15", "--json"])
    assert code == 0
    data = json.loads(text)
    assert data["order"] == 2 and data["relative_degree"] == 2 and data["proper"] is True
    f1, f2 = data["filters"]["Qs2_over_1mQ"], data["filters"]["Q_over_1mQ"]
    assert (f1["proper"], f1["relative_degree"], f2["proper"], f2["relative_degree"]) == (True, 0, True, 2)
    wc = 2 * np.pi * 15.0
    # Closed form: Q s^2/(1-Q) = wc^2 s/(s + sqrt2 wc), Q/(1-Q) = wc^2/(s (s + sqrt2 wc)); JSON keeps 12 digits.
    np.testing.assert_allclose(f1["poles"], [[-np.sqrt(2) * wc, 0.0]], rtol=1e-10)
    np.testing.assert_allclose(sorted(f2["poles"]), [[-np.sqrt(2) * wc, 0.0], [0.0, 0.0]], rtol=1e-10, atol=1e-9)


def test_order_one_is_not_proper_and_exits_1() -> None:
    code, text = run(["--order", "1", "--cutoff-hz", "15", "--json"])
    data = json.loads(text)
    assert code == 1 and data["proper"] is False
    f1 = data["filters"]["Qs2_over_1mQ"]
    assert (f1["proper"], f1["relative_degree"]) == (False, -1)   # Q s^2/(1-Q) = wc s: a differentiator


def test_gains_add_the_loops() -> None:
    code, text = run(["--order", "2", "--cutoff-hz", "15", "--kp", "3600", "--kd", "120", "--json"])
    data = json.loads(text)
    assert code == 0 and data["sampled_loop"]["stable"] and data["continuous_loop"]["internally_stable"]
    assert {m["kind"] for m in data["continuous_loop"]["modes"]} == {"stable", "cancelled"}


def test_text_output() -> None:
    code, text = run(["--order", "3", "--cutoff-hz", "20"])
    assert code == 0 and "verdict: both filters proper" in text and "integrator at s = 0" in text


@pytest.mark.parametrize("argv,fragment", [
    (["--order", "0", "--cutoff-hz", "15"], "order: expected an integer in [1, 10], got 0"),
    (["--order", "2", "--cutoff-hz", "0"], "--cutoff-hz: expected a finite number > 0, got 0"),
    (["--order", "2", "--cutoff-hz", "-3"], "--cutoff-hz: expected a finite number > 0, got -3"),
    (["--order", "2", "--cutoff-hz", "500"], "below the Nyquist frequency 500 Hz of dt_s = 0.001 s, got 500"),
    (["--order", "2", "--cutoff-hz", "300", "--T", "0.002"], "Nyquist frequency 250 Hz"),
    (["--order", "two", "--cutoff-hz", "15"], "order: expected an integer, got 'two'"),
    (["--order", "2", "--cutoff-hz", "fast"], "--cutoff-hz: expected a real number, got 'fast'"),
    (["--order", "2", "--cutoff-hz", "15", "--T", "x"], "T: expected a real number, got 'x'"),
    (["--order", "2", "--cutoff-hz", "15", "--kp", "3600"], "kd: expected a number"),
    (["--order", "2"], "--cutoff-hz: expected a value"),
    (["--max-cutoff", "--alpha-min", "0"], "--alpha-min: expected a value in [0.001, 1000], got 0"),
    (["--max-cutoff", "--delay-samples", "-1"], "--delay-samples: expected an integer in [0, 50], got -1"),
    (["--max-cutoff", "--alpha-min", "2", "--alpha-max", "1"], "--alpha-max: expected a value >= alpha_min"),
])
def test_bad_input_exits_2_with_one_line(argv: list[str], fragment: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, text = run(argv)
    err = capsys.readouterr().err
    assert code == 2 and text == ""
    assert err.count("\n") == 1 and fragment in err and "Traceback" not in err


def test_argparse_errors_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        run(["--order", "2", "--cutoff-hz", "15", "--method", "euler"])
    assert exc.value.code == 2 and capsys.readouterr().err.count("\n") == 1


def test_max_cutoff_for_given_gains() -> None:
    """--kp/--kd: one joint; the JSON carries the bound and the margins at --cutoff-hz."""
    from ilc_analysis.dob.cutoff import max_stable_cutoff
    from ilc_analysis.systems.pd_loops import PdGains

    code, text = run(["--max-cutoff", "--kp", "3600", "--kd", "120", "--alpha-min", "0.5", "--alpha-max", "2",
                      "--delay-samples", "1", "--cutoff-hz", "15", "--json"])
    data = json.loads(text)
    assert code == 0 and data["given_cutoffs_stable"] and len(data["joints"]) == 1
    j = data["joints"][0]
    ref = max_stable_cutoff(PdGains(3600, 120), alpha_min=0.5, alpha_max=2.0, delay_samples=1)
    # The command wraps this call; JSON rounds to 12 significant digits.
    assert abs(j["max_stable_cutoff_hz"] - ref.max_stable_cutoff_hz) < 1e-9 * ref.max_stable_cutoff_hz
    assert j["margins_at_cutoff"]["robustly_stable"] is True


def test_max_cutoff_paper_gains_with_two_samples_of_delay_exits_1(tmp_path) -> None:
    """Two samples of delay and alpha in [0.5, 2]: the paper's 30 Hz on joints 5 and 6 is unstable."""
    code, text = run(["--max-cutoff", "--alpha-min", "0.5", "--alpha-max", "2", "--delay-samples", "2"])
    assert code == 1 and text.count("joint ") == 6 and "UNSTABLE" in text


def test_max_cutoff_writes_figures(tmp_path) -> None:
    code, text = run(["--max-cutoff", "--kp", "3600", "--kd", "120", "--cutoff-hz", "15", "--json",
                      "--out", str(tmp_path)])
    figures = json.loads(text)["figures"]
    assert code == 0 and len(figures) == 2
    for f in figures:
        with open(f, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv,fragment", [
    (["dob", "--order", "2", "--cutoff-hz", "15", "--delay-samples", "2"], "--delay-samples: expected only together"),
    (["dob", "--order", "2", "--cutoff-hz", "15", "--out", "x"], "--out: expected only together with --max-cutoff"),
    (["dob", "--max-cutoff", "--phase-margin-deg", "200"], "--phase-margin-deg: expected a value in (0, 90)"),
])
def test_options_that_would_be_ignored_or_impossible_are_refused(argv, fragment, capsys):
    code = _exit_code(argv)                                    # what the console script calls
    err = capsys.readouterr().err
    assert code == 2 and fragment in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
