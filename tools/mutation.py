"""Mutation check: do the tests catch plausible one-line bugs in the core?

Each mutation of ``tools/mutations.toml`` is (file, exact original text,
replacement, tests).  The tool copies the repository to a temporary
directory (the working tree is never modified), checks that every original
text occurs exactly once, checks that the copy -- not the editable install,
not the working tree -- is what Python imports there, runs the union of the
listed tests once unmutated (they must pass, otherwise a "kill" means
nothing), then applies each mutation in turn to the copy and runs its tests
with ``pytest -x -q``.  A mutation is *killed* when a test fails and
*survives* when they all pass.  It prints one table row per mutation and
exits 0 when every mutation is killed, 1 when one survives, 2 on bad input
(a missing or ambiguous original text, a bad list, an import from the
wrong tree, a failing baseline).

Usage::

    python tools/mutation.py [--list FILE] [--only ID ...] [--no-baseline]

Bytecode caching is off in the copy (``PYTHONDONTWRITEBYTECODE=1``): a
mutation of the same length written within the same second as the original
would otherwise be shadowed by a stale ``.pyc``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_LIST = REPO / "tools" / "mutations.toml"
_IGNORE = shutil.ignore_patterns(".git", ".venv", "__pycache__", ".hypothesis", ".pytest_cache", "*.egg-info",
                                 "build", "*.pyc")
_KEYS = ("id", "file", "description", "original", "replacement", "tests")
#: One mutation's test run (seconds); the slowest listed test file takes < 60 s alone.
_TIMEOUT_S = 900


class BadInput(Exception):
    """A problem with the list or the copy: exit 2 with this one-line message."""


@dataclass(frozen=True)
class Mutation:
    """One textual mutation and the tests that must kill it."""

    id: str
    file: str
    description: str
    original: str
    replacement: str
    tests: tuple[str, ...]


@dataclass(frozen=True)
class Outcome:
    """Result of one mutation run."""

    mutation: Mutation
    killed: bool
    killer: str
    seconds: float


def load_mutations(path: Path) -> list[Mutation]:
    """Parse the TOML list, naming the entry and key of any problem."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise BadInput(f"--list: expected a readable TOML file, got {path} ({exc})") from None
    entries = data.get("mutation")
    if not isinstance(entries, list) or not entries:
        raise BadInput(f"--list: expected [[mutation]] entries in {path}, got none")
    out = []
    for i, e in enumerate(entries):
        missing = [k for k in _KEYS if k not in e]
        if missing:
            raise BadInput(f"mutation #{i + 1}: expected keys {list(_KEYS)}, missing {missing}")
        if not isinstance(e["tests"], list) or not e["tests"]:
            raise BadInput(f"mutation {e['id']}: tests: expected a non-empty list of pytest node ids, got {e['tests']!r}")
        if e["original"] == e["replacement"]:
            raise BadInput(f"mutation {e['id']}: replacement: expected a text different from the original")
        out.append(Mutation(str(e["id"]), str(e["file"]), str(e["description"]), str(e["original"]),
                            str(e["replacement"]), tuple(str(t) for t in e["tests"])))
    ids = [m.id for m in out]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise BadInput(f"--list: expected unique mutation ids, got duplicates {dup}")
    return out


def check_originals(root: Path, mutations: list[Mutation]) -> None:
    """Every original text occurs exactly once in its file (fail loudly otherwise)."""
    for m in mutations:
        path = root / m.file
        if not path.is_file():
            raise BadInput(f"mutation {m.id}: file not found: {m.file}")
        n = path.read_text(encoding="utf-8").count(m.original)
        if n == 0:
            raise BadInput(f"mutation {m.id}: original text not found in {m.file}: {m.original!r}")
        if n > 1:
            raise BadInput(f"mutation {m.id}: original text not unique in {m.file} ({n} occurrences)")
        for t in m.tests:
            if not (root / t.split("::")[0]).is_file():
                raise BadInput(f"mutation {m.id}: test file not found: {t}")


