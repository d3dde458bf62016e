"""``ctilc ilc``: the JSON contract and the exit codes (0 monotone on the error, 1 not, 2 bad input).

References: closed forms for P = 0.1/(z - 0.9) worked here (see tests/test_laws.py):
P-type with gamma = 5 has ||1 - gamma z P||_inf = 4 and rho = |1 - 0.5| = 0.5.
"""

from __future__ import annotations

import io
import json

import pytest

from ctilc_runtime.cli import main

BASE = ["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--trial-samples", "100", "--json"]


def _run(*extra: str) -> tuple[int, dict]:
    buf = io.StringIO()
    code = main([*BASE, *extra], out=buf)
    return code, (json.loads(buf.getvalue()) if buf.getvalue() else {})


def test_json_contract_and_exit_1_when_not_monotone():
    code, d = _run("--law", "p", "--gain", "5")
    assert code == 1
    assert set(d["frequency_condition"]) >= {"hinf_lower", "hinf_upper", "holds"}
    assert set(d["lifted"]) >= {"N", "sigma_max_error", "sigma_max_input", "rho", "monotone_error",
                                "monotone_input", "asymptotic"}
    assert d["law"]["name"] == "p" and d["law"]["gain"] == 5.0 and d["law"]["advance"] == 1
    assert d["frequency_condition"]["hinf_upper"] == pytest.approx(4.0, rel=1e-6)
    assert d["lifted"]["rho"] == pytest.approx(0.5, rel=1e-12)
    assert d["lifted"]["N"] == 100 and d["lifted"]["asymptotic"] and not d["lifted"]["monotone_error"]


@pytest.mark.parametrize("extra", [
    ["--law", "p", "--gain", "1"],          # ||1 - z P||_inf = max(0/0.1, 1.8/1.9) = 0.947
    ["--law", "inversion", "--q-order", "2", "--q-cutoff-hz", "50", "--zero-phase"],
    ["--law", "norm-optimal", "--weights", "1,0.01,0"],
    ["--law", "gradient", "--gain", "1.5"],
    ["--law", "pd", "--gain", "1", "--gain-d", "0"],   # = the P-type law above
])
def test_exit_0_when_monotone_on_the_error(extra):
    code, d = _run(*extra)
    assert code == 0 and d["lifted"]["monotone_error"]


def test_deadbeat_diagonal_is_asymptotic_not_monotone():
    """gamma b = 1: rho = 0 (one-step on the diagonal) but 1 - 10 z P = -0.9/(z - 0.9) has norm 9."""
    code, d = _run("--law", "p", "--gain", "10")
    assert code == 1 and d["lifted"]["rho"] == pytest.approx(0.0, abs=1e-15) and d["lifted"]["asymptotic"]
    assert d["frequency_condition"]["hinf_upper"] == pytest.approx(9.0, rel=1e-6)


def test_nominal_differs_from_plant():
    """Inversion of a nominal 0.1/(z - 0.8) on the plant 0.1/(z - 0.9): 1 - (z - 0.8)/(z - 0.9) = -0.1/(z - 0.9),
    whose norm is 0.1/0.1 = 1 at w = 0: not < 1."""
    code, d = _run("--law", "inversion", "--nominal-num", "0.1", "--nominal-den", "1,-0.8")
    assert d["frequency_condition"]["hinf_upper"] == pytest.approx(1.0, rel=1e-6)
    assert not d["frequency_condition"]["holds"]


def test_lti_gain_scales_l_as_on_the_arm():
    """--gain with --law lti multiplies L (review finding: it was ignored).  Reference: L = g (static, advance
    0), Q = 1, P = 0.1/(z - 0.9): |E| = |1 - g P| peaks at z = -1 (P = -0.1/1.9): 1 + 0.1 g / 1.9."""
    import io
    import json

    from ctilc_runtime.cli import main

    for g in (1.0, 0.01):
        out = io.StringIO()
        main(["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "lti", "--l-num", "1",
              "--l-den", "1", "--gain", str(g), "--advance", "0", "--trial-samples", "50", "--json"], out=out)
        d = json.loads(out.getvalue())
        assert d["law"]["l_num"] == [g]
        assert d["frequency_condition"]["hinf_upper"] == pytest.approx(1 + 0.1 * g / 1.9, rel=1e-9)


def test_lti_default_advance_is_the_relative_degree():
    """As ilc.advance on the arm (review finding: 0).  Reference: P = 0.1/(z - 0.9) has relative degree 1;
    L = 1 (static): rho = |1 - h_1| = |1 - 0.1| = 0.9, the lifted diagonal."""
    import io
    import json

    from ctilc_runtime.cli import main

    out = io.StringIO()
    main(["ilc", "--plant-num", "0.1", "--plant-den", "1,-0.9", "--dt", "1e-3", "--law", "lti", "--l-num", "1",
          "--l-den", "1", "--trial-samples", "100", "--json"], out=out)
    d = json.loads(out.getvalue())
    assert d["law"]["advance"] == 1 and d["lifted"]["rho"] == pytest.approx(0.9, rel=1e-12)
