"""What every benchmark script shares: judging its figures against targets and printing the result.

A benchmark's ``main`` measures a dict of figures, then ``judge`` adds the ``targets`` entry
``{name: {"op", "value", "met"}}`` that ``run_all.py`` (``make bench``) reads, and ``emit`` prints
it (``--json``: one JSON line; otherwise one figure per line).  Not a benchmark itself: ``run_all``
skips files whose name starts with an underscore.
"""

from __future__ import annotations

import json
from typing import Any

OPS = {">=": lambda got, want: got >= want, "<=": lambda got, want: got <= want}


def judge(res: dict[str, Any], targets: dict[str, tuple[str, float]]) -> dict[str, Any]:
    """``res`` with ``res["targets"]`` set from ``{figure: (op, value)}``; returns ``res``."""
    res["targets"] = {k: {"op": op, "value": v, "met": bool(OPS[op](res[k], v))} for k, (op, v) in targets.items()}
    return res


def emit(res: dict[str, Any], as_json: bool, *, width: int = 34) -> None:
    """Print ``res``: one JSON line, or ``name value`` per numeric figure (targets and lists left out)."""
    if as_json:
        print(json.dumps(res))
        return
    for k, v in res.items():
        if k not in ("targets", "printed", "note"):
            print(f"{k:{width}s} {v:.4g}" if isinstance(v, float) else f"{k:{width}s} {v}")
    if "note" in res:
        print(res["note"])


#: benchmarks/hinf_speed.py (issue 26): the certified H-infinity norm (``linf_norm`` as ``analyze`` calls it)
#: per paper loop at most twice a plain level-set bisection measured in the same run.
HINF_SPEED: dict[str, tuple[str, float]] = {"hinf_ratio_to_bisection": ("<=", 2.0),
                                            "all_verified_and_consistent": (">=", 1.0)}
