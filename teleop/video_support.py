"""The checks and plumbing of :class:`teleop.video.VideoWriter`: encoder options, the target path, the
MP4 index test, SIGINT held back while a frame is handed to ffmpeg, and the imageio-ffmpeg import."""

from __future__ import annotations

import contextlib
import math
import os
import signal
import threading
from collections.abc import Generator, Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from him._validation import format_choices
from him.errors import InvalidInputError
from him.stream import DependencyNotInstalledError

__all__ = [
    "CRF_RANGE",
    "FPS_RANGE",
    "PRESETS",
    "VIDEO_EXTRA_HINT",
    "check_options",
    "check_target",
    "frame_error",
    "has_index",
    "import_imageio_ffmpeg",
    "is_int",
    "release",
    "remove_quietly",
    "sigint_held",
]

FPS_RANGE = (1.0, 240.0)
"""Accepted frame rates, frames per second (inclusive)."""
CRF_RANGE = (0, 51)
"""libx264's constant-rate-factor scale: 0 is lossless, 23 its default, 51 the worst."""
PRESETS = tuple("ultrafast superfast veryfast faster fast medium slow slower veryslow".split())
"""libx264 speed presets, fastest first (a faster preset gives a larger file at the same quality)."""


VIDEO_EXTRA_HINT = 'pip install "imageio-ffmpeg>=0.5.1"'
"""How to install what video writing needs (a dependency of him-skill-transfer, so normally present)."""


def import_imageio_ffmpeg() -> ModuleType:
    """Import :mod:`imageio_ffmpeg` and check that it finds an ffmpeg binary.

    Raises:
        DependencyNotInstalledError: imageio-ffmpeg is missing, or it finds no ffmpeg executable.
    """
    try:
        import imageio_ffmpeg
    except ImportError as exc:
        raise DependencyNotInstalledError(
            f"writing videos needs imageio-ffmpeg, which is not installed ({exc}); "
            f"install it with: {VIDEO_EXTRA_HINT}"
        ) from exc
    try:
        imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as exc:  # no binary in the wheel for this platform, none on PATH
        raise DependencyNotInstalledError(
            f"imageio-ffmpeg found no ffmpeg executable ({exc}); reinstall it with {VIDEO_EXTRA_HINT}, "
            "or point IMAGEIO_FFMPEG_EXE at an ffmpeg with libx264"
        ) from exc
    return imageio_ffmpeg


@contextlib.contextmanager
def sigint_held() -> Iterator[None]:
    """Hold back SIGINT and SIGTERM in the main thread for the duration; deliver the first one received (as
    its old handler would) after.

    Both are held: a verb turns SIGTERM into an interrupt too (:mod:`teleop.cli_signals`), and an
    interrupt raised inside imageio-ffmpeg's frame writer kills ffmpeg before it writes the MP4 index.
    Elsewhere than in the main thread no handler can be installed (nor are signals delivered there), and
    the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[tuple[int, Any]] = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, lambda signum, frame: received.append((signum, frame))) for s in held}
    try:
        yield
    finally:
        for s in held:
            signal.signal(s, previous[s])
        if received:
            signum, frame = received[0]
            handler = previous[signum]
            if callable(handler):
                handler(signum, frame)
            elif (
                signum == signal.SIGINT and handler != signal.SIG_IGN
            ):  # SIG_DFL, or installed outside Python
                raise KeyboardInterrupt
            elif signum == signal.SIGTERM and handler == signal.SIG_DFL:
                signal.raise_signal(signal.SIGTERM)  # the default action: terminate


def has_index(path: Path) -> bool:
    """Whether ``path`` is an ISO-BMFF (MP4) file whose top level holds an ``ftyp`` and a ``moov`` box."""
    seen: set[bytes] = set()
    try:
        size_total = path.stat().st_size
        with path.open("rb") as f:
            pos = 0
            while pos + 8 <= size_total:
                f.seek(pos)
                header = f.read(8)
                size, kind = int.from_bytes(header[:4], "big"), header[4:8]
                if size == 1:  # 64-bit size follows the type
                    size = int.from_bytes(f.read(8), "big")
                elif size == 0:  # the box runs to the end of the file
                    size = size_total - pos
                if size < 8:
                    return False
                seen.add(kind)
                pos += size
    except OSError:
        return False
    return b"ftyp" in seen and b"moov" in seen


def remove_quietly(path: Path) -> None:
    with contextlib.suppress(OSError):
        path.unlink()


def release(encoder: list[Generator[None, Any, None]], tmp: Path) -> None:
    """Stop ffmpeg, then remove its file: in that order, or ffmpeg's last write would bring it back."""
    while encoder:
        with contextlib.suppress(Exception):
            encoder.pop().close()
    remove_quietly(tmp)


