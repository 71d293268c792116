"""The frame of the teleoperation video: two hands side by side, the labels, and the EMG envelope.

:func:`compose_frame` is pure numpy + OpenCV drawing and knows nothing of the simulator: the caller
renders the two hands (or passes ``None`` where there is no picture) and hands over the recent EMG
envelope. The layout, for the default 480×360 panels (every size scales with the panel width):

* a header, 72 px: the recognised motion and its confidence, coloured green when it equals the true
  label, red when it differs, grey for rest or no decision, white when the truth is unknown; the true
  label with its colour swatch and the word *match* / *mismatch*; the time; a status line;
* the two panels, 2 × 480×360, each titled in its top-left corner; a picture of another size is
  scaled to fit and centred (letterboxed), never distorted;
* the envelope strip, 150 px: the last seconds of the EMG envelope, newest at the right. Up to four
  columns are drawn one line each (e.g. channel groups); more columns are drawn as their mean, over a
  faint band from the smallest to the largest channel. Behind the lines, the true motion of every
  sample shades the strip in that motion's colour and is named; a dashed line marks the threshold; a
  yellow bar under the plot marks where the segmenter found activity. Missing samples (NaN or inf) are
  gaps in the lines.

Frames are RGB, so colours below are RGB triples; write a frame with OpenCV after
``cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)``. OpenCV's Hershey fonts are ASCII only: ``µ`` is drawn as
``u``, other non-ASCII characters as ``?``.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError
from him.motions import MOTION_NAMES
from him.stream.markers import REST_MARKER
from teleop.overlay_draw import (
    AXIS,
    BG,
    GREEN,
    GREY,
    MOTION_COLOURS,
    RED,
    WHITE,
    centred,
    put_text,
    strip,
    text_width,
)

__all__ = ["MOTION_COLOURS", "compose_frame"]

_MAX_COLUMNS = 256
_MAX_ABS = 1e300


def _check_label(value: object, name: str) -> str | None:
    if value is not None and not isinstance(value, str):
        raise InvalidInputError(f"{name} must be a motion name (str) or None, got {type(value).__name__}")
    return value


def _check_number(value: object, name: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInputError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and lo <= v <= hi):
        raise InvalidInputError(f"{name} must be finite and in [{lo:g}, {hi:g}], got {value!r}")
    return v


def _check_image(img: npt.ArrayLike | None, name: str) -> np.ndarray | None:
    if img is None:
        return None
    arr = np.asarray(img)
    if arr.ndim == 2:
        arr = np.repeat(arr[:, :, None], 3, axis=2)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.shape[0] == 0 or arr.shape[1] == 0 or arr.dtype != np.uint8:
        raise InvalidInputError(
            f"{name} has shape {arr.shape} and dtype {arr.dtype}; expected (H, W, 3) uint8 RGB, "
            "(H, W) uint8 grey, or None"
        )
    return arr


def _check_envelope(
    envelope: npt.ArrayLike | None, labels: npt.ArrayLike | None, segment: npt.ArrayLike | None
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Return the envelope as (n, C) float64 and the per-sample tracks, checked against its length."""
    env = np.zeros((0, 1)) if envelope is None else np.asarray(envelope)
    if env.dtype.kind not in "biuf":
        raise InvalidInputError(f"envelope has dtype {env.dtype}; expected real numbers")
    if env.ndim == 1:
        env = env[:, None]
    if env.ndim != 2 or (env.shape[1] == 0 and env.shape[0] > 0):
        raise InvalidInputError(f"envelope has shape {env.shape}; expected (n,) or (n, n_channels)")
    if env.shape[1] > _MAX_COLUMNS:
        raise InvalidInputError(
            f"envelope has {env.shape[1]} channels and {env.shape[0]} samples; expected (n, n_channels) "
            f"with at most {_MAX_COLUMNS} channels: was it passed channels-first? transpose it"
        )
    # Beyond ±1e300 nothing is legible anyway; the bound keeps the axis arithmetic finite.
    env = np.clip(env.astype(np.float64), -_MAX_ABS, _MAX_ABS)
    n = env.shape[0]
    tracks = []
    for track, name, kinds in ((labels, "envelope_labels", "iu"), (segment, "segment", "b")):
        if track is None:
            tracks.append(None)
            continue
        arr = np.asarray(track)
        if arr.shape != (n,) or arr.dtype.kind not in kinds:
            want = "integer motion ids (-1 = rest)" if kinds == "iu" else "bool"
            raise InvalidInputError(
                f"{name} has shape {arr.shape} and dtype {arr.dtype}; "
                f"expected ({n},) {want}, one per envelope sample"
            )
        tracks.append(arr)
    return env, tracks[0], tracks[1]


