"""Render the reference report in headless Chromium and check what a reader sees (``make test-browser``).

Usage: ``python tests/browser/check_report.py [REPORT_DIR] [--screenshot PNG] [--chromium PATH]``

A copy of ``REPORT_DIR/report.html`` gets one probe script (the report
itself has none): it records every page error and ``console.error`` from
the first byte, and after the ``load`` event measures the page and writes
the result into the DOM, which ``chromium --headless --dump-dom`` prints.
Checks, each printed as ``ok`` / ``FAIL``:

* no page or console errors (the probe's record and Chromium's console log);
* every ``<img>`` decoded (``complete``, non-zero natural size) and laid out
  with a non-zero box;
* every ``<math>`` element laid out with a non-zero box, and MathML really
  rendered as mathematics: in each ``<mfrac>`` the numerator sits above the
  denominator;
* the findings block (``#findings``) above the first section;
* every table rectangular: each row spans as many columns as the header
  (``colspan`` and ``rowspan`` counted), so no header split into extra cells;
* the page, as delivered (sections folded in ``<details>``), at most
  ``--max-height`` px tall (default :data:`MAX_PAGE_HEIGHT_PX`: half the
  page before the verdict box, 18,665 px in this Chromium);
* a full-page screenshot (window as tall as the page) that is not blank:
  decoded with Pillow, more than 2 % of its pixels are not background;
* the bar over every visible G-bar drawn: in the screenshot, the box of each
  ``<mover>`` accent above its base holds dark pixels (a bar Chromium does
  not draw, such as U+203E without a math font, leaves it blank).

The probe measures the page height and the accents' boxes with every
``<details>`` closed (as a reader first sees it), then opens them all for
the layout checks of images, MathML and tables.

Exit 0 when every check passes, 1 when one fails, 2 when Chromium or the
report is missing (with what to install).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

PROBE_HEAD = """<script>
window.__ctilcErrors = [];
window.addEventListener('error', function (e) {
  var t = e.target; window.__ctilcErrors.push(t && t.tagName ? 'failed to load ' + t.tagName : String(e.message));
}, true);
(function () { var orig = console.error; console.error = function () {
  window.__ctilcErrors.push(Array.prototype.join.call(arguments, ' ')); orig.apply(console, arguments); }; })();
