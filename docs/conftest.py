"""Run every example of the documentation (``docs/**/*.md``) as a test: one test per page.

A page's examples run in order, in one fresh temporary folder that holds a
copy of ``examples/``, so a tutorial's later steps see what its earlier steps
wrote, and nothing is written into the repository:

* fenced ``python`` blocks: ``>>>`` lines are a doctest (the output shown is
  compared, ``...`` matches anything); a block without ``>>>`` is executed.
  A page's Python blocks share one namespace.
* fenced ``console`` blocks: a line starting with ``$ `` is a command, the
  lines up to the next command the output it prints (stdout, then stderr, as
  a terminal shows them), compared as a doctest would (``...`` matches
  anything, whitespace is normalised); a command shown without output is
  run and its output not compared.  ``ctilc ...`` runs in this process
  (:func:`ctilc_runtime.cli.main`, no interpreter start per command), ``echo
  $?`` prints the previous command's exit status, anything else runs in
  ``bash`` with this environment's ``bin`` first on ``PATH``.
* a block right after ``<!-- docs-example: write PATH -->`` (a TOML spec or
  configuration) is written to ``PATH`` for the commands after it.

A block right after ``<!-- docs-example: slow -->`` (a whole report, a
campaign) runs only with ``CTILC_DOCS_SLOW=1`` (``make docs-examples``, run
by CI); ``make test`` runs all the others.  Fenced ``bash`` blocks (installing,
``make`` targets) are not run here: CI runs those targets itself.
"""

from __future__ import annotations

import atexit
import contextlib
import doctest
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# The proof cache of a test session lives in a fresh temporary folder (as tests/conftest.py does).
if "CTILC_CACHE_DIR" not in os.environ:
    os.environ["CTILC_CACHE_DIR"] = tempfile.mkdtemp(prefix="ctilc-docs-cache-")
    atexit.register(shutil.rmtree, os.environ["CTILC_CACHE_DIR"], True)

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent

# Sphinx's configuration, extension and generated pages are not examples (and import Sphinx).
collect_ignore = ["conf.py", "_ext", "reference/api"]

_MARK = re.compile(r"^<!-- docs-example: (slow|write (\S+)) -->$")
_FENCE = re.compile(r"^```(\w+)\s*$")
_CHECKER = doctest.OutputChecker()
_FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


@dataclass(frozen=True)
class Block:
    """One fenced code block of a page."""

    line: int            #: 1-based line of its first content line
    language: str
    text: str
    slow: bool = False
    write_to: str | None = None


def page_blocks(text: str) -> list[Block]:
    """The fenced blocks of a page with the marks of the comment lines just before them."""
    lines = text.splitlines()
    blocks = []
    i = 0
    while i < len(lines):
        fence = _FENCE.match(lines[i])
        if fence is None:
            i += 1
            continue
        marks = [m for m in (_MARK.match(lines[k].strip()) for k in range(max(0, i - 3), i)) if m]
        start = i + 1
        i += 1
        while not lines[i].startswith("```"):
            i += 1
        blocks.append(Block(start + 1, fence.group(1), "\n".join(lines[start:i]) + "\n",
                            slow=any(m.group(1) == "slow" for m in marks),
                            write_to=next((m.group(2) for m in marks if m.group(2)), None)))
        i += 1
    return blocks


def console_steps(block: Block) -> list[tuple[str, str]]:
    """[(command, expected output)] of a ``console`` block."""
    steps: list[tuple[str, list[str]]] = []
    for k, line in enumerate(block.text.splitlines()):
        if line.startswith("$ "):
            steps.append((line[2:], []))
        elif steps:
            steps[-1][1].append(line)
        elif line.strip():
            raise ValueError(f"line {block.line + k}: a console block starts with '$ command', got {line!r}")
    return [(c, "\n".join(o).strip()) for c, o in steps]


@contextlib.contextmanager
def in_folder(path: Path) -> Iterator[None]:
    old = Path.cwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


