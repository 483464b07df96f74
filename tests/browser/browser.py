"""Helpers for the headless-browser test of `poe view` pages (standard library only).

- `Chromium`: runs Debian's chromium headless (SwiftShader WebGL) for a screenshot or a DOM dump
  of a page, with its stderr log.
- `read_png`: a small PNG decoder (8-bit greyscale/RGB/RGBA, non-interlaced: what chromium
  writes) into an `Image` of RGB rows.
- image statistics for the checks: distinct colours, the share of pixels off the background,
  and the share of pixels that changed between two images, inside a rectangle.
"""

from __future__ import annotations

import html
import os
import re
import shutil
import struct
import subprocess
import tempfile
import zlib
from dataclasses import dataclass
from pathlib import Path

# ---------------------------------------------------------------------------------------------
# chromium

CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")

# WebGL without a GPU: ANGLE on SwiftShader (the software Vulkan/GL that chromium ships).
# --enable-unsafe-swiftshader: chromium >= 137 refuses the SwiftShader WebGL fallback without it.
# --virtual-time-budget: the page's load, scripts and timers run on a virtual clock; the shot is
# taken when 5 s of it have passed (or the page goes idle), so slow software rendering is waited
# for deterministically.
# --kiosk --screen-info={WxH} (added with the size): with --window-size alone, chromium 148's
# headless window lays the page out at 1400x761 (the window less an emulated browser frame) for
# --dump-dom, while --screenshot resizes the view to 1400x900 first; in kiosk mode on a screen of
# the window's size both see the same 1400x900 viewport, so the DOM's rectangles match the PNG.
BASE_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-gpu-sandbox",
    "--hide-scrollbars",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-extensions",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--mute-audio",
    "--virtual-time-budget=5000",
    "--enable-logging=stderr",
    "--v=0",
)


def find_chromium() -> str | None:
    env = os.environ.get("POE_CHROMIUM")
    if env:
        return env
    for c in CHROMIUM_CANDIDATES:
        if os.access(c, os.X_OK):
            return c
    return shutil.which("chromium") or shutil.which("chromium-browser")


@dataclass
class Run:
    argv: list[str]
    returncode: int
    stdout: str
    stderr: str
    seconds: float

    def console_lines(self, page_url_prefix: str) -> list[str]:
        """The browser log's console lines (`...:CONSOLE(...)] "message", source: URL (line)`)
        that come from the page."""
        return [ln for ln in self.stderr.splitlines() if "CONSOLE" in ln and page_url_prefix in ln]


class Chromium:
    def __init__(self, exe: str, width: int = 1400, height: int = 900, extra: tuple[str, ...] = ()):
        self.exe = exe
        self.width, self.height = width, height
        self.extra = tuple(extra)
        # a profile of our own (no user's settings, no first-run noise); one run at a time uses it
        self.profile = tempfile.mkdtemp(prefix="poe-chromium-")

    def close(self):
        shutil.rmtree(self.profile, ignore_errors=True)

    def _run(self, action: list[str], url: str, timeout: float = 60) -> Run:
        import time

        argv = [self.exe, *BASE_FLAGS, f"--window-size={self.width},{self.height}", "--kiosk",
                f"--screen-info={{{self.width}x{self.height}}}",
                f"--user-data-dir={self.profile}", *self.extra, *action, url]
        t0 = time.monotonic()
        p = subprocess.run(argv, capture_output=True, text=True, timeout=timeout,
                           env={**os.environ, "LANG": "C.UTF-8"})
        return Run(argv, p.returncode, p.stdout, p.stderr, time.monotonic() - t0)

    def capture(self, url: str, screenshot: Path | None = None) -> Run:
        """Loads the page; its DOM (after the virtual time budget) is the run's stdout, and with
        `screenshot` a PNG of the window is written there from the same run."""
        action = ["--dump-dom"]
        if screenshot is not None:
            screenshot.unlink(missing_ok=True)
            action.insert(0, f"--screenshot={screenshot}")
        return self._run(action, url)


# ---------------------------------------------------------------------------------------------
# the page's state, from a DOM dump


