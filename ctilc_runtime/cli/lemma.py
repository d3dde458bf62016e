"""``ctilc lemma [--json]``: the Appendix lemma proven by sympy."""

from __future__ import annotations

import argparse
import json
from typing import IO


def register(subs: argparse._SubParsersAction) -> None:
    p = subs.add_parser("lemma", help="prove the Appendix lemma (sympy)", description=__doc__)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace, out: IO[str]) -> int:
    from proofs.appendix_lemma import prove

    proof = prove()
    out.write(json.dumps(proof.to_dict(), indent=2) + "\n" if args.json else proof.to_markdown())
    return 0 if proof.proven else 1