def _fit(img: np.ndarray | None, width: int, height: int) -> np.ndarray:
    """``img`` scaled to fit ``width × height`` and centred on the background, or a placeholder."""
    panel = np.empty((height, width, 3), np.uint8)
    panel[:] = BG
    if img is None:
        centred(panel, "no picture", 0.7 * width / 480)
        return panel
    h, w = img.shape[:2]
    k = min(width / w, height / h)
    nw, nh = max(1, min(width, round(w * k))), max(1, min(height, round(h * k)))
    if (nw, nh) != (w, h):
        img = cv2.resize(img, (nw, nh), interpolation=cv2.INTER_AREA if k < 1 else cv2.INTER_LINEAR)
    x0, y0 = (width - nw) // 2, (height - nh) // 2
    panel[y0 : y0 + nh, x0 : x0 + nw] = img
    return panel


def _verdict(recognised: str | None, truth: str | None) -> tuple[tuple[int, int, int], str]:
    if recognised is None or recognised == REST_MARKER:
        return GREY, ""
    if truth is None:
        return WHITE, ""
    return (GREEN, "match") if recognised == truth else (RED, "mismatch")


def _label_colour(name: str | None) -> tuple[int, int, int]:
    if name in MOTION_NAMES:
        return MOTION_COLOURS[MOTION_NAMES.index(name)]
    return GREY


def _header(
    width: int, height: int, s: float, recognised: str | None, truth: str | None,
    confidence: float | None, t: float, status: str,
) -> np.ndarray:  # fmt: skip
    img = np.empty((height, width, 3), np.uint8)
    img[:] = BG
    colour, word = _verdict(recognised, truth)
    x, y1, y2 = round(16 * s), round(34 * s), round(62 * s)
    x += put_text(img, "recognised ", (x, y1), 0.6 * s, GREY)
    label = "no decision" if recognised is None else recognised
    x += put_text(img, label, (x, y1), 1.0 * s, colour, bold=True)
    if confidence is not None:
        put_text(img, f"  {100 * confidence:.0f}%", (x, y1), 0.7 * s, colour)
    clock = f"t = {t:.2f} s"
    put_text(img, clock, (width - round(16 * s) - text_width(clock, 0.7 * s), y1), 0.7 * s, WHITE)
    x = round(16 * s)
    x += put_text(img, "truth ", (x, y2), 0.6 * s, GREY)
    if truth is not None and truth != REST_MARKER:
        side = round(12 * s)
        cv2.rectangle(img, (x, y2 - side), (x + side, y2), _label_colour(truth), -1)
        x += side + round(6 * s)
    x += put_text(img, "unknown" if truth is None else truth, (x, y2), 0.6 * s, WHITE)
    if word:
        put_text(img, f"   {word}", (x, y2), 0.6 * s, colour)
    if status:
        put_text(img, status, (width - round(16 * s) - text_width(status, 0.5 * s), y2), 0.5 * s, GREY)
    return img


