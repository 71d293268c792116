"""MP4 writing, kept apart from the teleoperation loop (as Gymnasium's ``RecordVideo`` is from its envs).

:class:`VideoWriter` streams RGB frames into an H.264 MP4 through the ffmpeg binary that the
``imageio-ffmpeg`` wheel ships (:func:`imageio_ffmpeg.write_frames`; the ``video`` extra), so nothing
has to be installed system-wide. The file plays in browsers and common players: H.264 (``libx264``),
``yuv420p`` chroma, even frame sizes (an odd width or height is padded by one replicated pixel column
or row) and the index (``moov``) at the front (``-movflags +faststart``).

No partial file is ever left at the target path. Frames go to a hidden temporary file next to the
target (same folder, hence the same file system), which :meth:`VideoWriter.close` finalises and renames
onto the target in one :func:`os.replace`; :meth:`VideoWriter.abort` removes it. Used as a context
manager, the writer finalises on a normal exit *and on* :class:`KeyboardInterrupt` (Ctrl-C keeps the
video so far, and the interrupt still propagates), and aborts on any other exception.

Ctrl-C cannot corrupt the file: ffmpeg runs in its own process group (imageio-ffmpeg starts it so), so
the terminal's SIGINT reaches only Python; and while a frame is being handed to ffmpeg, or the file is
being finalised, a SIGINT received by the main thread is held back and raised right after, so the pipe
never breaks in the middle of a frame.
"""

from __future__ import annotations

import contextlib
import logging
import os
import tempfile
import weakref
from collections.abc import Generator
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import numpy.typing as npt

from him.errors import DataFormatError, InvalidInputError
from teleop.video_support import (
    CRF_RANGE,
    FPS_RANGE,
    PRESETS,
    VIDEO_EXTRA_HINT,
    check_options,
    check_target,
    frame_error,
    has_index,
    import_imageio_ffmpeg,
    is_int,
    release,
    remove_quietly,
    sigint_held,
)

__all__ = [
    "CRF_RANGE",
    "FPS_RANGE",
    "PRESETS",
    "VIDEO_EXTRA_HINT",
    "VideoWriter",
    "import_imageio_ffmpeg",
    "read_video_frames",
]

logger = logging.getLogger(__name__)


