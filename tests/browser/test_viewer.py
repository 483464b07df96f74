"""The `poe view` page in a real browser (Debian's chromium, headless, WebGL on SwiftShader).

The page under test, in order of preference:
- `POE_VIEW_HTML=page.html`: that file;
- `POE_BIN=path/to/poe`: `poe plan -o plan.mcap` then `poe view plan.mcap -o plan.html` in a
  temporary folder (either command failing is a test failure, not a skip);
- neither: the sample page of `make_sample.py` (the template and scripts of this checkout with a
  synthetic 3-joint arm), so the page itself is always checked.
`POE_VIEW_SHOTS=DIR` keeps the two screenshots there (viewer-t0.png, viewer-end.png).
`POE_CHROMIUM` overrides the browser (default /usr/bin/chromium); without one the tests skip.

Runs chromium five times, one after the other: at #t=0 and #t=end (each a screenshot and the
DOM of the same load), with WebGL disabled, driven by a script (keys, slider, buttons, mouse),
and a variant of the sample in a narrow window; 10-15 s in all on 2 cores when the machine is
otherwise idle (each run 2-3 s; the pure-Python PNG decoding about 1.5 s).

    python3 -m pytest -q -s tests/browser        # -s prints the measured numbers
"""

from __future__ import annotations

import json
import os
import random
import re
import shutil
import struct
import subprocess
import sys
import time
import zlib
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import browser  # noqa: E402
import make_sample  # noqa: E402

WIDTH, HEIGHT = 1400, 900

# Thresholds, and what was measured (chromium 148.0.7778.167, SwiftShader, 1400x900; the 3D canvas
# is 940x827 px at (0, 34), its background (247, 248, 250) is the most common colour, ~70 %):
#   sample page (make_sample.py):  distinct colours 4884 / 5226 (t=0 / t=end), off background
#                                  19.1 % / 19.9 %, changed between t=0 and t=end (HUD masked) 6.5 %;
#   `poe plan` default (Sawyer, si-poe, 101 samples) through `poe view`: distinct colours
#                                  6743 / 7263, off background 26.0 % / 25.9 %, changed 12.2 %;
#   the sample with the arm held still (a deliberately broken page): changed 0.0 %.
MIN_DISTINCT_COLOURS = 600  # a blank or flat canvas has a handful; the scene has thousands
MIN_OFF_BACKGROUND = 0.06  # share of the canvas that is not background
MIN_CHANGED = 0.02  # share of the canvas (HUD masked) that changes between t=0 and t=end


def say(*args):
    print("[browser]", *args, flush=True)


# ---------------------------------------------------------------------------------------------
# fixtures


@pytest.fixture(scope="module")
def chromium():
    exe = browser.find_chromium()
    if not exe:
        pytest.skip("no chromium found (install Debian's chromium or set POE_CHROMIUM)")
    return exe


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("poe-view")
    given = os.environ.get("POE_VIEW_HTML")
    if given:
        p = Path(given).resolve()
        assert p.is_file(), f"POE_VIEW_HTML={given}: no such file"
        say(f"page: {p} (POE_VIEW_HTML)")
        return p
    poe = os.environ.get("POE_BIN")
    if poe:
        mcap, html_path = work / "plan.mcap", work / "plan.html"
        for argv in ([poe, "plan", "-o", str(mcap)], [poe, "view", str(mcap), "-o", str(html_path)]):
            t0 = time.monotonic()
            r = subprocess.run(argv, capture_output=True, text=True, timeout=300)
            say(f"$ {' '.join(argv[1:])}  ({time.monotonic() - t0:.2f} s, exit {r.returncode})")
            assert r.returncode == 0, f"{' '.join(argv)} failed (exit {r.returncode}):\n{r.stderr}"
        assert html_path.is_file(), f"{poe} view wrote no {html_path}"
        say(f"page: {html_path} (POE_BIN={poe})")
        return html_path
    p = work / "sample.html"
    p.write_text(make_sample.assemble(make_sample.sample()), encoding="utf-8")
    say(f"page: {p} (make_sample.py; set POE_VIEW_HTML or POE_BIN to test another)")
    return p


@pytest.fixture(scope="module")
def data(page) -> dict:
    text = page.read_text(encoding="utf-8")
    m = re.search(r"^const POE_DATA = (.*);$", text, re.M)
    assert m, "the page has no `const POE_DATA = …;` line"
    return json.loads(m.group(1))