</script>"""

PROBE_BODY = """<script>
window.addEventListener('load', function () {
  function box(e) { var r = e.getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; }
  var folded = Math.ceil(document.documentElement.scrollHeight);
  var bars = [];
  Array.prototype.forEach.call(document.getElementsByTagName('mover'), function (m) {
    var acc = m.children[1], base = m.children[0];
    // any overbar character (U+203E, U+00AF, U+2015, U+2012, U+0305): the pixels decide whether it is drawn
    if (!acc || '\u203E\u00AF\u2015\u2012\u0305'.indexOf(acc.textContent) < 0 || acc.textContent.length !== 1
        || m.closest('details:not([open])')) return;
    var a = acc.getBoundingClientRect(), b = base.getBoundingClientRect();
    if (a.width > 0 && a.height > 0) bars.push({left: b.left + window.scrollX, right: b.right + window.scrollX,
      top: a.top + window.scrollY, bottom: Math.min(a.bottom, b.top) + window.scrollY});
  });
  Array.prototype.forEach.call(document.getElementsByTagName('details'), function (d) { d.open = true; });
  function width(t) {
    var pending = [], widths = [];
    Array.prototype.forEach.call(t.rows, function (row, r) {
      var w = pending.filter(function (p) { return p === r; }).length;
      Array.prototype.forEach.call(row.cells, function (c) {
        w += c.colSpan;
        for (var k = 1; k < c.rowSpan; k++) for (var s = 0; s < c.colSpan; s++) pending.push(r + k);
      });
      widths.push(w);
    });
    return widths;
  }
  var tables = Array.prototype.map.call(document.getElementsByTagName('table'), function (t) {
    return {head: (t.rows[0] ? t.rows[0].textContent : '').slice(0, 60), widths: width(t)}; });
  var imgs = Array.prototype.map.call(document.images, function (i) {
    return {alt: i.alt.slice(0, 60), complete: i.complete, nw: i.naturalWidth, nh: i.naturalHeight, box: box(i)}; });
  var maths = Array.prototype.map.call(document.getElementsByTagName('math'), function (m) {
    return {text: m.textContent.slice(0, 60), box: box(m)}; });
  var fracs = Array.prototype.map.call(document.getElementsByTagName('mfrac'), function (f) {
    var a = f.children[0].getBoundingClientRect(), b = f.children[1].getBoundingClientRect();
    return {num_bottom: a.bottom, den_top: b.top}; });
  var findings = document.getElementById('findings');
  var first = document.querySelector('section[id]:not(#findings):not(#provenance)');
  var out = {errors: window.__ctilcErrors, imgs: imgs, maths: maths, fracs: fracs, bars: bars, tables: tables,
             folded_height: folded,
             findings_top: findings ? findings.getBoundingClientRect().top + window.scrollY : null,
             first_section: first ? first.id : null,
             first_section_top: first ? first.getBoundingClientRect().top + window.scrollY : null,
             height: Math.ceil(document.documentElement.scrollHeight),
             width: Math.ceil(document.documentElement.scrollWidth)};
  var pre = document.createElement('pre'); pre.id = 'ctilc-browser-check';
  pre.textContent = JSON.stringify(out); document.body.appendChild(pre);
});
</script>"""

#: Chromium's screenshot of a very long page is capped (the page is still checked in full by the probe).
MAX_SCREENSHOT_HEIGHT_PX = 30000
WIDTH_PX = 1280
#: The reference report's page with its sections folded, at most half the 18,665 px it had before the verdict
#: box (measured here, Debian chromium, 1280 px wide).
MAX_PAGE_HEIGHT_PX = 9300
#: A bar is drawn when one pixel row of its box (the overscript's box above the letter) is darker than
#: DARK_LEVEL (out of 255) over at least BAR_COVER of the letter's width: a bar over the whole letter, not
#: the few faint pixels Chromium draws for U+203E or U+00AF without a math font.
BAR_COVER = 0.6
DARK_LEVEL = 160


def find_chromium(explicit: str | None) -> str | None:
    """The Chromium executable: ``--chromium``, ``$CHROMIUM``, or the usual Debian names on PATH."""
    for name in (explicit, os.environ.get("CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def _chromium_args(profile: Path) -> list[str]:
    args = ["--headless", "--disable-gpu", "--hide-scrollbars", "--no-first-run", "--no-default-browser-check",
            "--allow-file-access-from-files", f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
            "--virtual-time-budget=10000"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        args.append("--no-sandbox")          # Chromium refuses to run as root with its sandbox (CI containers)
    return args


def probe(chromium: str, report_html: Path, work: Path) -> tuple[dict, str]:
    """Load the probed copy of the report; return the probe's measurements and Chromium's log."""
    text = report_html.read_text(encoding="utf-8")
    probed = re.sub(r"<head>", "<head>" + PROBE_HEAD, text, count=1)
    probed = probed.replace("</body>", PROBE_BODY + "</body>", 1)
    page = work / "probed.html"
    page.write_text(probed, encoding="utf-8")
    done = subprocess.run([chromium, *_chromium_args(work / "profile"), f"--window-size={WIDTH_PX},900",
                           "--dump-dom", page.as_uri()], capture_output=True, text=True, timeout=180, check=False,
                          stdin=subprocess.DEVNULL)
    m = re.search(r"<pre id=\"ctilc-browser-check\">(.*?)</pre>", done.stdout, re.S)
    if not m:
        raise RuntimeError(f"the probe did not report (chromium exit {done.returncode}): {done.stderr[-800:]}")
    import html

    return json.loads(html.unescape(m.group(1))), done.stderr


def screenshot(chromium: str, report_html: Path, work: Path, out: Path, height_px: int) -> None:
    """A screenshot of the report (unmodified) with the window as tall as the page."""
    out.parent.mkdir(parents=True, exist_ok=True)
    h = max(600, min(height_px, MAX_SCREENSHOT_HEIGHT_PX))
    subprocess.run([chromium, *_chromium_args(work / "profile-shot"), f"--window-size={WIDTH_PX},{h}",
                    f"--screenshot={out}", report_html.resolve().as_uri()], capture_output=True, text=True,
                   timeout=180, check=False, stdin=subprocess.DEVNULL)
    if out.is_file():                        # 256 colours: a third of the size, text and plots unchanged
        from PIL import Image

        Image.open(out).convert("RGB").quantize(256).save(out, optimize=True)


def _not_blank(png: Path) -> tuple[bool, str]:
    import numpy as np
    from PIL import Image

    if not png.is_file():
        return False, "no screenshot written"
    img = Image.open(png)
    px = np.asarray(img.convert("L"), dtype=np.float64)
    ink = float(np.mean(px < 245))
    return ink > 0.02 and px.std() > 10.0, f"{img.size[0]} x {img.size[1]} px, {100 * ink:.1f} % non-background"


def bars_drawn(png: Path, bars: list[dict]) -> tuple[bool, str]:
    """Every bar box of the probe holds dark pixels in the screenshot (None boxes: nothing to check)."""
    import numpy as np
    from PIL import Image

    if not bars:
        return False, "no visible G-bar on the page"
    if not png.is_file():
        return False, "no screenshot"
    px = np.asarray(Image.open(png).convert("L"), dtype=np.float64)
    blank = []
    for b in bars:
        x0, x1 = int(np.floor(b["left"])), int(np.ceil(b["right"]))
        y0, y1 = int(np.floor(b["top"])), int(np.ceil(b["bottom"]))
        region = px[max(y0, 0):max(y1, y0 + 1), max(x0, 0):max(x1, x0 + 1)]
        cover = float(np.max(np.mean(region < DARK_LEVEL, axis=1))) if region.size else 0.0
        if cover < BAR_COVER:
            blank.append((x0, y0, round(cover, 2)))
    return not blank, f"{len(bars) - len(blank)} of {len(bars)} bars drawn" + (f", blank at {blank[:3]}" if blank else "")


def checks(data: dict, log: str, *, max_height: int = MAX_PAGE_HEIGHT_PX) -> list[tuple[str, bool, str]]:
    """(name, passed, detail) for every check on the probe's measurements and Chromium's log."""
    console = [line for line in log.splitlines() if "CONSOLE" in line and ("ERROR" in line or "error" in line)]
    bad_imgs = [i["alt"] for i in data["imgs"] if not (i["complete"] and i["nw"] > 0 and i["nh"] > 0
                                                      and i["box"][2] > 0 and i["box"][3] > 0)]
    bad_math = [m["text"] for m in data["maths"] if not (m["box"][2] > 0 and m["box"][3] > 0)]
    stacked = [f for f in data["fracs"] if f["num_bottom"] <= f["den_top"] + 1.0]
    ragged = [t["head"] for t in data["tables"] if len(set(t["widths"])) > 1]
    order = (data["findings_top"] is not None and data["first_section_top"] is not None
             and data["findings_top"] < data["first_section_top"])
    return [
        ("no page or console errors", not data["errors"] and not console,
         "; ".join(data["errors"] + console)[:300] or "none"),
        ("every <img> decoded with a non-zero box", bool(data["imgs"]) and not bad_imgs,
         f"{len(data['imgs'])} images" + (f", bad: {bad_imgs}" if bad_imgs else "")),
        ("every <math> laid out with a non-zero box", bool(data["maths"]) and not bad_math,
         f"{len(data['maths'])} math elements" + (f", empty: {bad_math[:3]}" if bad_math else "")),
        ("MathML rendered: every fraction's numerator above its denominator",
         bool(data["fracs"]) and len(stacked) == len(data["fracs"]), f"{len(stacked)} of {len(data['fracs'])}"),
        ("findings block above the first section", order,
         f"findings at y = {data['findings_top']}, first section {data['first_section']!r} at "
         f"y = {data['first_section_top']}"),
        ("every table rectangular (no header split into extra columns)",
         bool(data["tables"]) and not ragged, f"{len(data['tables'])} tables" + (f", ragged: {ragged[:3]}" if ragged else "")),
        (f"page with its sections folded at most {max_height} px tall", data["folded_height"] <= max_height,
         f"{data['folded_height']} px folded, {data['height']} px with every section open"),
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report_dir", nargs="?", default="reports/ra605_paper", type=Path)
    ap.add_argument("--screenshot", type=Path, default=Path("build/browser/screenshot.png"))
    ap.add_argument("--chromium", default=None, help="the Chromium executable (default: chromium on PATH)")
    ap.add_argument("--max-height", type=int, default=MAX_PAGE_HEIGHT_PX,
                    help=f"largest page height with the sections folded, px (default {MAX_PAGE_HEIGHT_PX})")
    args = ap.parse_args(argv)
    report = args.report_dir / "report.html"
    if not report.is_file():
        sys.stderr.write(f"check_report: expected a report at {str(report)!r}, got no such file "
                         "(run `make reproduce` first)\n")
        return 2
    chromium = find_chromium(args.chromium)
    if chromium is None:
        sys.stderr.write("check_report: expected Chromium on PATH, got none: install Debian's chromium "
                         "(apt-get install -y chromium) or pass --chromium PATH\n")
        return 2
    with tempfile.TemporaryDirectory(prefix="ctilc-browser-") as tmp:
        work = Path(tmp)
        data, log = probe(chromium, report, work)
        results = checks(data, log, max_height=args.max_height)
        screenshot(chromium, report, work, args.screenshot, data["folded_height"])
    ok, detail = _not_blank(args.screenshot)
    results.append((f"full-page screenshot not blank ({args.screenshot})", ok,
                    detail + (f"; page {data['width']} x {data['folded_height']} px" +
                              (f", capped at {MAX_SCREENSHOT_HEIGHT_PX}" if data["folded_height"] > MAX_SCREENSHOT_HEIGHT_PX
                               else ""))))
    results.append(("the bar over every visible G-bar drawn (pixels of the screenshot)",
                    *bars_drawn(args.screenshot, data["bars"])))
    for name, passed, info in results:
        sys.stdout.write(f"{'ok  ' if passed else 'FAIL'} {name}: {info}\n")
    return 0 if all(p for _n, p, _i in results) else 1


if __name__ == "__main__":
    raise SystemExit(main())
