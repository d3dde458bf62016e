"""The proof cache (proofs/cache.py): keyed, atomic, and a stale or tampered entry never passes.

Each test points ``CTILC_CACHE_DIR`` at its own folder and calls the
undecorated-by-lru_cache proof (``prove.__wrapped__``), so it sees the
cache files it wrote.  The reference for "what the proof says" is the
proof computed without any cache.
"""

from __future__ import annotations

import json
import multiprocessing as mp
from pathlib import Path

import pytest

from proofs import appendix_lemma, cache, dob_properness, ilc_error_propagation
from proofs.cache import _checksum

PROOFS = {"appendix_lemma": appendix_lemma, "dob_properness": dob_properness,
          "ilc_error_propagation": ilc_error_propagation}


def _prove(name: str):
    return PROOFS[name].prove.__wrapped__()          # below lru_cache: through the disk cache


@pytest.fixture()
def cache_dir(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv("CTILC_CACHE_DIR", str(tmp_path))
    return tmp_path / "proofs"


@pytest.fixture(scope="module")
def fresh() -> dict:
    """Every proof computed with the cache disabled (the reference)."""
    mp_env = pytest.MonkeyPatch()
    mp_env.setenv("CTILC_CACHE_DIR", "off")
    try:
        return {n: _prove(n) for n in PROOFS}
    finally:
        mp_env.undo()


def _entry(folder: Path, name: str) -> Path:
    (path,) = folder.glob(f"{name}-*.json")
    return path


def _rewrite(path: Path, edit) -> None:
    """Tamper with the payload and re-sign it (a deliberate edit, not corruption)."""
    entry = json.loads(path.read_text())
    edit(entry["payload"])
    entry["sha256"] = _checksum(entry["payload"])
    path.write_text(json.dumps(entry))


def _field(node: dict, *names: str) -> dict:
    for n in names:
        node = node["fields"][n] if "fields" in node else node
    return node


def _item(payload: dict, item_id: str) -> dict:
    return next(i for i in payload["fields"]["items"] if i["fields"]["id"] == item_id)


@pytest.mark.parametrize("name", sorted(PROOFS))
def test_miss_then_hit_gives_the_uncached_result(name, cache_dir, fresh):
    first = _prove(name)
    assert cache.LAST_STATUS[name] == "miss"
    second = _prove(name)
    assert cache.LAST_STATUS[name] == "hit"
    assert first.to_dict() == second.to_dict() == fresh[name].to_dict()
    if name == "appendix_lemma":
        assert second.mathml == fresh[name].mathml


def test_cache_location_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv("CTILC_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_dir() == tmp_path / "xdg" / "ctilc" / "proofs"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_dir() == tmp_path / "home" / ".cache" / "ctilc" / "proofs"
    monkeypatch.setenv("CTILC_CACHE_DIR", "off")
    assert cache.cache_dir() is None


def test_key_depends_on_source_sympy_and_inputs(monkeypatch):
    import sympy

    mods = ["proofs.dob_properness"]
    base = cache.cache_key("dob_properness", mods, 4)
    assert cache.cache_key("dob_properness", mods, 3) != base
    assert cache.cache_key("dob_properness", mods + ["proofs.mathml"], 4) != base
    monkeypatch.setattr(sympy, "__version__", "0.0.0")
    assert cache.cache_key("dob_properness", mods, 4) != base


def _lemma_expr(payload):
    _item(payload, "G_bar")["fields"]["derived"] = "T**2*z*exp(T*sqrt(k_p))/(z*exp(T*sqrt(k_p)) - 2)**2"


def _lemma_flag(payload):
    _item(payload, "A2")["fields"]["printed"] = "k_p"          # printed side changed, verdict still "agrees"


def _lemma_verdict(payload):
    _field(payload, "G")["fields"]["relative_degree"] = 2


def _lemma_zero(payload):                                       # review finding: zeros were not rechecked
    _field(payload, "Gr")["fields"]["zeros"][0] = "(T*sqrt(k_p) + 3)*exp(-T*sqrt(k_p))/2"


def _lemma_minimum_phase(payload):
    _field(payload, "Gr")["fields"]["minimum_phase"] = False


def _lemma_zero_and_flag(payload):
    _field(payload, "G")["fields"]["zeros"] = ["0.5"]
    _field(payload, "Gr")["fields"]["minimum_phase"] = False


def _dob_denominator(payload):
    payload["fields"]["orders"][1]["fields"]["denominator"] = "s**2 + 2*s + 1"


def _dob_verdict(payload):
    payload["fields"]["general"][0]["fields"]["holds"] = False   # a failed step, cached verdict still proven


def _ilc_operator(payload):
    ops = payload["fields"]["operators"]["__dict__"]
    next(kv for kv in ops if kv[0] == "E_derived_law")[1] = "Q*(L*P*z + 1)"


TAMPERS = [("appendix_lemma", _lemma_expr), ("appendix_lemma", _lemma_flag), ("appendix_lemma", _lemma_verdict),
           ("appendix_lemma", _lemma_zero), ("appendix_lemma", _lemma_minimum_phase),
           ("appendix_lemma", _lemma_zero_and_flag),
           ("dob_properness", _dob_denominator), ("dob_properness", _dob_verdict),
           ("ilc_error_propagation", _ilc_operator)]


@pytest.mark.parametrize("name,edit", TAMPERS, ids=[f"{n}-{e.__name__}" for n, e in TAMPERS])
def test_tampered_entry_is_detected_and_recomputed(name, edit, cache_dir, fresh):
    _prove(name)
    path = _entry(cache_dir, name)
    _rewrite(path, edit)
    got = _prove(name)
    assert cache.LAST_STATUS[name].startswith("rejected:"), cache.LAST_STATUS[name]
    assert got.to_dict() == fresh[name].to_dict()
    _prove(name)                                       # the entry was rewritten with the recomputed proof
    assert cache.LAST_STATUS[name] == "hit"


def test_corrupted_or_foreign_entries_are_refused(cache_dir, fresh):
    _prove("ilc_error_propagation")
    path = _entry(cache_dir, "ilc_error_propagation")
    path.write_text(path.read_text()[:-40])           # truncated
    assert _prove("ilc_error_propagation").to_dict() == fresh["ilc_error_propagation"].to_dict()
    assert cache.LAST_STATUS["ilc_error_propagation"].startswith("rejected: JSONDecodeError")
    entry = json.loads(path.read_text())
    entry["payload"]["__dataclass__"] = "os:system"    # a type outside proofs.* is never built
    entry["sha256"] = _checksum(entry["payload"])
    path.write_text(json.dumps(entry))
    _prove("ilc_error_propagation")
    assert "refusing type" in cache.LAST_STATUS["ilc_error_propagation"]


def test_parse_executes_nothing():
    from proofs.recheck import parse

    for text in ("__import__('os').system('true')", "().__class__", "exp.__globals__", "lambda: 1", "x[0]",
                 "open('f')"):
        assert parse(text) is None, text
    assert str(parse("exp(-x)*(x + 2)/2")) == "(x + 2)*exp(-x)/2"


def _write_concurrently(folder: str) -> str:
    import os

    os.environ["CTILC_CACHE_DIR"] = folder
    return json.dumps(ilc_error_propagation.prove.__wrapped__().to_dict(), sort_keys=True)


def test_concurrent_writers_leave_one_valid_entry(tmp_path, fresh):
    ctx = mp.get_context("spawn")
    with ctx.Pool(2) as pool:
        outs = pool.map(_write_concurrently, [str(tmp_path)] * 4)
    ref = json.dumps(fresh["ilc_error_propagation"].to_dict(), sort_keys=True)
    assert outs == [ref] * 4
    folder = tmp_path / "proofs"
    assert [p.name for p in folder.iterdir() if p.suffix == ".tmp" or ".tmp" in p.name] == []
    assert len(list(folder.glob("ilc_error_propagation-*.json"))) == 1
