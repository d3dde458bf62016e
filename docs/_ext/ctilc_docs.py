"""Sphinx directives that generate reference pages from the code, so they cannot drift from it.

``ctilc-config-keys``
    One table per section of a configuration schema: key, type, whether it is
    per joint, the default (from the embedded TOML defaults), the bound the
    loader checks and what the key means.  Argument ``analysis``
    (:data:`ilc_analysis.config.schema.ANALYSIS_SCHEMA`) or ``runtime`` (the
    sections :data:`ctilc_runtime.experiment.runtime_config.RUNTIME_SCHEMA`
    adds).
``ctilc-api-table``
    An autosummary table of a package's ``__all__``, each name linked to the
    module that defines it (where the API pages document it).
"""

from __future__ import annotations

import importlib
import inspect
import math
import re
import sys
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _schema(which: str) -> tuple[dict[str, dict[str, Any]], dict[str, Any], str]:
    """(sections, defaults, default file) of one schema."""
    from ilc_analysis.config.schema import ANALYSIS_SCHEMA, default_toml

    if which == "analysis":
        return ANALYSIS_SCHEMA, tomllib.loads(default_toml()), "ilc_analysis/data/paper.toml"
    if which == "runtime":
        from ctilc_runtime.experiment.runtime_config import RUNTIME_SECTIONS, runtime_toml

        return RUNTIME_SECTIONS, tomllib.loads(runtime_toml()), "ctilc_runtime/data/runtime.toml"
    raise ValueError(f"ctilc-config-keys: expected 'analysis' or 'runtime', got {which!r}")


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "`true`" if value else "`false`"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, list):
        return "`[" + ", ".join(_value(v).strip("`") for v in value) + "]`"
    return f"`{value!r}`"


def _bound(field: Any) -> str:
    """What the loader accepts, in its own words (a check returns its expectation for a value it refuses)."""
    parts = []
    if field.choices:
        parts.append("one of " + ", ".join(f"`{c}`" for c in field.choices))
    if field.check is not None:
        probe = "\x00" if field.kind == "str" else math.nan
        try:
            message = field.check(probe)
        except TypeError:
            message = None
        if message:
            parts.append(message)
    if field.or_choices:
        parts.append("or " + ", ".join(f'`"{c}"`' for c in field.or_choices))
    if not parts:
        return {"bool": "`true` or `false`", "str": "a string"}.get(field.kind, "any number")
    return "; ".join(parts)


def config_tables(which: str) -> str:
    """The Markdown tables of one schema (also used by the tests of the docs)."""
    sections, defaults, source = _schema(which)
    out: list[str] = []
    for section, fields in sections.items():
        out += [f"### `[{section}]`", "", "| key | type | default | accepted | meaning |", "|---|---|---|---|---|"]
        for key, field in fields.items():
            kind = field.kind + (" per joint" if field.per_joint else "") + (" list" if field.vector else "")
            if key in defaults.get(section, {}):
                default = _value(defaults[section][key])
            else:
                default = "absent" if field.optional else "-"
            out.append(f"| `{section}.{key}` | {kind} | {_cell(default)} | {_cell(_bound(field))} | "
                       f"{_cell(field.doc)} |")
        out.append("")
    out.append(f"Defaults from `{source}`.")
    return "\n".join(out)


class ConfigKeys(SphinxDirective):
    required_arguments = 1

    def run(self) -> list[nodes.Node]:
        return self._parse(config_tables(self.arguments[0]))

    def _parse(self, text: str) -> list[nodes.Node]:
        container = nodes.container()
        self.state.nested_parse(StringList(text.splitlines(), source=self.get_source_info()[0]),
                                self.content_offset, container)
        return container.children


def sweep_knob_table() -> str:
    """The knobs of a sweep spec (:data:`ilc_analysis.config.sweep_spec.KNOBS`) as a Markdown table."""
    from ilc_analysis.config.sweep_spec import KNOBS

    out = ["| knob | type | accepted | meaning |", "|---|---|---|---|"]
    for name, knob in KNOBS.items():
        if knob.choices:
            accepted = ", ".join(f"`{c}`".replace("`True`", "`true`").replace("`False`", "`false`")
                                 for c in knob.choices)
        else:
            accepted = f"[{knob.low:g}, {knob.high:g}]"
        out.append(f"| `{name}` | {knob.kind} | {accepted} | {_cell(knob.doc)} |")
    return "\n".join(out)


