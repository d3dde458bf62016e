"""Files of a sweep: the point table, ``summary.json`` and the region maps."""

from __future__ import annotations

import os
from pathlib import Path

from ctilc_runtime.experiment.sweep import SweepResult, flatten, table_bytes
from ctilc_runtime.output.atomic import write_bytes, write_json
from ctilc_runtime.report.figures import save_png
from ctilc_runtime.report.plots_sweep import region_map_figure, strip_figure

__all__ = ["write_outputs"]


def write_outputs(result: SweepResult, directory: str | os.PathLike[str]) -> list[str]:
    """Write the table, ``summary.json`` and the region maps into ``directory``; return the paths."""
    out_dir = Path(directory)
    name, data = table_bytes([flatten(p) for p in result.ordered()])
    paths = [write_bytes(out_dir / name, data)]
    pairs = result.spec.map_pairs()
    if pairs:
        for x, y in pairs:
            fig = region_map_figure(result, x, y)
            paths.append(out_dir / f"map_{x}__{y}.png")
            save_png(fig, paths[-1])
    elif result.spec.keys:
        x = result.spec.keys[0]
        paths.append(out_dir / f"map_{x}.png")
        save_png(strip_figure(result, x), paths[-1])
    summary = result.summary()
    summary["files"] = [p.name for p in paths] + ["summary.json"]
    paths.append(write_json(out_dir / "summary.json", summary))
    return [str(p) for p in paths]
