"""Tiny chart drawing for docs images: numpy pixels, a 5x7 bitmap font, PNG written with zlib + struct.

Not part of the runtime (only tools/policy_charts.py uses it). ``Canvas`` draws into an (H, W, 3) uint8
image; ``write_png(path, image)`` writes it. Charts: ``stacked_bars`` and ``line_chart``.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

# 5x7 glyphs, one string of 7 rows of 5 bits per character (upper case; lower case is drawn as upper)
_FONT = {
    "0": "01110 10001 10011 10101 11001 10001 01110", "1": "00100 01100 00100 00100 00100 00100 01110",
    "2": "01110 10001 00001 00010 00100 01000 11111", "3": "11110 00001 00001 01110 00001 00001 11110",
    "4": "00010 00110 01010 10010 11111 00010 00010", "5": "11111 10000 11110 00001 00001 10001 01110",
    "6": "00110 01000 10000 11110 10001 10001 01110", "7": "11111 00001 00010 00100 01000 01000 01000",
    "8": "01110 10001 10001 01110 10001 10001 01110", "9": "01110 10001 10001 01111 00001 00010 01100",
    "A": "01110 10001 10001 11111 10001 10001 10001", "B": "11110 10001 10001 11110 10001 10001 11110",
    "C": "01110 10001 10000 10000 10000 10001 01110", "D": "11100 10010 10001 10001 10001 10010 11100",
    "E": "11111 10000 10000 11110 10000 10000 11111", "F": "11111 10000 10000 11110 10000 10000 10000",
    "G": "01110 10001 10000 10111 10001 10001 01111", "H": "10001 10001 10001 11111 10001 10001 10001",
    "I": "01110 00100 00100 00100 00100 00100 01110", "J": "00111 00010 00010 00010 00010 10010 01100",
    "K": "10001 10010 10100 11000 10100 10010 10001", "L": "10000 10000 10000 10000 10000 10000 11111",
    "M": "10001 11011 10101 10101 10001 10001 10001", "N": "10001 10001 11001 10101 10011 10001 10001",
    "O": "01110 10001 10001 10001 10001 10001 01110", "P": "11110 10001 10001 11110 10000 10000 10000",
    "Q": "01110 10001 10001 10001 10101 10010 01101", "R": "11110 10001 10001 11110 10100 10010 10001",
    "S": "01111 10000 10000 01110 00001 00001 11110", "T": "11111 00100 00100 00100 00100 00100 00100",
    "U": "10001 10001 10001 10001 10001 10001 01110", "V": "10001 10001 10001 10001 10001 01010 00100",
    "W": "10001 10001 10001 10101 10101 10101 01010", "X": "10001 10001 01010 00100 01010 10001 10001",
    "Y": "10001 10001 01010 00100 00100 00100 00100", "Z": "11111 00001 00010 00100 01000 10000 11111",
    " ": "00000 00000 00000 00000 00000 00000 00000", "-": "00000 00000 00000 11111 00000 00000 00000",
    ".": "00000 00000 00000 00000 00000 01100 01100", ",": "00000 00000 00000 00000 01100 00100 01000",
    ":": "00000 01100 01100 00000 01100 01100 00000", "(": "00010 00100 01000 01000 01000 00100 00010",
    ")": "01000 00100 00010 00010 00010 00100 01000", "/": "00001 00010 00010 00100 01000 01000 10000",
    "%": "11001 11010 00010 00100 01000 01011 10011", "+": "00000 00100 00100 11111 00100 00100 00000",
    "=": "00000 00000 11111 00000 11111 00000 00000", "_": "00000 00000 00000 00000 00000 00000 11111",
    "'": "00100 00100 01000 00000 00000 00000 00000", "#": "01010 01010 11111 01010 11111 01010 01010",
}
_GLYPHS = {k: np.array([[c == "1" for c in row] for row in v.split()], bool) for k, v in _FONT.items()}

WHITE, BLACK, GREY = (255, 255, 255), (0, 0, 0), (200, 200, 200)
PHASE_COLOURS = {"ready": (86, 180, 233), "reaching": (230, 159, 0), "adapting": (0, 158, 115),
                 "catching": (204, 121, 167), "after": (225, 225, 225)}


def write_png(path, image: np.ndarray) -> None:
    """Write an (H, W, 3) uint8 image as an 8-bit RGB PNG."""
    image = np.ascontiguousarray(image, dtype=np.uint8)
    h, w, _ = image.shape
    raw = b"".join(b"\x00" + image[y].tobytes() for y in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


class Canvas:
    """An RGB image (height, width) with a white background; coordinates are pixels, y down."""

    def __init__(self, width: int, height: int):
        self.img = np.full((height, width, 3), 255, np.uint8)

    def rect(self, x0, y0, x1, y1, colour) -> None:
        """Fill the pixel box [x0, x1) x [y0, y1) (clipped)."""
        h, w, _ = self.img.shape
        x0, x1 = sorted((int(round(x0)), int(round(x1))))
        y0, y1 = sorted((int(round(y0)), int(round(y1))))
        self.img[max(y0, 0):min(y1, h), max(x0, 0):min(x1, w)] = colour

    def line(self, x0, y0, x1, y1, colour, width: int = 1) -> None:
        """A straight line between two points."""
        n = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
        for x, y in zip(np.linspace(x0, x1, n), np.linspace(y0, y1, n)):
            self.rect(x - width // 2, y - width // 2, x - width // 2 + width, y - width // 2 + width, colour)

    def text(self, x, y, s: str, colour=BLACK, scale: int = 2, anchor: str = "left") -> None:
        """Draw ``s`` with its top at y; anchor "left", "centre" or "right" at x."""
        s = s.upper()
        width = len(s) * 6 * scale
        x = x - width / 2 if anchor == "centre" else x - width if anchor == "right" else x
        for i, ch in enumerate(s):
            g = _GLYPHS.get(ch, _GLYPHS["#"])
            ys, xs = np.nonzero(g)
            for yy, xx in zip(ys, xs):
                px = x + (i * 6 + xx) * scale
                self.rect(px, y + yy * scale, px + scale, y + (yy + 1) * scale, colour)


def _axes(c: Canvas, box, y_max: float, y_label: str, ticks: int = 5, fmt="{:.1f}") -> None:
    x0, y0, x1, y1 = box
    for k in range(ticks + 1):
        v = y_max * k / ticks
        y = y1 - (y1 - y0) * k / ticks
        c.line(x0, y, x1, y, GREY)
        c.text(x0 - 6, y - 7, fmt.format(v), scale=2, anchor="right")
    c.line(x0, y0, x0, y1, BLACK, 2)
    c.line(x0, y1, x1, y1, BLACK, 2)
    c.text(x0, y0 - 26, y_label, scale=2)


def stacked_bars(path, bars: list[dict], labels: list[str], title: str, y_label: str, keys: list[str],
                 y_max: float | None = None, x_label: str = "", width: int = 1000, height: int = 520) -> None:
    """One stacked bar per dict of ``bars`` ({key: value}), stacked in ``keys`` order with PHASE_COLOURS,
    x tick ``labels`` (every one that fits), a legend, and a title. Writes a PNG to ``path``."""
    c = Canvas(width, height)
    box = (90, 104, width - 30, height - 90)
    y_max = y_max or max(sum(b.get(k, 0.0) for k in keys) for b in bars) or 1.0
    _axes(c, box, y_max, y_label)
    x0, y0, x1, y1 = box
    slot = (x1 - x0) / len(bars)
    every = max(1, int(np.ceil(len(bars) * 40 / (x1 - x0))))
    for i, b in enumerate(bars):
        left, right = x0 + i * slot + slot * 0.12, x0 + (i + 1) * slot - slot * 0.12
        base = 0.0
        for k in keys:
            v = b.get(k, 0.0)
            if v > 0:
                c.rect(left, y1 - (y1 - y0) * (base + v) / y_max, right, y1 - (y1 - y0) * base / y_max,
                       PHASE_COLOURS.get(k, GREY))
            base += v
        if i % every == 0:
            c.text((left + right) / 2, y1 + 8, labels[i], scale=2, anchor="centre")
    c.text(width / 2, 12, title, scale=3, anchor="centre")
    if x_label:
        c.text(width / 2, height - 30, x_label, scale=2, anchor="centre")
    lx = x0 + 200
    for k in keys:
        c.rect(lx, 46, lx + 16, 62, PHASE_COLOURS.get(k, GREY))
        c.text(lx + 22, 47, k, scale=2)
        lx += 40 + len(k) * 12
    write_png(path, c.img)


def line_chart(path, series: list[tuple[str, np.ndarray, tuple]], title: str, y_label: str, x_label: str,
               y_range: tuple[float, float], width: int = 1000, height: int = 520, hlines=()) -> None:
    """Lines (name, y values (n,), colour) over x = 1..n in ``y_range``; ``hlines`` = [(y, name, colour)]
    dashed reference lines. Writes a PNG to ``path``."""
    c = Canvas(width, height)
    box = (110, 104, width - 30, height - 80)
    x0, y0, x1, y1 = box
    lo, hi = y_range
    for k in range(6):
        v = lo + (hi - lo) * k / 5
        y = y1 - (y1 - y0) * k / 5
        c.line(x0, y, x1, y, GREY)
        c.text(x0 - 6, y - 7, f"{v:.0f}", anchor="right")
    c.line(x0, y0, x0, y1, BLACK, 2)
    c.line(x0, y1, x1, y1, BLACK, 2)
    c.text(x0, y0 - 26, y_label)
    n = max(len(s[1]) for s in series)
    for k in range(6):
        xv = round(n * k / 5)
        c.text(x0 + (x1 - x0) * k / 5, y1 + 8, str(xv), anchor="centre")
    c.text(width / 2, height - 30, x_label, anchor="centre")

    def ypix(v):
        return y1 - (y1 - y0) * (np.clip(v, lo, hi) - lo) / (hi - lo)

    for v, name, colour in hlines:
        for xs in np.arange(x0, x1, 16):
            c.line(xs, ypix(v), min(xs + 8, x1), ypix(v), colour, 2)
    for name, ys, colour in series:
        xs = x0 + (x1 - x0) * np.arange(1, len(ys) + 1) / n
        for a in range(len(ys) - 1):
            c.line(xs[a], ypix(ys[a]), xs[a + 1], ypix(ys[a + 1]), colour, 2)
    c.text(width / 2, 12, title, scale=3, anchor="centre")
    lx = x0 + 20
    for name, _, colour in list(series) + [(n_, None, col) for _, n_, col in hlines]:
        c.rect(lx, 48, lx + 16, 56, colour)
        c.text(lx + 22, 45, name)
        lx += 50 + len(name) * 12
    write_png(path, c.img)
