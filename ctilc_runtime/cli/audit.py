"""``ctilc audit [--json]``: every checked printed equation against its derivation.

Exit 0 when the audit ran (disagreements are findings, listed per item
with ``agrees_with_paper`` false and their consequence).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from typing import IO


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("audit", help="audit the paper's equations against their derivations", description=__doc__)
    p.add_argument("--json", action="store_true", help='print {"items": [...]}')
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from proofs.audit import audit, to_markdown

    items = audit()
    out.write(json.dumps({"items": [asdict(i) for i in items]}, indent=2) + "\n" if args.json else to_markdown(items))
    return 0
