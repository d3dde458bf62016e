"""The mutation tool (tools/mutation.py) reads its list, fails loudly on a stale one, and never
touches the working tree.  The mutation run itself is ``make mutation`` (minutes), not part of this suite."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tool():
    spec = importlib.util.spec_from_file_location("ctilc_mutation_tool", ROOT / "tools" / "mutation.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod              # dataclasses resolve their module through sys.modules
    spec.loader.exec_module(mod)
    yield mod
    del sys.modules[spec.name]


def test_the_list_has_at_least_eleven_mutations_that_all_apply(tool) -> None:
    muts = tool.load_mutations(tool.DEFAULT_LIST)
    assert len(muts) >= 11 and len({m.id for m in muts}) == len(muts)
    tool.check_originals(ROOT, muts)          # every original text is in the code exactly once


def _write(tmp_path: Path, original: str, tests: str = '["tests/test_ilc.py"]') -> Path:
    p = tmp_path / "list.toml"
    p.write_text(f'[[mutation]]\nid = "X1"\nfile = "ilc_analysis/ilc/convergence.py"\ndescription = "d"\n'
                 f'original = "{original}"\nreplacement = "changed"\ntests = {tests}\n', encoding="utf-8")
    return p


def test_a_missing_original_text_fails_loudly(tool, tmp_path: Path, capsys) -> None:
    lst = _write(tmp_path, "this text is not in ilc.py")
    assert tool.main(["--list", str(lst), "--no-baseline"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mutation: mutation X1: original text not found in ilc_analysis/ilc/convergence.py")
    assert err.count("\n") == 1


def test_an_ambiguous_original_text_and_a_bad_entry_are_refused(tool, tmp_path: Path, capsys) -> None:
    assert tool.main(["--list", str(_write(tmp_path, "import")), "--no-baseline"]) == 2
    assert "original text not unique in ilc_analysis/ilc/convergence.py" in capsys.readouterr().err
    assert tool.main(["--list", str(_write(tmp_path, "x", tests="[]")), "--no-baseline"]) == 2
    assert "mutation X1: tests: expected a non-empty list" in capsys.readouterr().err
    assert tool.main(["--only", "NOPE", "--no-baseline"]) == 2
    assert "--only: expected ids" in capsys.readouterr().err