class SweepKnobs(ConfigKeys):
    required_arguments = 0

    def run(self) -> list[nodes.Node]:
        return self._parse(sweep_knob_table())


def canonical_names(package: str) -> list[str]:
    """``package.__all__`` as the dotted names of the modules that define them."""
    mod = importlib.import_module(package)
    names = []
    for name in getattr(mod, "__all__", ()):
        if name.startswith("__"):
            continue
        obj = getattr(mod, name)
        home = getattr(obj, "__module__", None) if (inspect.isclass(obj) or inspect.isfunction(obj)) else None
        names.append(f"{home}.{name}" if home and home.startswith(package.split(".")[0]) else f"{package}.{name}")
    return names


class ApiTable(ConfigKeys):
    def run(self) -> list[nodes.Node]:
        names = canonical_names(self.arguments[0])
        current = self.env.ref_context.get("py:module")
        if current:      # autosummary resolves names relative to the current module and warns on its prefix
            names = [n[len(current) + 1:] if n.startswith(current + ".") else n for n in names]
        if not names:
            return []
        if "myst" in type(self.state).__module__:
            entries = "\n".join(f"~{n}" for n in names)
            return self._parse(f"```{{autosummary}}\n:nosignatures:\n\n{entries}\n```")
        entries = "\n".join(f"   ~{n}" for n in names)
        return self._parse(f".. autosummary::\n   :nosignatures:\n\n{entries}\n")


#: Inline literals and roles, left as they are by :func:`plain_text_math`.
_LITERAL = re.compile(r"(``.+?``|:[a-z:]+:`[^`]*`|`[^`]*`_?)")


#: Internal issue numbers ("issue 17") stay out of public text: removed from docstrings, refused in pages.
_ISSUE = re.compile(r"\bissue \d+", re.IGNORECASE)


def _drop_issue_numbers(line: str) -> str:
    line = re.sub(r"(?:, |\()issue \d+(?:\.\d+)?\)", lambda m: ")" if m.group(0).startswith(",") else "", line,
                  flags=re.IGNORECASE)
    line = re.sub(r"\(issue \d+(?:\.\d+)?[,;:] ?", "(", line, flags=re.IGNORECASE)
    line = re.sub(r"[:;] issue \d+(?:\.\d+)?(?=\))", "", line, flags=re.IGNORECASE)     # "record: issue 27)"
    return re.sub(r"\bissue \d+(?:\.\d+)?[,:] ", "", line, flags=re.IGNORECASE)         # "aside: issue 27, a ..."


def no_issue_numbers_in_pages(app: Sphinx, docname: str, source: list[str]) -> None:
    for number, line in enumerate(source[0].splitlines(), 1):
        if _ISSUE.search(line):
            logger.warning("an internal issue number in public text: %r", line.strip(), location=(docname, number))


