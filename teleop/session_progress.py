"""What a teleoperation run shows of its progress while it runs: the progress bar and the status line.

:func:`progress_bar` is the tqdm bar over stream seconds of :meth:`teleop.session.TeleopSession.run`,
:func:`expected_stream_s` its length; :func:`status_line` is the status at the right of the video's
header (:func:`teleop.overlay.compose_frame`).
"""

from __future__ import annotations

from tqdm.auto import tqdm

from him.stream.replay import ReplaySource
from him.stream.source import Source

__all__ = ["expected_stream_s", "progress_bar", "status_line"]


def expected_stream_s(source: Source, duration_s: float | None) -> float | None:
    """Stream seconds a run will cover: ``duration_s``, else a non-looping replay's span, else None."""
    if duration_s is not None:
        return duration_s
    if isinstance(source, ReplaySource) and not source.loop:
        return source.span / source.fs
    return None


def progress_bar(total_s: float | None, enabled: bool) -> tqdm:
    """A tqdm bar over ``total_s`` stream seconds (None: unknown), hidden unless ``enabled``."""
    return tqdm(
        total=total_s,
        unit="s",
        desc="teleop",
        disable=not enabled,
        mininterval=0.5,
        bar_format="{l_bar}{bar}| {n:.1f}/{total_fmt} s stream [{elapsed}<{remaining}{postfix}]",
    )


def status_line(hand: str, control_hz: float, stalled: bool, dropped_chunks: int) -> str:
    """The hand's name, the control rate, ``STREAM STALLED`` while stalled, and the dropped chunks if any."""
    parts = [hand, f"{control_hz:g} Hz"]
    if stalled:
        parts.append("STREAM STALLED")
    if dropped_chunks:
        parts.append(f"dropped {dropped_chunks}")
    return " | ".join(parts)
