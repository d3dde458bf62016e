"""The shared ``main()`` of the proof modules: Markdown by default, JSON with ``--json``."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, Callable


def proof_main(argv: list[str] | None, *, prog: str, doc: str, prove: Callable[[], Any]) -> int:
    """Parse ``--json``, run ``prove()``, print it; exit 0 when ``proven``."""
    ap = argparse.ArgumentParser(prog=prog, description=doc.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the JSON object instead of Markdown")
    args = ap.parse_args(argv)
    proof = prove()
    sys.stdout.write(json.dumps(proof.to_dict(), indent=2) + "\n" if args.json else proof.to_markdown())
    return 0 if proof.proven else 1