def plain_text_math(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    """Docstrings write maths as plain text (``|Q| < 1``, ``figures/*.png``): escape what reST would read as markup.

    ``|x|`` would be a substitution reference and ``*.png`` the start of an emphasis; inside inline
    literals and roles nothing is changed.
    """
    literal_indent: int | None = None      # inside a literal block (after ``::``) or a doctest block
    for i, line in enumerate(lines):
        line = lines[i] = _drop_issue_numbers(line)
        if _ISSUE.search(line):
            logger.warning("an internal issue number in the docstring of %s: %r", name, line.strip())
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if not line.strip() or indent > literal_indent:
                continue
            literal_indent = None
        if line.lstrip().startswith(">>>"):
            literal_indent = indent - 1          # to the next unindented line (doctest blocks end at a blank one)
            continue
        if line.rstrip().endswith("::"):
            literal_indent = indent
        parts = _LITERAL.split(line)
        for j in range(0, len(parts), 2):          # the even parts are outside literals
            text = parts[j].replace("|", "\\|")
            parts[j] = re.sub(r"(?<=[/\w])\*(?=[\w./])", r"\\*", text)
        lines[i] = "".join(parts)


def _rst_text(text: str | None) -> str | None:
    """Plain ``--help`` text made safe for reST: ``wn*T``, ``|Q|`` and ``x_`` are not markup there."""
    if not text:
        return text
    text = text.replace("\\", "\\\\").replace("*", "\\*").replace("|", "\\|")
    return re.sub(r"(?<=\w)_(?!\w)", r"\\_", text)


def rst_parser() -> Any:
    """:func:`ctilc_runtime.cli.build_parser` with its help texts escaped for reST (sphinx-argparse's input)."""
    import argparse

    from ctilc_runtime.cli import build_parser

    def escape(parser: argparse.ArgumentParser) -> None:
        parser.description = _rst_text(parser.description)
        parser.epilog = _rst_text(parser.epilog)
        for action in parser._actions:                                    # noqa: SLF001
            if action.help and action.help is not argparse.SUPPRESS:
                action.help = _rst_text(action.help)
            if isinstance(action, argparse._SubParsersAction):            # noqa: SLF001
                for sub in dict.fromkeys(action.choices.values()):
                    escape(sub)
                for choice in action._choices_actions:                    # noqa: SLF001
                    choice.help = _rst_text(choice.help)

    parser = build_parser()
    escape(parser)
    return parser


def _literal_role(name: str, rawtext: str, text: str, lineno: int, inliner: Any, options: Any = None,
                  content: Any = None) -> tuple[list[nodes.Node], list[Any]]:
    return [nodes.literal(rawtext, text)], []


#: The packages the API pages document, and the sub-modules they leave out (the CLI's are on the CLI page).
API_PACKAGES = ("ilc_analysis", "ctilc_runtime", "proofs")
_SKIP = re.compile(r"(^|\.)_|\.__main__$|^ctilc_runtime\.cli\.")


def api_modules() -> dict[str, list[str]]:
    """{module: its documented sub-modules} of every package in :data:`API_PACKAGES`, in import order."""
    import pkgutil

    tree: dict[str, list[str]] = {}

    def walk(name: str) -> None:
        module = importlib.import_module(name)
        children = []
        if hasattr(module, "__path__"):
            for info in pkgutil.iter_modules(module.__path__, prefix=name + "."):
                if not _SKIP.search(info.name):
                    children.append(info.name)
        tree[name] = children
        for child in children:
            walk(child)

    for package in API_PACKAGES:
        walk(package)
    return tree


def _api_page(name: str, children: list[str]) -> str:
    title = name.replace("_", "\\_")
    lines = [title, "=" * len(title), "", f".. automodule:: {name}"]
    if children:           # a package: its docstring, the names it exports (documented where defined), its modules
        lines += ["", ".. rubric:: Names", "", f".. ctilc-api-table:: {name}", "", ".. rubric:: Modules", "",
                  ".. toctree::", "   :maxdepth: 1", ""] + [f"   {child}" for child in children]
    else:
        lines += ["   :members:", "   :undoc-members:", "   :show-inheritance:"]
    return "\n".join(lines) + "\n"


def write_api_pages(app: Sphinx) -> None:
    """One page per module under ``docs/reference/api/`` (generated at every build, git-ignored).

    Written here rather than by autosummary's recursive mode, which resolves a module whose package
    re-exports a function of the same name (``ilc_analysis.dob.sampled_loop``) to the function.
    """
    folder = Path(app.srcdir) / "reference" / "api"
    folder.mkdir(parents=True, exist_ok=True)
    wanted = {f"{name}.rst": _api_page(name, children) for name, children in api_modules().items()}
    for stale in folder.glob("*.rst"):
        if stale.name not in wanted:
            stale.unlink()
    for filename, text in wanted.items():
        path = folder / filename
        if not path.exists() or path.read_text(encoding="utf-8") != text:    # unchanged pages stay cached
            path.write_text(text, encoding="utf-8")


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("builder-inited", write_api_pages)
    app.connect("source-read", no_issue_numbers_in_pages)
    app.connect("autodoc-process-docstring", plain_text_math, priority=400)
    app.add_role("mpltype", _literal_role)      # matplotlib's own role, in docstrings inherited from it
    app.add_directive("ctilc-config-keys", ConfigKeys)
    app.add_directive("ctilc-api-table", ApiTable)
    app.add_directive("ctilc-sweep-knobs", SweepKnobs)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
