"""`ctilc reproduce`: report files, determinism, JSON keys."""

import io
import json

from ctilc_runtime.cli import main


def test_reproduce_writes_deterministic_report(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["reproduce", "--out", str(a)], out=io.StringIO()) == 0
    assert main(["reproduce", "--out", str(b)], out=io.StringIO()) == 0
    ja, jb = (a / "report.json").read_text(), (b / "report.json").read_text()
    assert ja == jb
    d = json.loads(ja)
    assert d["lemma"]["proven"] is True
    assert len(d["gain_checks"]) == 6 and all(c["passes"] for c in d["gain_checks"])
    assert (a / "report.md").read_text() == (b / "report.md").read_text()
    # No temporary files are left behind by the atomic writes.
    assert sorted(p.name for p in a.iterdir()) == ["report.json", "report.md"]