@dataclass
class PageState:
    status: str | None
    time: str | None
    webgl: str | None
    viewport: tuple[int, int] | None  # the page's window.innerWidth, innerHeight
    canvas: tuple[int, int, int, int] | None  # the 3D canvas, x, y, width, height (CSS px)
    hud: tuple[int, int, int, int] | None  # the text overlay at its top left
    errors: str
    warnings: str
    message: str | None  # the visible message in the 3D view (WebGL unavailable, bad data)


def _attr(tag: str, name: str) -> str | None:
    m = re.search(r'\s' + re.escape(name) + r'="([^"]*)"', tag)
    return html.unescape(m.group(1)) if m else None


def page_state(dom: str) -> PageState:
    """Reads the body's data-poe-* attributes and the #poe-errors / #poe-warnings / #poe-message
    elements from `--dump-dom` output (the elements are found by their opening tags, which the
    inlined scripts never contain)."""
    body = re.search(r"<body\b[^>]*>", dom)
    tag = body.group(0) if body else ""

    def element(id_: str) -> tuple[str | None, bool]:
        m = re.search(r'<(pre|div) id="' + id_ + r'"([^>]*)>(.*?)</\1>', dom, re.S)
        if not m:
            return None, True
        return html.unescape(m.group(3)), " hidden" in m.group(2)

    errors, _ = element("poe-errors")
    warnings, _ = element("poe-warnings")
    message, hidden = element("poe-message")
    def rect(name):
        v = _attr(tag, name)
        return tuple(int(x) for x in v.split(",")) if v else None

    return PageState(
        status=_attr(tag, "data-poe-status"),
        time=_attr(tag, "data-poe-time"),
        webgl=_attr(tag, "data-poe-webgl"),
        viewport=rect("data-poe-viewport"),
        canvas=rect("data-poe-canvas"),
        hud=rect("data-poe-hud"),
        errors=(errors or "").strip(),
        warnings=(warnings or "").strip(),
        message=None if hidden else (message or "").strip(),
    )


# ---------------------------------------------------------------------------------------------
# PNG


@dataclass
class Image:
    width: int
    height: int
    rows: list[bytes]  # RGB, 3 bytes a pixel

    def pixel(self, x: int, y: int) -> tuple[int, int, int]:
        r = self.rows[y]
        return r[3 * x], r[3 * x + 1], r[3 * x + 2]


def _unfilter(kind: int, cur: bytes, prev: bytes, bpp: int) -> bytes:
    if kind == 0:
        return cur
    n = len(cur)
    if kind == 1:  # Sub: a running sum per channel
        out = bytearray(n)
        for c in range(bpp):
            acc = 0
            vals = bytearray()
            for v in cur[c::bpp]:
                acc = (acc + v) & 255
                vals.append(acc)
            out[c::bpp] = vals
        return bytes(out)
    if kind == 2:  # Up
        return bytes([(a + b) & 255 for a, b in zip(cur, prev)])
    out = bytearray(cur)
    if kind == 3:  # Average
        for i in range(bpp):
            out[i] = (out[i] + (prev[i] >> 1)) & 255
        for i in range(bpp, n):
            out[i] = (out[i] + ((out[i - bpp] + prev[i]) >> 1)) & 255
        return bytes(out)
    if kind == 4:  # Paeth
        for i in range(bpp):
            out[i] = (out[i] + prev[i]) & 255
        for i in range(bpp, n):
            a = out[i - bpp]
            b = prev[i]
            c = prev[i - bpp]
            pa = b - c
            pb = a - c
            pc = pa + pb
            if pa < 0:
                pa = -pa
            if pb < 0:
                pb = -pb
            if pc < 0:
                pc = -pc
            if pa <= pb and pa <= pc:
                out[i] = (out[i] + a) & 255
            elif pb <= pc:
                out[i] = (out[i] + b) & 255
            else:
                out[i] = (out[i] + c) & 255
        return bytes(out)
    raise ValueError(f"PNG: unknown filter type {kind}")


