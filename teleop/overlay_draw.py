"""The drawing of :func:`teleop.overlay.compose_frame`: the motions' colours, ASCII text with OpenCV's
Hershey fonts, and the EMG envelope strip (lines, channel band, label shading, threshold, segments,
time ticks)."""

from __future__ import annotations

import math

import cv2
import numpy as np

from him.motions import MOTION_NAMES, REST_LABEL

__all__ = [
    "AXIS",
    "BG",
    "GREEN",
    "GREY",
    "MOTION_COLOURS",
    "RED",
    "WHITE",
    "centred",
    "put_text",
    "strip",
    "text_width",
    "to_ascii",
]

MOTION_COLOURS: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)
"""RGB colour of motion id 0–9 (matplotlib's ``tab10``, as in the figures); ids ≥ 10 cycle."""

GREEN, RED, GREY, WHITE = (90, 220, 110), (240, 80, 70), (150, 150, 150), (235, 235, 235)
BG, _STRIP_BG, AXIS = (24, 24, 28), (16, 16, 20), (90, 90, 96)
_LINE_COLOURS = ((80, 200, 255), (255, 170, 60), (140, 230, 120), (230, 120, 230))
_THRESHOLD, _SEGMENT = (255, 200, 0), (250, 220, 60)
_FONT, _AA = cv2.FONT_HERSHEY_SIMPLEX, cv2.LINE_AA
_ASCII = {"µ": "u", "μ": "u", "−": "-", "–": "-", "—": "-", "…": "...", "×": "x", "°": "deg"}


def to_ascii(text: str) -> str:
    """``text`` for the Hershey fonts: µ as u, dashes as -, × as x, any other non-ASCII character as ?."""
    return "".join(c if c.isascii() else _ASCII.get(c, "?") for c in text)


def put_text(
    img: np.ndarray,
    text: str,
    org: tuple[int, int],
    scale: float,
    colour: tuple[int, int, int],
    *,
    bold: bool = False,
) -> int:
    """Draw ``text`` anti-aliased at baseline-left ``org``; return its width in pixels."""
    text = to_ascii(text)
    thick = 2 if bold else 1
    cv2.putText(img, text, org, _FONT, scale, colour, thick, _AA)
    return cv2.getTextSize(text, _FONT, scale, thick)[0][0]


def text_width(text: str, scale: float, bold: bool = False) -> int:
    """Width in pixels of ``text`` drawn by :func:`put_text` at ``scale``."""
    return cv2.getTextSize(to_ascii(text), _FONT, scale, 2 if bold else 1)[0][0]