def check_target(path: object, overwrite: bool) -> Path:
    """The target as a :class:`Path`, checked for everything that can be known before writing."""
    if not isinstance(path, str | os.PathLike):
        raise InvalidInputError(f"video path must be a str or os.PathLike, got {type(path).__name__}")
    target = Path(os.fsdecode(path)).expanduser()
    where = f"video output path '{target}'"
    if target.is_dir():
        raise InvalidInputError(f"{where} is a directory; give a file name ending in .mp4")
    if target.suffix.lower() != ".mp4":
        raise InvalidInputError(
            f"{where} has suffix '{target.suffix}'; expected '.mp4' (H.264 in an MP4 container)"
        )
    folder = target.parent
    if not folder.exists():
        # Below a file, nothing exists either: name the file rather than a missing folder.
        blocker = next((p for p in folder.parents if p.exists()), None)
        if blocker is not None and not blocker.is_dir():
            raise InvalidInputError(f"{where} cannot be written: '{blocker}' is a file, not a folder")
        raise InvalidInputError(
            f"{where} cannot be written: folder '{folder}' does not exist; create it first"
        )
    if not folder.is_dir():
        raise InvalidInputError(f"{where} cannot be written: '{folder}' is a file, not a folder")
    if target.exists() and not overwrite:
        raise InvalidInputError(f"{where} exists; pass overwrite=True to replace it")
    return target


def is_int(x: object) -> bool:
    return isinstance(x, int | np.integer) and not isinstance(x, bool)


def check_options(fps: object, crf: object, preset: object, size: object) -> tuple[int, int] | None:
    """Check the encoder options; return ``size`` as a tuple of ints."""
    lo, hi = FPS_RANGE
    if isinstance(fps, bool) or not isinstance(fps, int | float | np.integer | np.floating):
        raise InvalidInputError(f"fps must be a number in [{lo:g}, {hi:g}], got {fps!r}")
    if not (math.isfinite(fps) and lo <= fps <= hi):
        raise InvalidInputError(f"fps must be in [{lo:g}, {hi:g}] frames per second, got {fps!r}")
    if not is_int(crf) or not CRF_RANGE[0] <= crf <= CRF_RANGE[1]:  # type: ignore[operator]
        raise InvalidInputError(f"crf must be an integer in [{CRF_RANGE[0]}, {CRF_RANGE[1]}], got {crf!r}")
    if preset not in PRESETS:
        raise InvalidInputError(f"unknown preset {preset!r}; expected one of: {format_choices(PRESETS)}")
    if size is None:
        return None
    if not (isinstance(size, tuple | list) and len(size) == 2 and all(is_int(v) and v > 0 for v in size)):
        raise InvalidInputError(f"size must be (width, height) in pixels, two integers > 0, got {size!r}")
    return int(size[0]), int(size[1])


def frame_error(index: int, frame: np.ndarray, expected: str) -> InvalidInputError:
    return InvalidInputError(
        f"video frame {index} has shape {frame.shape} and dtype {frame.dtype}; expected {expected}"
    )
