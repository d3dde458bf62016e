"""The browser check's own verdicts, without Chromium: they fail on the defects they are meant to catch.

Synthetic inputs: a probe record (the dictionary Chromium's probe writes) and screenshots drawn here with
numpy, so each check is shown to pass on a good page and fail on a bad one.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parent))
import check_report as cr  # noqa: E402


def _probe(**changes):
    data = {"errors": [], "imgs": [{"alt": "a", "complete": True, "nw": 10, "nh": 10, "box": [0, 0, 10, 10]}],
            "maths": [{"text": "x", "box": [0, 0, 5, 5]}], "fracs": [{"num_bottom": 10.0, "den_top": 12.0}],
            "findings_top": 100.0, "first_section": "figures", "first_section_top": 900.0,
            "tables": [{"head": "joint", "widths": [12, 12, 12]}], "folded_height": 6000, "height": 20000,
            "width": 1280, "bars": []}
    data.update(changes)
    return data


def _verdicts(data):
    return {name.split(" (")[0]: ok for name, ok, _ in cr.checks(data, "")}


def test_a_good_page_passes_every_check():
    assert all(_verdicts(_probe()).values())


@pytest.mark.parametrize("change,failing", [
    ({"tables": [{"head": "law", "widths": [8, 12, 8]}]}, "every table rectangular"),
    ({"folded_height": 18665}, f"page with its sections folded at most {cr.MAX_PAGE_HEIGHT_PX} px tall"),
    ({"findings_top": 1000.0}, "findings block above the first section"),
    ({"fracs": [{"num_bottom": 20.0, "den_top": 12.0}]}, "MathML rendered: every fraction's numerator above its denominator"),
])
def test_each_defect_fails_its_check(change, failing):
    verdicts = _verdicts(_probe(**change))
    assert verdicts[failing] is False
    assert sum(not ok for ok in verdicts.values()) == 1


def _page(tmp_path, bar_width_px: int, *, level: int = 0) -> Path:
    """A white page with a 'letter' (a dark block) and a bar of ``bar_width_px`` above it."""
    px = np.full((60, 60), 255, dtype=np.uint8)
    px[30:50, 20:40] = 0                                    # the letter
    px[27, 20:20 + bar_width_px] = level                    # the bar, 2 px above it
    path = tmp_path / f"page{bar_width_px}_{level}.png"
    Image.fromarray(px).save(path)
    return path


def test_the_bar_check_reads_pixels_above_the_letter(tmp_path):
    box = [{"left": 20.0, "right": 40.0, "top": 26.0, "bottom": 30.0}]
    assert cr.bars_drawn(_page(tmp_path, 20), box)[0] is True          # a full bar
    assert cr.bars_drawn(_page(tmp_path, 5), box)[0] is False          # a few pixels (U+203E without a math font)
    assert cr.bars_drawn(_page(tmp_path, 20, level=200), box)[0] is False   # a faint bar
    assert cr.bars_drawn(_page(tmp_path, 20), [])[0] is False          # no bar found on the page at all
