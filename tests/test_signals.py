"""SIGTERM during ``ctilc reproduce`` and reruns into an output folder.

* SIGTERM is handled like SIGINT: the sections that completed are kept,
  report.json/md/html are written saying what is missing, the exit status
  is 143 (128 + SIGTERM), no traceback; the older complete report that
  was in the folder is gone (not left beside the new sections).
* A rerun into a folder ctilc wrote removes every file of the previous
  run (e.g. old ``trial_*.npz``); a refused input leaves it as it was; a
  foreign non-empty folder is refused.
"""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ctilc_runtime.cli import main
from ctilc_runtime.output import manifest
from ctilc_runtime.report import build
from ctilc_runtime.output.atomic import write_json, write_text

ROOT = Path(__file__).resolve().parents[1]


def _old_report(folder: Path) -> None:
    """An older complete report, written by ctilc (so listed in the folder's manifest)."""
    manifest.claim(folder)
    write_json(folder / "report.json", {"summary": {"complete": True, "all_pass": True}, "missing": []})
    write_text(folder / "report.md", "# ctilc reference report\n\nOLD COMPLETE REPORT\n")
    write_text(folder / "report.html", "<html>OLD COMPLETE REPORT</html>\n")
    write_json(folder / "sections" / "runs.json", {"old": True})
    write_text(folder / "runs" / "ct" / "trial_0007.npz", "old trial")
    manifest.release()


def test_sigterm_during_reproduce_keeps_sections_and_says_what_is_missing(tmp_path: Path) -> None:
    out = tmp_path / "report"
    _old_report(out)
    # One section after the other (the lemma first): the signal reaches a section computing in this process.
    # The pool's interrupt (its workers ended, what finished kept) is tests/test_reproduce.py's.
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
               CTILC_REPORT_WORKERS="1")
    # Exactly what the ``ctilc`` console script runs (``sys.exit(main())``).
    script = "import sys; from ctilc_runtime.cli import main; sys.exit(main())"
    proc = subprocess.Popen([sys.executable, "-c", script, "reproduce", "--quick", "--out", str(out)],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    # The first section of the new run on disk.
    def new_sections() -> list[Path]:                       # not the old report's sections/runs.json
        found = []
        for f in sorted((out / "sections").glob("*.json")):
            try:
                if '"old"' not in f.read_text():
                    found.append(f)
            except OSError:                                   # removed by the new run meanwhile
                pass
        return found

    while not (first := new_sections() if (out / "sections").is_dir() else []):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    first_name = first[0].stem
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 143, stderr                     # 128 + SIGTERM (15)
    assert "Traceback" not in stderr and len(stderr.splitlines()) == 1 and "interrupted" in stderr
    data = json.loads((out / "report.json").read_text())
    assert data["missing"] and data["summary"]["complete"] is False
    assert first_name in data and first_name not in data["missing"]
    assert (out / "sections" / f"{first_name}.json").exists()
    assert all((out / "sections" / f"{n}.json").exists() for n in data if n in build.SECTION_ORDER)
    md = (out / "report.md").read_text()
    assert "OLD COMPLETE REPORT" not in md and "INCOMPLETE" in md.splitlines()[4]   # under "## Findings"
    assert "OLD COMPLETE REPORT" not in (out / "report.html").read_text()
    assert not (out / "runs" / "ct" / "trial_0007.npz").exists()
    assert not (out / "sections" / "runs.json").exists() or "runs" not in data["missing"]
    assert not (out / manifest.PREVIOUS_NAME).exists()


def test_rerun_removes_the_previous_runs_files(tmp_path: Path) -> None:
    out = tmp_path / "d"
    _old_report(out)
    manifest.claim(out)
    write_text(out / "report.md", "new\n")
    manifest.release()
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()) == \
        [manifest.MANIFEST_NAME, "report.md"]
    assert manifest.listed(out) == ["report.md"]


def test_refused_input_leaves_the_previous_run_in_place(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "d"
    _old_report(out)
    before = sorted(manifest.listed(out))
    assert main(["analyze", "--set", "pd.kp=-1", "--out", str(out)], out=io.StringIO()) == 2
    assert sorted(manifest.listed(out)) == before and (out / "runs" / "ct" / "trial_0007.npz").exists()
    assert not (out / manifest.PREVIOUS_NAME).exists()
    capsys.readouterr()


def test_a_refused_input_creates_no_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", "--set", "pd.kp=-1", "--out", str(tmp_path / "new")], out=io.StringIO()) == 2
    assert not (tmp_path / "new").exists()
    capsys.readouterr()


def test_files_outside_the_folder_are_never_deleted(tmp_path: Path) -> None:
    out, victim = tmp_path / "d", tmp_path / "victim.txt"
    victim.write_text("keep\n")
    out.mkdir()
    (out / manifest.MANIFEST_NAME).write_text("../victim.txt\n/etc/hostname\n")   # a tampered manifest
    manifest.claim(out)
    manifest.release()
    assert victim.read_text() == "keep\n"


def test_a_folder_another_subcommand_wrote_is_refused_not_cleared(tmp_path):
    """Review finding: `dob --out` into a `run` folder deleted the run's trials.  The manifest names its
    writer; another subcommand is refused, the same one clears and rewrites, an unnamed (older) one is taken."""
    from ilc_analysis.exceptions import InvalidParameter
    from ctilc_runtime.output.atomic import write_text

    out = tmp_path / "out"
    manifest.claim(out, command="run")
    write_text(out / "results.json", "{}")
    manifest.release()
    with pytest.raises(InvalidParameter, match=r"^--out: expected a new folder or one `ctilc dob` wrote, .*"
                                               r"written by `ctilc run`"):
        manifest.claim(out, command="dob")
    assert (out / "results.json").read_text() == "{}"                  # untouched
    manifest.claim(out, command="run")                                   # the same subcommand: a rerun
    manifest.release()
    (out / manifest.MANIFEST_NAME).write_text("# files written by ctilc\nresults.json\n")   # an older manifest
    manifest.claim(out, command="dob")
    manifest.release()