def compose_frame(
    left: npt.ArrayLike | None,
    right: npt.ArrayLike | None,
    *,
    left_title: str = "demonstrator",
    right_title: str = "robot hand",
    recognised: str | None = None,
    truth: str | None = None,
    confidence: float | None = None,
    t: float = 0.0,
    envelope: npt.ArrayLike | None = None,
    envelope_labels: npt.ArrayLike | None = None,
    segment: npt.ArrayLike | None = None,
    threshold: float | None = None,
    envelope_span: float | None = None,
    envelope_unit: str = "µV",
    status: str = "",
    panel_size: tuple[int, int] = (480, 360),
) -> np.ndarray:
    """Compose one video frame: header, the two hands side by side, and the EMG envelope strip.

    Args:
        left: the demonstrator's hand, (H, W, 3) uint8 RGB or (H, W) uint8 grey; ``None`` draws a
            placeholder. Scaled to fit its panel, aspect kept.
        right: the robot hand, as ``left``.
        left_title: title of the left panel.
        right_title: title of the right panel.
        recognised: the recogniser's current motion name, ``"rest"``, or ``None`` (no decision yet).
        truth: the true motion name or ``"rest"`` where known, else ``None``.
        confidence: the recogniser's confidence in [0, 1], shown as a percentage; ``None`` hides it.
        t: time of the frame, seconds.
        envelope: recent EMG envelope, oldest first, newest at the right edge: (n,) or (n, C), any unit;
            NaN and inf are drawn as gaps; ``None`` or n = 0 draws an empty strip.
        envelope_labels: (n,) integer true motion id of each envelope sample (-1 = rest), shaded.
        segment: (n,) bool, where the segmenter found activity, drawn as a bar under the plot.
        threshold: the segmentation threshold in the envelope's unit, drawn dashed.
        envelope_span: seconds the n samples cover, for the time ticks; ``None`` draws no ticks.
        envelope_unit: unit of the envelope, for the caption.
        status: a short line at the right of the header (e.g. ``"IK 100 Hz | real time x1.0"``).
        panel_size: ``(width, height)`` of each panel, pixels, both even and ≥ 160×120; text, header
            and strip scale with the width.

    Returns:
        (72 s + H + 150 s, 2 W, 3) uint8 RGB with s = W / 480 (582 × 960 for the default panels).

    Raises:
        InvalidInputError: an image, track or the envelope has the wrong shape or dtype, a label is not
            a string, or a number is out of range.
    """
    if not (
        isinstance(panel_size, tuple | list)
        and len(panel_size) == 2
        and all(isinstance(v, int | np.integer) and not isinstance(v, bool) for v in panel_size)
        and panel_size[0] >= 160
        and panel_size[1] >= 120
        and panel_size[0] % 2 == 0
        and panel_size[1] % 2 == 0
    ):
        raise InvalidInputError(
            f"panel_size must be (width, height), even integers ≥ (160, 120), got {panel_size!r}"
        )
    pw, ph = int(panel_size[0]), int(panel_size[1])
    left_img, right_img = _check_image(left, "left"), _check_image(right, "right")
    recognised, truth = _check_label(recognised, "recognised"), _check_label(truth, "truth")
    for name, value in (("left_title", left_title), ("right_title", right_title), ("status", status)):
        if not isinstance(value, str):
            raise InvalidInputError(f"{name} must be a str, got {type(value).__name__}")
    conf = None if confidence is None else _check_number(confidence, "confidence", 0.0, 1.0)
    t = _check_number(t, "t")
    thr = None if threshold is None else _check_number(threshold, "threshold", -_MAX_ABS, _MAX_ABS)
    span = None if envelope_span is None else _check_number(envelope_span, "envelope_span", 0.0)
    env, labels, seg = _check_envelope(envelope, envelope_labels, segment)

    s = pw / 480
    header_h, strip_h = 2 * round(36 * s), 2 * round(75 * s)
    header = _header(2 * pw, header_h, s, recognised, truth, conf, t, status)
    panels = []
    for img, title in ((left_img, left_title), (right_img, right_title)):
        panel = _fit(img, pw, ph)
        if title:
            tw = text_width(title, 0.6 * s)
            box = panel[: round(30 * s), : tw + round(20 * s)]
            box[:] = (box * 0.45).astype(np.uint8)
            put_text(panel, title, (round(10 * s), round(21 * s)), 0.6 * s, WHITE)
        panels.append(panel)
    body = np.concatenate(panels, axis=1)
    body[:, pw - 1 : pw + 1] = AXIS  # a thin divider
    bottom = strip(2 * pw, strip_h, s, env, labels, seg, thr, span, envelope_unit)
    return np.ascontiguousarray(np.concatenate([header, body, bottom], axis=0))