class VideoWriter:
    """Stream RGB frames into an H.264 MP4, atomically.

    The path is checked, and the temporary file created next to it, when the writer is made, so an
    unwritable target fails before any frame is rendered. ffmpeg starts with the first frame, whose
    shape fixes the size of every later frame unless ``size`` was given.

    Args:
        path: target file, suffix ``.mp4``. Its folder must exist and be writable.
        fps: frame rate of the video, frames per second, in [1, 240].
        size: ``(width, height)`` in pixels of every frame (the order of OpenCV and ffmpeg, not of numpy
            shapes); ``None`` takes it from the first frame.
        crf: libx264 constant rate factor in [0, 51]: lower is better and larger; 23 is libx264's
            default, 18 is close to visually lossless.
        preset: libx264 speed preset, one of :data:`PRESETS`.
        overwrite: replace an existing file at ``path``; otherwise an existing file is refused.

    Raises:
        InvalidInputError: the path is not an ``.mp4`` file name, is a directory, exists (without
            ``overwrite``), or its folder is missing or cannot be written; or an argument is out of range.
        DependencyNotInstalledError: imageio-ffmpeg or its ffmpeg binary is missing.

    As a context manager it finalises on a normal exit and on :class:`KeyboardInterrupt` (the video so
    far is kept and the interrupt propagates) and aborts, removing the temporary file, on any other
    exception.

    Example:
        >>> with VideoWriter("run.mp4", fps=30) as video:  # doctest: +SKIP
        ...     for frame in frames:  # (H, W, 3) uint8 RGB
        ...         video.write(frame)
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        fps: float = 30.0,
        size: tuple[int, int] | None = None,
        crf: int = 23,
        preset: str = "medium",
        overwrite: bool = False,
    ) -> None:
        size = check_options(fps, crf, preset, size)
        target = check_target(path, overwrite)
        self._iio = import_imageio_ffmpeg()
        try:
            fd, tmp_name = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=".part.mp4", dir=target.parent)
        except OSError as err:
            raise InvalidInputError(
                f"video output path '{target}' cannot be written: cannot create a file in "
                f"'{target.parent}' ({err.strerror or err})"
            ) from None
        os.close(fd)
        self._path = target
        self._tmp = Path(tmp_name)
        self._fps = float(fps)
        self._size = size
        self._size_given = size is not None
        self._crf = int(crf)
        self._preset = preset
        self._overwrite = overwrite
        self._frames = 0
        self._encoder: list[Generator[None, Any, None]] = []  # ffmpeg's writer, once started
        self._closed = False
        # A writer dropped without close() or abort() takes its temporary file with it.
        self._cleanup = weakref.finalize(self, release, self._encoder, self._tmp)

    @property
    def _gen(self) -> Generator[None, Any, None] | None:
        return self._encoder[0] if self._encoder else None

    @_gen.setter
    def _gen(self, gen: Generator[None, Any, None] | None) -> None:
        self._encoder[:] = [] if gen is None else [gen]

    # -- reports -------------------------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """The target file (it exists only after a successful :meth:`close`)."""
        return self._path

    @property
    def frames_written(self) -> int:
        """Frames handed to the encoder so far."""
        return self._frames

    @property
    def fps(self) -> float:
        """Frame rate, frames per second."""
        return self._fps

    @property
    def size(self) -> tuple[int, int] | None:
        """``(width, height)`` of the frames written, before padding to even; ``None`` before the first."""
        return self._size

    @property
    def duration(self) -> float:
        """Length of the video written so far, seconds."""
        return self._frames / self._fps

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` or :meth:`abort` has run."""
        return self._closed

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"VideoWriter('{self._path}', fps={self._fps:g}, frames_written={self._frames}, {state})"

    # -- writing -------------------------------------------------------------------------------------

    def _start(self, width: int, height: int) -> None:
        out_w, out_h = width + width % 2, height + height % 2
        gen = self._iio.write_frames(
            str(self._tmp),
            (out_w, out_h),
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            fps=self._fps,
            codec="libx264",
            quality=None,  # the rate control is the CRF below
            macro_block_size=2,  # sizes are made even here; no rescaling to multiples of 16
            ffmpeg_log_level="error",
            output_params=["-crf", str(self._crf), "-preset", self._preset, "-movflags", "+faststart"],
        )
        gen.send(None)  # starts ffmpeg
        self._gen = gen

    def write(self, frame: npt.ArrayLike) -> None:
        """Append one frame.

        Args:
            frame: (H, W, 3) uint8 RGB. Every frame has the shape of the first (or of ``size``).

        Raises:
            InvalidInputError: wrong shape or dtype (the message gives both shapes), or the writer is closed.
            OSError: ffmpeg stopped (e.g. the disk is full); the temporary file is removed.
        """
        if self._closed:
            raise InvalidInputError(f"write() on a closed VideoWriter for '{self._path}'")
        arr = np.asarray(frame)
        if self._size is None:
            expected = "(H, W, 3) uint8 RGB"
        else:
            expected = f"({self._size[1]}, {self._size[0]}, 3) uint8 RGB"
            expected += " (the size given)" if self._size_given else " like the first frame"
        if arr.dtype != np.uint8:
            hint = "; scale to 0-255 and convert with .astype(np.uint8)" if arr.dtype.kind == "f" else ""
            raise frame_error(self._frames, arr, expected + hint)
        if arr.ndim != 3 or arr.shape[2] != 3 or arr.shape[0] == 0 or arr.shape[1] == 0:
            raise frame_error(self._frames, arr, expected)
        height, width = arr.shape[:2]
        if self._size is not None and (width, height) != self._size:
            raise frame_error(self._frames, arr, expected)
        if height % 2 or width % 2:
            arr = np.pad(arr, ((0, height % 2), (0, width % 2), (0, 0)), mode="edge")
        data = np.ascontiguousarray(arr)
        if self._gen is None:
            self._size = (width, height)
            with sigint_held():
                self._start(width, height)
        try:
            with sigint_held():
                self._gen.send(data)  # type: ignore[union-attr]
                self._frames += 1  # counted before a held-back Ctrl-C is delivered
        except OSError as err:
            self.abort()
            raise OSError(
                f"ffmpeg stopped while writing frame {self._frames} of '{self._path}': {err}"
            ) from err

    def close(self) -> None:
        """Finalise the video and rename it onto :attr:`path`; a second call does nothing.

        With no frame written there is no video: the temporary file is removed, the target is not
        created, and a warning is logged.

        Raises:
            OSError: ffmpeg did not produce a complete MP4 (the temporary file is removed), or a file
                appeared at the target while writing without ``overwrite`` (the video is kept at the
                temporary name given in the message).
        """
        if self._closed:
            return
        self._closed = True
        with sigint_held():  # a Ctrl-C now is delivered once the file is in place
            self._finalise()

    def _finalise(self) -> None:
        if self._gen is not None:
            try:
                self._gen.close()  # closes ffmpeg's input and waits until the file is complete
            except BaseException:
                self._discard()
                raise
            finally:
                self._gen = None
        if self._frames == 0:
            logger.warning("no frame was written; no video created at '%s'", self._path)
            self._discard()
            return
        if not has_index(self._tmp):
            self._discard()
            raise OSError(f"ffmpeg did not finalise '{self._path}' (no MP4 index); nothing was written")
        if not self._overwrite and self._path.exists():
            self._cleanup.detach()
            raise OSError(
                f"'{self._path}' appeared while the video was being written and overwrite is off; "
                f"the video is kept at '{self._tmp}'"
            )
        try:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self._tmp, 0o666 & ~umask)  # mkstemp's file is private; the video is not
            os.replace(self._tmp, self._path)
        except OSError:
            self._discard()
            raise
        self._cleanup.detach()

    def abort(self) -> None:
        """Stop ffmpeg and remove the temporary file; the target is left untouched. Safe to call twice."""
        self._closed = True
        gen, self._gen = self._gen, None
        if gen is not None:
            with contextlib.suppress(Exception):
                gen.close()
        self._discard()

    def _discard(self) -> None:
        remove_quietly(self._tmp)
        self._cleanup.detach()

    # -- context manager -----------------------------------------------------------------------------

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Finalise on a normal exit or :class:`KeyboardInterrupt` (which propagates); abort otherwise."""
        if exc_type is None or issubclass(exc_type, KeyboardInterrupt):
            self.close()
        else:
            self.abort()


def read_video_frames(path: str | os.PathLike[str], n: int | None = None) -> np.ndarray:
    """Decode the first ``n`` frames of a video (all when ``None``).

    Args:
        path: a video file ffmpeg can read.
        n: most frames to read, ≥ 0; ``None`` reads all.

    Returns:
        (m, H, W, 3) uint8 RGB, ``m = min(n, frames in the file)``; H and W as stored, i.e. even for a
        :class:`VideoWriter` video whose frames had an odd size.

    Raises:
        InvalidInputError: ``n`` is negative or not an integer.
        DataFormatError: the file is missing or not a readable video.
    """
    if n is not None and (not is_int(n) or n < 0):
        raise InvalidInputError(f"n must be an integer ≥ 0 or None, got {n!r}")
    source = Path(os.fsdecode(path))
    if not source.is_file():
        raise DataFormatError(f"video '{source}' does not exist or is not a file")
    gen = import_imageio_ffmpeg().read_frames(str(source))
    try:
        try:
            meta = next(gen)
        except (OSError, StopIteration) as err:
            raise DataFormatError(f"'{source}' is not a readable video: {err}") from None
        width, height = meta["size"]
        frames = []
        for raw in gen:
            if n is not None and len(frames) >= n:
                break
            frames.append(np.frombuffer(raw, np.uint8).reshape(height, width, 3))
    finally:
        gen.close()
    if not frames:
        return np.zeros((0, height, width, 3), np.uint8)
    return np.stack(frames)