@pytest.fixture(scope="module")
def runs(chromium, page, tmp_path_factory):
    """Chromium's three runs, one after the other (in parallel they are slower on 2 cores):
    "t0" and "end" (a screenshot and the DOM of the same load, at #t=0 and #t=end) and "nogl"
    (the DOM with WebGL disabled). {name: (Run, PageState, screenshot path or None)}."""
    out_dir = tmp_path_factory.mktemp("shots")
    url = page.as_uri()
    results = {}
    t0 = time.monotonic()
    normal = browser.Chromium(chromium, WIDTH, HEIGHT)
    nogl = browser.Chromium(chromium, WIDTH, HEIGHT, extra=("--disable-3d-apis",))
    for name, hash_, c, png in (("t0", "t=0", normal, out_dir / "viewer-t0.png"),
                                ("end", "t=end", normal, out_dir / "viewer-end.png"),
                                ("nogl", "t=0", nogl, None)):
        try:
            run = c.capture(f"{url}#{hash_}", png)
        finally:
            if c is nogl or name == "end":
                c.close()
        assert run.returncode == 0, f"{name}: chromium exited with {run.returncode}:\n{run.stderr[-3000:]}"
        if png is not None:
            assert png.is_file(), f"{name}: chromium wrote no screenshot:\n{run.stderr[-3000:]}"
        results[name] = (run, browser.page_state(run.stdout), png)
    say(f"chromium: 3 runs in {time.monotonic() - t0:.1f} s ("
        + ", ".join(f"{k} {r.seconds:.1f} s" for k, (r, _, _) in results.items()) + ")")
    keep = os.environ.get("POE_VIEW_SHOTS")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        for name in ("t0", "end"):
            shutil.copy(results[name][2], Path(keep) / f"viewer-{name}.png")
        say(f"screenshots kept in {keep}")
    return results


@pytest.fixture(scope="module")
def images(runs):
    t0 = time.monotonic()
    imgs = {name: browser.read_png(runs[name][2]) for name in ("t0", "end")}
    say(f"decoded 2 PNGs in {time.monotonic() - t0:.1f} s")
    return imgs


# ---------------------------------------------------------------------------------------------
# the file


def test_vendored_three_is_unchanged():
    """The vendored files match the sha256 sums their README records (copied from the .deb)."""
    import hashlib

    vendor = make_sample.VENDOR
    readme = (vendor / "README.md").read_text(encoding="utf-8")
    for name in ("three.min.js", "OrbitControls.js"):
        m = re.search(r"\| `" + re.escape(name) + r"` \|[^\n]*\| `([0-9a-f]{64})` \|", readme)
        assert m, f"vendor README lists no sha256 for {name}"
        assert hashlib.sha256((vendor / name).read_bytes()).hexdigest() == m.group(1), f"{name} was modified"
    assert "Permission is hereby granted" in (vendor / "LICENSE").read_text(encoding="utf-8")


def test_page_is_self_contained(page, data):
    text = page.read_text(encoding="utf-8")
    assert "/*POE:" not in text, "a placeholder line was left in the page"
    assert "{{TITLE}}" not in text
    assert 'REVISION="111"' in text, "three.js r111 is not inlined"
    assert "THREE.OrbitControls" in text or "exports.OrbitControls" in text
    assert data["format"] == "poe-view/1"
    # Nothing is loaded at view time: no external element, stylesheet, import or URL outside
    # the inlined scripts' code (three.js holds namespace strings such as the XHTML one).
    markup = re.sub(r"<script>.*?</script>", "<script></script>", text, flags=re.S)
    markup = re.sub(r"<style>.*?</style>", "<style></style>", markup, flags=re.S)
    assert not re.search(r"https?:|//[a-z0-9.-]+\.[a-z]{2,}/", markup, re.I), "a URL in the page's markup"
    assert not re.search(r"<(link|img|iframe|object|embed|video|audio|source)\b", markup, re.I)
    assert not re.search(r"<script[^>]*\bsrc=", text, re.I)
    style = "".join(re.findall(r"<style>(.*?)</style>", text, flags=re.S))
    assert "@import" not in style and not re.search(r"url\(", style), "the stylesheet loads something"
    viewer = (make_sample.VIEW / "viewer.js").read_text(encoding="utf-8")
    assert not re.search(r"https?://", viewer), "viewer.js names a URL"
    assert not re.search(r"\b(fetch|XMLHttpRequest|importScripts|WebSocket)\b", viewer)


# ---------------------------------------------------------------------------------------------
# the browser runs


def test_ready_at_both_times(runs, data):
    t = data["t"]
    for name, want in (("t0", t[0]), ("end", t[-1])):
        run, st, _ = runs[name]
        say(f"{name}: status={st.status!r} time={st.time} webgl={st.webgl} canvas={st.canvas} hud={st.hud}")
        assert st.errors == "", f"{name}: errors recorded by the page:\n{st.errors}"
        assert st.status == "ready", f"{name}: data-poe-status={st.status!r}"
        assert st.webgl == "yes"
        assert st.viewport == (WIDTH, HEIGHT), f"{name}: the page saw a {st.viewport} window"
        assert st.time == f"{want:.3f}", f"{name}: shows t={st.time}, expected {want:.3f}"
        if st.warnings:
            say(f"{name}: console warnings (not failures):\n{st.warnings}")