def read_png(path: Path) -> Image:
    """Decodes an 8-bit, non-interlaced greyscale, RGB or RGBA PNG (alpha dropped) into RGB rows."""
    data = Path(path).read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG file")
    pos, idat, ihdr = 8, [], None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        ctype = data[pos + 4:pos + 8]
        chunk = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if ctype == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", chunk)
        elif ctype == b"IDAT":
            idat.append(chunk)
        elif ctype == b"IEND":
            break
    if ihdr is None:
        raise ValueError(f"{path}: no IHDR chunk")
    width, height, depth, color, _compression, _filter, interlace = ihdr
    channels = {0: 1, 2: 3, 6: 4}.get(color)
    if depth != 8 or channels is None or interlace != 0:
        raise ValueError(f"{path}: unsupported PNG (bit depth {depth}, colour type {color}, interlace {interlace})")
    raw = zlib.decompress(b"".join(idat))
    stride = width * channels
    if len(raw) != height * (stride + 1):
        raise ValueError(f"{path}: {len(raw)} bytes of image data, expected {height * (stride + 1)}")
    rows, prev = [], bytes(stride)
    for y in range(height):
        o = y * (stride + 1)
        cur = _unfilter(raw[o], raw[o + 1:o + 1 + stride], prev, channels)
        prev = cur
        if channels == 3:
            rows.append(cur)
        elif channels == 4:
            rgb = bytearray(width * 3)
            rgb[0::3], rgb[1::3], rgb[2::3] = cur[0::4], cur[1::4], cur[2::4]
            rows.append(bytes(rgb))
        else:
            rows.append(bytes(v for v in cur for _ in range(3)))
    return Image(width, height, rows)


# ---------------------------------------------------------------------------------------------
# statistics in a rectangle (x, y, w, h), clipped to the image


def _clip(img: Image, rect):
    x, y, w, h = rect
    x0, y0 = max(0, x), max(0, y)
    x1, y1 = min(img.width, x + w), min(img.height, y + h)
    if x1 <= x0 or y1 <= y0:
        raise ValueError(f"rectangle {rect} is outside the {img.width}x{img.height} image")
    return x0, y0, x1, y1


def _pixels(img: Image, rect):
    x0, y0, x1, y1 = _clip(img, rect)
    for y in range(y0, y1):
        row = img.rows[y]
        yield row[3 * x0:3 * x1]


def region_stats(img: Image, rect, background: tuple[int, int, int], tol: int = 12) -> dict:
    """Distinct colours, and the share of pixels further than `tol` (per channel) from
    `background`, in the rectangle."""
    colours = set()
    off = total = 0
    br, bg, bb = background
    for row in _pixels(img, rect):
        n = len(row) // 3
        total += n
        colours.update(int.from_bytes(row[3 * i:3 * i + 3], "big") for i in range(0, n, 2))
        r, g, b = row[0::3], row[1::3], row[2::3]
        off += sum(1 for i in range(n) if abs(r[i] - br) > tol or abs(g[i] - bg) > tol or abs(b[i] - bb) > tol)
    return {"distinct_colours": len(colours), "off_background": off / max(total, 1), "pixels": total}


def changed_fraction(a: Image, b: Image, rect, tol: int = 24) -> float:
    """The share of pixels of the rectangle whose colour differs by more than `tol` (in the sum
    of the absolute channel differences) between the two images."""
    changed = total = 0
    for ra, rb in zip(_pixels(a, rect), _pixels(b, rect)):
        n = len(ra) // 3
        total += n
        changed += sum(
            1 for i in range(n)
            if abs(ra[3 * i] - rb[3 * i]) + abs(ra[3 * i + 1] - rb[3 * i + 1]) + abs(ra[3 * i + 2] - rb[3 * i + 2]) > tol
        )
    return changed / max(total, 1)


def most_common_colour(img: Image, rect) -> tuple[tuple[int, int, int], float]:
    """The most frequent colour in the rectangle (every 4th pixel) and its share."""
    counts: dict[bytes, int] = {}
    n = 0
    for row in _pixels(img, rect):
        for i in range(0, len(row) // 3, 4):
            k = row[3 * i:3 * i + 3]
            counts[k] = counts.get(k, 0) + 1
            n += 1
    k, c = max(counts.items(), key=lambda kv: kv[1])
    return (k[0], k[1], k[2]), c / max(n, 1)