class ExampleFailed(AssertionError):
    """An example's output differs from the page's (or the example raised)."""


class PageSession:
    """A page's examples: one working folder, one Python namespace, the last exit status."""

    def __init__(self, page: Path, folder: Path) -> None:
        self.page, self.folder, self.status = page, folder, 0
        self.globs: dict[str, object] = {"__name__": f"docs_{page.stem.replace('-', '_')}"}
        shutil.copytree(REPO / "examples", folder / "examples")

    def run(self, block: Block) -> None:
        where = f"{self.page.relative_to(REPO)}:{block.line}"
        if block.write_to:
            target = self.folder / block.write_to
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(block.text, encoding="utf-8")
        elif block.language == "console":
            for command, expected in console_steps(block):
                got = self.shell(command)
                if expected and not _CHECKER.check_output(expected + "\n", got, _FLAGS):
                    raise ExampleFailed(f"{where}: $ {command}\n--- expected\n{expected}\n--- got\n{got}")
        elif block.language == "python":
            with in_folder(self.folder):
                if ">>>" in block.text:
                    self.doctest(block, where)
                else:
                    exec(compile(block.text, where, "exec"), self.globs)  # noqa: S102 - the page's own code

    def doctest(self, block: Block, where: str) -> None:
        test = doctest.DocTestParser().get_doctest(block.text, self.globs, where, str(self.page), block.line - 1)
        report = io.StringIO()
        runner = doctest.DocTestRunner(checker=_CHECKER, optionflags=doctest.ELLIPSIS)
        runner.run(test, out=report.write, clear_globs=False)
        self.globs.update(test.globs)          # DocTest works on a copy: the page's later blocks see its names
        if runner.failures:
            raise ExampleFailed(f"{where}: Python example\n{report.getvalue()}")

    def shell(self, command: str) -> str:
        if command.strip() == "echo $?":
            return f"{self.status}\n"
        words = shlex.split(command)
        if words and words[0] == "ctilc" and not re.search(r"[|;&<>`$*]", command):
            return self.ctilc(words[1:])
        env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
        done = subprocess.run(["bash", "-c", command], cwd=self.folder, env=env, capture_output=True, text=True,
                              timeout=900, check=False)
        self.status = done.returncode
        return done.stdout + done.stderr

    def ctilc(self, argv: list[str]) -> str:
        from ctilc_runtime.cli import main

        out, err = io.StringIO(), io.StringIO()
        with in_folder(self.folder), contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            try:
                self.status = main(argv, out=out)
            except SystemExit as exc:            # argparse: --help, usage errors
                self.status = exc.code if isinstance(exc.code, int) else 1
        return out.getvalue() + err.getvalue()


class PageItem(pytest.Item):
    """Every example of one page, in order."""

    def runtest(self) -> None:
        slow_ok = os.environ.get("CTILC_DOCS_SLOW") == "1"
        folder = Path(tempfile.mkdtemp(prefix="ctilc-docs-"))
        atexit.register(shutil.rmtree, folder, True)
        session = PageSession(self.path, folder)
        for block in page_blocks(self.path.read_text(encoding="utf-8")):
            if block.slow and not slow_ok:
                continue
            session.run(block)

    def repr_failure(self, excinfo, style=None):  # type: ignore[override]
        if isinstance(excinfo.value, ExampleFailed):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style=style)

    def reportinfo(self):  # type: ignore[override]
        return self.path, 0, f"examples of {self.path.relative_to(REPO)}"


class PageFile(pytest.File):
    def collect(self):
        if any(b.language in ("console", "python") or b.write_to
               for b in page_blocks(self.path.read_text(encoding="utf-8"))):
            yield PageItem.from_parent(self, name="examples")


def pytest_collect_file(file_path: Path, parent):
    if file_path.suffix == ".md" and DOCS in file_path.parents:
        return PageFile.from_parent(parent, path=file_path)
    return None