def test_no_console_errors_in_the_log(runs, page):
    prefix = page.as_uri()
    for name, (run, _, _) in runs.items():
        lines = run.console_lines(prefix)
        bad = [ln for ln in lines if "Uncaught" in ln or "ERROR:CONSOLE" in ln or "Error" in ln]
        for ln in lines:
            say(f"{name}: console: {ln[:300]}")
        assert not bad, f"{name}: errors in the browser log:\n" + "\n".join(bad)


def test_without_webgl_a_message_not_an_exception(runs):
    _, st, _ = runs["nogl"]
    say(f"no WebGL: status={st.status!r} message={st.message!r}")
    assert st.webgl == "no"
    assert st.status == "error: WebGL is not available"
    assert st.message and "WebGL is not available" in st.message
    assert st.errors == "", f"errors recorded without WebGL:\n{st.errors}"
    assert st.time == runs["t0"][1].time  # the plots and the time still work


def test_screenshots_have_the_requested_size(images):
    for name, img in images.items():
        assert (img.width, img.height) == (WIDTH, HEIGHT), f"{name}: {img.width}x{img.height}"


def canvas_rect(runs):
    rect = runs["t0"][1].canvas
    assert rect and rect[2] > 200 and rect[3] > 200, f"3D canvas rectangle {rect}"
    assert rect == runs["end"][1].canvas
    return rect


def test_canvas_is_not_blank(runs, images):
    rect = canvas_rect(runs)
    for name, img in images.items():
        bg, share = browser.most_common_colour(img, rect)
        st = browser.region_stats(img, rect, bg)
        say(f"{name}: canvas {rect}: background {bg} ({share:.0%} of pixels), "
            f"{st['distinct_colours']} distinct colours, {st['off_background']:.1%} off background")
        assert st["distinct_colours"] >= MIN_DISTINCT_COLOURS, f"{name}: the 3D view looks blank"
        assert st["off_background"] >= MIN_OFF_BACKGROUND, f"{name}: the 3D view is mostly background"


def test_the_arm_moves_between_start_and_end(runs, images):
    rect = canvas_rect(runs)
    # the HUD's text changes with the time: mask it (the union of its boxes at both times)
    boxes = [runs[n][1].hud for n in ("t0", "end") if runs[n][1].hud]
    a, b = images["t0"], images["end"]
    if boxes:
        hud = (0, 0, max(x + w for x, _, w, _ in boxes) + 4, max(y + h for _, y, _, h in boxes) + 4)
        a, b = masked(a, hud), masked(b, hud)
    frac = browser.changed_fraction(a, b, rect)
    say(f"changed between t=0 and t=end inside the canvas (HUD {boxes} masked): {frac:.1%}")
    assert frac >= MIN_CHANGED, "the 3D view hardly changes between t=0 and t=end"


def variant_data() -> dict:
    """The sample without a clearance and with the nulls `poe view` writes for missing values (a
    frame's pose, tool positions)."""
    d = make_sample.sample(with_clearance=False)
    for k in (5, 6, 7):
        d["poses"][k][2] = None
    d["tool_path"][0] = d["tool_path"][10] = None
    return d


def test_narrow_window_no_clearance_and_nulls(chromium, tmp_path):
    """The layout for a narrow window (plots below the 3D view) and a page whose data has no
    clearance and some nulls: still "ready" with no error."""
    page = tmp_path / "variant.html"
    page.write_text(make_sample.assemble(variant_data()), encoding="utf-8")
    c = browser.Chromium(chromium, 820, 1000)
    try:
        run = c.capture(page.as_uri() + "#t=1.25")
    finally:
        c.close()
    st = browser.page_state(run.stdout)
    say(f"narrow variant: {run.seconds:.1f} s, status={st.status!r} time={st.time} canvas={st.canvas}")
    assert st.errors == "", st.errors
    assert st.status == "ready"
    assert st.time == "1.250"
    assert st.canvas and st.canvas[0] == 0 and st.canvas[2] == 820, "the 3D view should span a narrow window"
    assert not [ln for ln in run.console_lines(page.as_uri()) if "Uncaught" in ln or "Error" in ln]