def _bin(values: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Columns ``x`` (pixels, within ``[0, m)``) and values there: (k,) and (k, C); NaN where missing.

    With more samples than columns, each column holds the mean of its finite samples (a column with
    none is NaN); with fewer, the samples are spread evenly across the width.
    """
    n = values.shape[0]
    if n <= m:
        x = np.zeros(1) if n == 1 else np.linspace(0, m - 1, n)
        return x, values
    starts = np.searchsorted((np.arange(n) * m) // n, np.arange(m))
    finite = np.isfinite(values)
    sums = np.add.reduceat(np.where(finite, values, 0.0), starts, axis=0)
    counts = np.add.reduceat(finite.astype(np.int64), starts, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        means = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return np.arange(m, dtype=np.float64), means


def _polyline(
    img: np.ndarray, x: np.ndarray, y: np.ndarray, colour: tuple[int, int, int], thick: int
) -> None:
    """Draw the finite runs of ``(x, y)`` as lines; single finite points as dots."""
    ok = np.isfinite(y)
    edges = np.flatnonzero(np.diff(np.r_[0, ok.astype(np.int8), 0]))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        pts = np.stack([x[a:b], y[a:b]], axis=1).round().astype(np.int32)
        if b - a == 1:
            cv2.circle(img, (int(pts[0, 0]), int(pts[0, 1])), thick, colour, -1, _AA)
        else:
            cv2.polylines(img, [pts], False, colour, thick, _AA)


def _nice_ceil(v: float) -> float:
    """The smallest of 1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10 × 10^k that is ≥ ``v`` > 0 (an axis top)."""
    k = 10.0 ** math.floor(math.log10(v))
    return next(m * k for m in (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10) if m * k >= v * (1 - 1e-12))


def _runs(track: np.ndarray) -> list[tuple[int, int, int]]:
    """``(start, stop, value)`` of each run of equal values in a 1-D integer track."""
    edges = np.flatnonzero(np.diff(track)) + 1
    starts, stops = np.r_[0, edges], np.r_[edges, track.size]
    return [(int(a), int(b), int(track[a])) for a, b in zip(starts, stops, strict=True)]


def _shade_labels(plot: np.ndarray, col_labels: np.ndarray, s: float) -> None:
    """Shade each run of a true motion (one label per pixel column) in its colour, and name it."""
    shade, named = plot.copy(), []
    for a, b, lab in _runs(col_labels.astype(np.int64)):
        if lab != REST_LABEL:
            cv2.rectangle(
                shade, (a, 0), (b - 1, plot.shape[0] - 1), MOTION_COLOURS[lab % len(MOTION_COLOURS)], -1
            )
            named.append((a, b, MOTION_NAMES[lab] if 0 <= lab < len(MOTION_NAMES) else str(lab)))
    cv2.addWeighted(shade, 0.35, plot, 0.65, 0, dst=plot)
    for a, b, name in named:
        if text_width(name, 0.45 * s) + 6 < b - a:
            put_text(plot, name, (a + 4, round(16 * s)), 0.45 * s, WHITE)


def _plot_envelope(
    plot: np.ndarray, env: np.ndarray, idx: np.ndarray, threshold: float | None, s: float
) -> tuple[float, float]:
    """Draw the envelope lines (and the channel band, the threshold) into ``plot``; return its y range."""
    ph, m = plot.shape[:2]
    many = env.shape[1] > len(_LINE_COLOURS)
    x, binned = _bin(env, m)
    fin = np.isfinite(binned)
    binned = np.where(fin, binned, np.nan)
    if many:  # the mean of the finite channels of each column
        cnt = fin.sum(axis=1, keepdims=True)
        lines = np.where(
            cnt > 0, np.where(fin, binned, 0.0).sum(axis=1, keepdims=True) / np.maximum(cnt, 1), np.nan
        )
    else:
        lines = binned
    values = binned[fin]
    lo = min(0.0, float(values.min())) if values.size else 0.0
    hi = float(values.max()) if values.size else 1.0
    if threshold is not None:
        lo, hi = min(lo, threshold), max(hi, threshold)
    hi = lo + _nice_ceil(1.05 * (hi - lo)) if hi > lo else lo + 1.0

    def to_y(v: np.ndarray) -> np.ndarray:
        """Row of value ``v`` in the plot; NaN stays NaN (a gap)."""
        with np.errstate(invalid="ignore"):
            return np.where(np.isfinite(v), np.clip((ph - 1) * (hi - v) / (hi - lo), 0, ph - 1), np.nan)

    if many:  # a faint band from the smallest to the largest channel of each column
        top_v = np.where(fin, binned, -np.inf).max(axis=1)
        bot_v = np.where(fin, binned, np.inf).min(axis=1)
        per_col = np.arange(m) if env.shape[0] > m else idx  # the binned row each pixel column shows
        top_c, bot_c = to_y(top_v[per_col]).round(), to_y(bot_v[per_col]).round()  # NaN where missing
        rows = np.arange(ph)[:, None]
        band = (rows >= top_c[None, :]) & (rows <= bot_c[None, :])
        plot[band] = (0.7 * plot[band] + 0.3 * np.array(_LINE_COLOURS[0])).astype(np.uint8)
    if threshold is not None:
        ty, dash = round(float(to_y(np.array(threshold)))), max(4, round(8 * s))
        for a in range(0, m, 2 * dash):
            cv2.line(plot, (a, ty), (min(a + dash, m - 1), ty), _THRESHOLD, 1, _AA)
        org = (m - text_width("threshold", 0.4 * s) - 4, max(ty - 4, round(12 * s)))
        put_text(plot, "threshold", org, 0.4 * s, _THRESHOLD)
    if not values.size:
        centred(plot, "no finite samples", 0.6 * s)
    for c in range(lines.shape[1]):
        _polyline(plot, x, to_y(lines[:, c]), _LINE_COLOURS[c % len(_LINE_COLOURS)], max(1, round(2 * s)))
    return lo, hi


def centred(img: np.ndarray, label: str, scale: float) -> None:
    """Draw ``label`` in grey at the centre of ``img``."""
    org = ((img.shape[1] - text_width(label, scale)) // 2, img.shape[0] // 2)
    put_text(img, label, org, scale, GREY)


def _time_ticks(img: np.ndarray, x0: int, x1: int, y1: int, span: float, s: float) -> None:
    """Ticks every 0.5, 1, 2, 5, … s (at most seven) back from "now" at the right edge."""
    steps = (0.5, 1, 2, 5, 10, 20, 30, 60, 120, 300, 600)
    step = next((k for k in steps if span / k <= 6), None)
    if step is None:
        return
    for k in range(int(span // step) + 1):
        px = x1 - 1 - round(k * step / span * (x1 - x0 - 1))
        cv2.line(img, (px, y1), (px, y1 + round(10 * s)), AXIS, 1)
        tick = "now" if k == 0 else f"-{k * step:g} s"
        tw = text_width(tick, 0.4 * s)
        put_text(img, tick, (min(max(px - tw // 2, x0), x1 - tw), img.shape[0] - round(6 * s)), 0.4 * s, GREY)


def strip(
    width: int, height: int, s: float, env: np.ndarray, labels: np.ndarray | None,
    segment: np.ndarray | None, threshold: float | None, span: float | None, unit: str,
) -> np.ndarray:  # fmt: skip
    """The envelope strip, (height, width, 3) uint8 RGB: caption, ticks, shading, lines, segments."""
    img = np.empty((height, width, 3), np.uint8)
    img[:] = _STRIP_BG
    x0, x1, y0, y1 = round(56 * s), width - round(16 * s), round(24 * s), height - round(30 * s)
    plot = img[y0:y1, x0:x1]  # a view: drawing into it draws into the strip
    m, n = x1 - x0, env.shape[0]
    many = env.shape[1] > len(_LINE_COLOURS)
    caption = "EMG envelope" + (f", mean of {env.shape[1]} channels" if many else "") + f" ({unit})"
    put_text(img, caption, (x0, round(17 * s)), 0.5 * s, WHITE)
    if span is not None:
        last = f"last {span:g} s"
        put_text(img, last, (x1 - text_width(last, 0.5 * s), round(17 * s)), 0.5 * s, GREY)
        if span > 0:
            _time_ticks(img, x0, x1, y1, span, s)
    if n == 0:
        centred(plot, "no EMG yet", 0.6 * s)
        cv2.rectangle(img, (x0, y0), (x1 - 1, y1 - 1), AXIS, 1)
        return img
    # The sample each pixel column shows, for the label and segment tracks.
    cols = np.arange(m)
    idx = np.minimum(n - 1, (cols * n) // m) if n > m else np.rint(cols * (n - 1) / max(m - 1, 1)).astype(int)
    if labels is not None:
        _shade_labels(plot, labels[idx], s)
    lo, hi = _plot_envelope(plot, env, idx, threshold, s)
    cv2.rectangle(img, (x0, y0), (x1 - 1, y1 - 1), AXIS, 1)
    for v, y in ((hi, y0 + round(10 * s)), (lo, y1 - 2)):
        put_text(img, f"{v:.3g}", (x0 - 6 - text_width(f"{v:.3g}", 0.4 * s), y), 0.4 * s, GREY)
    if segment is not None:
        for a, b, on in _runs(segment[idx].astype(np.int8)):
            if on:
                cv2.rectangle(img, (x0 + a, y1 + round(3 * s)), (x0 + b - 1, y1 + round(8 * s)), _SEGMENT, -1)
    return img
