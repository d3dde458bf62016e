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
* a full-page screenshot (window as tall as the page) that is not blank:
  decoded with Pillow, more than 2 % of its pixels are not background.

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
  var imgs = Array.prototype.map.call(document.images, function (i) {
    return {alt: i.alt.slice(0, 60), complete: i.complete, nw: i.naturalWidth, nh: i.naturalHeight, box: box(i)}; });
  var maths = Array.prototype.map.call(document.getElementsByTagName('math'), function (m) {
    return {text: m.textContent.slice(0, 60), box: box(m)}; });
  var fracs = Array.prototype.map.call(document.getElementsByTagName('mfrac'), function (f) {
    var a = f.children[0].getBoundingClientRect(), b = f.children[1].getBoundingClientRect();
    return {num_bottom: a.bottom, den_top: b.top}; });
  var findings = document.getElementById('findings');
  var first = document.querySelector('section[id]:not(#findings):not(#provenance)');
  var out = {errors: window.__ctilcErrors, imgs: imgs, maths: maths, fracs: fracs,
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


def checks(data: dict, log: str) -> list[tuple[str, bool, str]]:
    """(name, passed, detail) for every check on the probe's measurements and Chromium's log."""
    console = [line for line in log.splitlines() if "CONSOLE" in line and ("ERROR" in line or "error" in line)]
    bad_imgs = [i["alt"] for i in data["imgs"] if not (i["complete"] and i["nw"] > 0 and i["nh"] > 0
                                                      and i["box"][2] > 0 and i["box"][3] > 0)]
    bad_math = [m["text"] for m in data["maths"] if not (m["box"][2] > 0 and m["box"][3] > 0)]
    stacked = [f for f in data["fracs"] if f["num_bottom"] <= f["den_top"] + 1.0]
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
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report_dir", nargs="?", default="reports/ra605_paper", type=Path)
    ap.add_argument("--screenshot", type=Path, default=Path("build/browser/screenshot.png"))
    ap.add_argument("--chromium", default=None, help="the Chromium executable (default: chromium on PATH)")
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
        results = checks(data, log)
        screenshot(chromium, report, work, args.screenshot, data["height"])
    ok, detail = _not_blank(args.screenshot)
    results.append((f"full-page screenshot not blank ({args.screenshot})", ok,
                    detail + (f"; page {data['width']} x {data['height']} px" +
                              (f", capped at {MAX_SCREENSHOT_HEIGHT_PX}" if data["height"] > MAX_SCREENSHOT_HEIGHT_PX
                               else ""))))
    for name, passed, info in results:
        sys.stdout.write(f"{'ok  ' if passed else 'FAIL'} {name}: {info}\n")
    return 0 if all(p for _n, p, _i in results) else 1


if __name__ == "__main__":
    raise SystemExit(main())