# Drives the page as a user would (keys, the slider, the buttons, the hash, a drag and a wheel on
# the canvas, playing) and writes what it saw into data-poe-checks.
INTERACT = """<script>
setTimeout(function () {
  var p = window.poePage, T = p.T, out = [], $ = function (id) { return document.getElementById(id); };
  function key(k) { window.dispatchEvent(new KeyboardEvent("keydown", { key: k, bubbles: true })); }
  function note(what, got, want) { out.push(what + "=" + (Math.abs(got - want) < 1e-9 ? "ok" : got + "!=" + want)); }
  key("End"); note("End", p.time, T[T.length - 1]);
  key("ArrowLeft"); note("Left", p.time, T[T.length - 2]);
  key("Home"); note("Home", p.time, T[0]);
  key("ArrowRight"); note("Right", p.time, T[1]);
  var s = $("poe-slider"); s.value = String(T[T.length - 1] / 2); s.dispatchEvent(new Event("input"));
  note("slider", p.time, T[T.length - 1] / 2);
  $("poe-shade").click(); $("poe-reset").click();
  $("poe-speed").value = "4"; $("poe-speed").dispatchEvent(new Event("change"));
  var c = document.querySelector("#poe-canvas-host canvas");
  c.dispatchEvent(new MouseEvent("mousedown", { clientX: 300, clientY: 300, button: 0, bubbles: true }));
  document.dispatchEvent(new MouseEvent("mousemove", { clientX: 360, clientY: 330, bubbles: true }));
  document.dispatchEvent(new MouseEvent("mouseup", { clientX: 360, clientY: 330, bubbles: true }));
  c.dispatchEvent(new WheelEvent("wheel", { deltaY: 120, bubbles: true }));
  location.hash = "#t=0&play";
  // Wait for the clock to move, checking every 200 ms for up to 4 s: under chromium's virtual
  // time one 1 s timer could fire before any animation frame had run (a flaky "played=no").
  var tries = 0;
  (function check() {
    if (p.time > T[0] || ++tries >= 20) {
      out.push("played=" + (p.time > T[0] ? "ok" : "no (t=" + p.time + ")"));
      document.body.dataset.poeChecks = out.join(" ");
    } else {
      setTimeout(check, 200);
    }
  })();
}, 50);
</script>"""


def test_controls_work_and_do_not_throw(chromium, page, tmp_path):
    """Keys, the slider, the buttons, the hash and the mouse on the page under test."""
    text = page.read_text(encoding="utf-8")
    cut = text.rindex("</body>")
    driven = tmp_path / "driven.html"
    driven.write_text(text[:cut] + INTERACT + text[cut:], encoding="utf-8")
    c = browser.Chromium(chromium, WIDTH, HEIGHT)
    try:
        run = c.capture(driven.as_uri() + "#t=0")
    finally:
        c.close()
    st = browser.page_state(run.stdout)
    m = re.search(r'data-poe-checks="([^"]*)"', run.stdout)
    checks = m.group(1) if m else None
    say(f"controls: {run.seconds:.1f} s, status={st.status!r}, checks: {checks}")
    assert st.errors == "", st.errors
    assert st.status == "ready"
    assert checks is not None, "the driving script did not finish"
    bad = [c for c in checks.split() if not c.endswith("=ok")]
    assert not bad, f"controls: {bad}"


def masked(img: browser.Image, rect) -> browser.Image:
    """A copy with the rectangle painted black."""
    x, y, w, h = rect
    rows = list(img.rows)
    for yy in range(max(0, y), min(img.height, y + h)):
        r = bytearray(rows[yy])
        r[3 * max(0, x):3 * min(img.width, x + w)] = bytes(3 * (min(img.width, x + w) - max(0, x)))
        rows[yy] = bytes(r)
    return browser.Image(img.width, img.height, rows)


# ---------------------------------------------------------------------------------------------
# the PNG decoder itself


def _encode_png(width, height, rows, channels, filters):
    """A PNG of the given rows with the given filter type per row (a reference encoder)."""
    bpp = channels
    out, prev = bytearray(), bytes(width * channels)
    for y, row in enumerate(rows):
        f = filters[y % len(filters)]
        enc = bytearray()
        for i, v in enumerate(row):
            a = row[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 0:
                pred = 0
            elif f == 1:
                pred = a
            elif f == 2:
                pred = b
            elif f == 3:
                pred = (a + b) // 2
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            enc.append((v - pred) & 255)
        out += bytes([f]) + enc
        prev = row
    color = {1: 0, 3: 2, 4: 6}[channels]

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, color, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(out))) + chunk(b"IEND", b"")


@pytest.mark.parametrize("channels", [3, 4])
def test_png_decoder_round_trip(tmp_path, channels):
    rnd = random.Random(7)
    w, h = 37, 11
    rows = [bytes(rnd.randrange(256) for _ in range(w * channels)) for _ in range(h)]
    p = tmp_path / "x.png"
    p.write_bytes(_encode_png(w, h, rows, channels, [0, 1, 2, 3, 4, 4, 3]))
    img = browser.read_png(p)
    want = [r if channels == 3 else bytes(v for i, v in enumerate(r) if i % 4 != 3) for r in rows]
    assert (img.width, img.height) == (w, h)
    assert img.rows == want