def _env(root: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(root)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.setdefault("OMP_NUM_THREADS", "1")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return env


def check_imports(root: Path) -> None:
    """The packages imported in the copy are the copy's (PYTHONPATH beats the editable install)."""
    code = "import ilc_analysis, ctilc_runtime, proofs; print(ilc_analysis.__file__); " \
           "print(ctilc_runtime.__file__); print(proofs.__file__)"
    res = subprocess.run([sys.executable, "-c", code], cwd=root, env=_env(root), capture_output=True, text=True)
    files = res.stdout.split()
    if res.returncode != 0 or len(files) != 3:
        raise BadInput(f"copy: expected the packages to import, got: {res.stderr.strip().splitlines()[-1:]}")
    wrong = [f for f in files if not Path(f).resolve().is_relative_to(root.resolve())]
    if wrong:
        raise BadInput(f"copy: expected imports from {root}, got {wrong} (editable install or working tree)")


def run_tests(root: Path, tests: tuple[str, ...]) -> tuple[int, str]:
    """(pytest exit code, first failing test id or the last output line)."""
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    try:
        res = subprocess.run(cmd, cwd=root, env=_env(root), capture_output=True, text=True, timeout=_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return 3, f"timeout after {_TIMEOUT_S} s"
    lines = res.stdout.splitlines()
    failed = [ln.split(" ")[1] for ln in lines if ln.startswith(("FAILED ", "ERROR "))]
    return res.returncode, failed[0] if failed else (lines[-1] if lines else res.stderr.strip()[-200:])


def run_mutation(root: Path, m: Mutation) -> Outcome:
    """Apply ``m`` to the copy, run its tests, restore the file."""
    path = root / m.file
    text = path.read_text(encoding="utf-8")
    path.write_text(text.replace(m.original, m.replacement, 1), encoding="utf-8")
    t0 = time.perf_counter()
    try:
        rc, info = run_tests(root, m.tests)
    finally:
        path.write_text(text, encoding="utf-8")
    if rc in (4, 5):
        raise BadInput(f"mutation {m.id}: tests: pytest could not run {list(m.tests)} (exit {rc}: {info})")
    # 1: a test failed; 2: collection/import error; 3: timeout (an infinite loop is caught too).
    killer = {0: "-", 1: info, 2: f"collection error: {info}"}.get(rc, info)
    return Outcome(m, rc != 0, killer, time.perf_counter() - t0)


def _table(outcomes: list[Outcome]) -> str:
    rows = [("id", "file", "description", "result", "killed by", "s")]
    rows += [(o.mutation.id, o.mutation.file, o.mutation.description, "killed" if o.killed else "SURVIVED",
              o.killer, f"{o.seconds:.0f}") for o in outcomes]
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    fmt = lambda r: "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |"  # noqa: E731
    return "\n".join([fmt(rows[0]), "|" + "|".join("-" * (w + 2) for w in widths) + "|"] + [fmt(r) for r in rows[1:]])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Run the mutation check of tools/mutations.toml.")
    ap.add_argument("--list", type=Path, default=DEFAULT_LIST, help="TOML list of mutations")
    ap.add_argument("--only", nargs="+", metavar="ID", help="run only these mutation ids")
    ap.add_argument("--no-baseline", action="store_true", help="skip the unmutated run of the tests")
    args = ap.parse_args(argv)
    try:
        mutations = load_mutations(args.list)
        if args.only:
            unknown = sorted(set(args.only) - {m.id for m in mutations})
            if unknown:
                raise BadInput(f"--only: expected ids of {args.list.name}, got unknown {unknown}")
            mutations = [m for m in mutations if m.id in args.only]
        check_originals(REPO, mutations)
        with tempfile.TemporaryDirectory(prefix="ctilc-mutation-") as tmp:
            root = Path(tmp) / "repo"
            shutil.copytree(REPO, root, ignore=_IGNORE)
            check_originals(root, mutations)
            check_imports(root)
            if not args.no_baseline:
                tests = tuple(dict.fromkeys(t for m in mutations for t in m.tests))
                print(f"baseline: {len(tests)} test selections, unmutated ...", flush=True)
                rc, info = run_tests(root, tests)
                if rc != 0:
                    raise BadInput(f"baseline: expected the listed tests to pass unmutated, got exit {rc} ({info})")
            outcomes = []
            for m in mutations:
                outcomes.append(run_mutation(root, m))
                o = outcomes[-1]
                print(f"{m.id}: {'killed' if o.killed else 'SURVIVED'} ({o.seconds:.0f} s)", flush=True)
    except BadInput as exc:
        print(f"mutation: {exc}", file=sys.stderr)
        return 2
    print(_table(outcomes))
    survived = [o.mutation.id for o in outcomes if not o.killed]
    print(f"{len(outcomes) - len(survived)} of {len(outcomes)} mutations killed"
          + (f"; survived: {', '.join(survived)}" if survived else ""))
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())
