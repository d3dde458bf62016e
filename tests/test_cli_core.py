"""CLI contracts of `ctilc lemma`, `ctilc check`, `ctilc region` and exit codes."""

import io
import json
import subprocess
import sys

import pytest

from ctilc_runtime.cli import main


def _exit_code(argv: list[str]) -> int:
    """``main``'s exit status, as ``sys.exit(main())`` gives it (argparse's own errors exit through SystemExit)."""
    try:
        return main(argv, out=io.StringIO())
    except SystemExit as exc:
        return int(exc.code)


def run(*argv):
    out = io.StringIO()
    code = main(list(argv), out=out)
    return code, out.getvalue()


def run_process(*argv):
    """Run the real console entry point in a subprocess (stderr, exit codes, no traceback)."""
    return subprocess.run([sys.executable, "-m", "ctilc_runtime.cli", *argv], capture_output=True, text=True)


def test_lemma_json_contract():
    code, text = run("lemma", "--json")
    d = json.loads(text)
    assert code == 0 and d["proven"] is True
    for key in ("G", "Gr"):
        assert set(d[key]) >= {"relative_degree", "minimum_phase", "zeros", "proven"}
        assert all(isinstance(z, str) for z in d[key]["zeros"])
    assert d["G"]["relative_degree"] == 1 and d["Gr"]["relative_degree"] == 0
    items = {i["id"]: i for i in d["items"]}
    for need in ("G_bar", "Gr_bar", "A1", "A2", "eq10", "eq10_bound"):
        assert set(items[need]) >= {"id", "printed", "derived", "agrees_with_paper"}


def test_check_json_contract_paper_joint():
    code, text = run("check", "--kp", "3600", "--kd", "120", "--T", "0.001", "--json")
    d = json.loads(text)
    assert code == 0 and d["critically_damped"] is True
    for key, rd in (("G", 1), ("Gr", 0)):
        g = d[key]
        assert g["relative_degree"] == rd and g["minimum_phase"] and g["stable"]
        assert all(len(z) == 2 for z in g["zeros"] + g["poles"])


def test_check_fails_with_exit_1_for_nonminimum_phase_gains():
    code, text = run("check", "--kp", "1", "--kd", "0.05", "--T", "1", "--json")
    d = json.loads(text)
    assert code == 1 and d["critically_damped"] is False and d["Gr"]["minimum_phase"] is False


@pytest.mark.parametrize("args,needle", [
    (["--kp", "-1", "--kd", "1", "--T", "1e-3"], "kp: expected a finite number > 0"),
    (["--kp", "1", "--kd", "0", "--T", "1e-3"], "kd: expected a finite number > 0"),
    (["--kp", "1", "--kd", "1", "--T", "-1e-3"], "T: expected a finite number > 0"),
    (["--kp", "inf", "--kd", "1", "--T", "1e-3"], "kp: expected a finite number"),
    (["--kp", "nan", "--kd", "1", "--T", "1e-3"], "kp: expected a finite number"),
    (["--kp", "abc", "--kd", "1", "--T", "1e-3"], "argument --kp: invalid float value"),
    (["--kd", "1", "--T", "1e-3"], "required: --kp"),
])
def test_check_bad_input_exit_2_one_line_no_traceback(args, needle, capsys):
    # In this process (main() is what the console script calls); the real process once, below.
    code = _exit_code(["check", *args])
    err = capsys.readouterr().err
    assert code == 2
    assert needle in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("args,needle", [
    (["--kp", "-1", "--kd", "1", "--T", "1e-3"], "kp: expected a finite number > 0"),
    (["--kp", "abc", "--kd", "1", "--T", "1e-3"], "argument --kp: invalid float value"),
])
def test_check_bad_input_as_a_process(args, needle):
    proc = run_process("check", *args)
    assert proc.returncode == 2
    assert needle in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_region_json_and_png(tmp_path):
    code, text = run("region", "--json", "--out", str(tmp_path), "--n-zeta", "5", "--n-wnT", "9")
    d = json.loads(text)
    assert code == 0
    kinds = {(m["system"], m["method"]) for m in d["maps"]}
    assert kinds == {(s, m) for s in ("G", "Gr") for m in ("impulse", "zoh", "tustin")}
    png = (tmp_path / "region.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_proof_module_main_runs_standalone():
    proc = subprocess.run([sys.executable, "-m", "proofs.appendix_lemma", "--json"], capture_output=True, text=True)
    assert proc.returncode == 0 and json.loads(proc.stdout)["proven"] is True


@pytest.mark.parametrize("args,needle", [(["--n-zeta", "-3"], "--n-zeta: expected an integer in [2, 2000], got -3"),
                                         (["--n-wnT", "100000000"], "--n-wnT: expected an integer in [2, 2000]")])
def test_region_grid_sizes_are_bounded(args, needle):
    proc = run_process("region", *args)
    assert proc.returncode == 2 and needle in proc.stderr and "Traceback" not in proc.stderr
