"""The ``him stream`` verb: publish a recording as a live LSL stream.

``him stream RECORDING --name NAME [--subject N] [--no-realtime] [--chunk-ms MS] [--loop]
[--duration S] [--no-markers] [--wait S]``

``RECORDING`` is a recording file (``.h5`` of the project's format) or a data-set folder, from which
``--subject`` picks the recording (optional when the folder holds one). The EMG goes out in µV as the
LSL stream ``NAME`` (``type="EMG"``) with a marker stream ``NAME-markers`` (trial starts and stops),
see :func:`him.stream.publish_recording`. Ctrl-C stops cleanly with exit code 130. Needs the ``lsl``
extra (``pip install "him-skill-transfer[lsl]"``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from him.cli.argtypes import integer, number
from him.data.recording import Recording
from him.errors import DataFormatError, InvalidInputError
from him.stream._pylsl import import_pylsl
from him.stream.lsl_outlet import marker_stream_name, publish_recording
from him.stream.replay import CHUNK_S_RANGE
from him.stream.source import Chunk

__all__ = ["cmd_stream", "load_recording", "register"]

_CHUNK_MS = number("a chunk length", *(1000 * v for v in CHUNK_S_RANGE), unit="ms")
_SECONDS = number("a number of seconds", 0, lo_open=True)
_SUBJECT = integer("a subject id", 0)


def _wait(text: str) -> float:
    return 0.0 if text.strip() in ("0", "0.0") else _SECONDS(text)


def _name(text: str) -> str:
    if not text.strip() or text != text.strip():
        raise argparse.ArgumentTypeError(
            f"stream name must be non-empty without surrounding spaces, got {text!r}"
        )
    return text


def load_recording(path: str | Path, subject: int | None = None) -> Recording:
    """The recording at ``path`` (a recording file, or a data-set folder and a subject id), without frames.

    Raises:
        DataFormatError: ``path`` does not exist, or is not a recording file or data set.
        InvalidInputError: no recording of ``subject`` there, or a data set of several recordings and
            no ``subject``.
    """
    from him.data import open_dataset, read_recording  # h5py: when a recording is read

    p = Path(path)
    if not p.exists():
        raise DataFormatError(f"{p} does not exist; expected a recording file (.h5) or a data-set folder")
    if p.is_dir():
        ds = open_dataset(p)
        ids = ds.subject_ids
        if not ids:
            raise DataFormatError(f"data set {p} holds no recordings")
        if subject is None:
            if len(ids) > 1:
                raise InvalidInputError(
                    f"data set {p} holds {len(ids)} recordings (subjects {', '.join(map(str, ids))}); "
                    "choose one with --subject N"
                )
            return ds.read(0, load_frames=False)
        if subject not in ids:
            raise InvalidInputError(
                f"data set {p} has no subject {subject}; its subjects are {', '.join(map(str, ids))}"
            )
        return ds.read(ids.index(subject), load_frames=False)
    rec = read_recording(p, load_frames=False)
    if subject is not None and rec.subject_id != subject:
        raise InvalidInputError(f"{p} is the recording of subject {rec.subject_id}, not of subject {subject}")
    return rec


def cmd_stream(args: argparse.Namespace) -> int:
    """``him stream``: publish a recording as a live LSL EMG stream with trial markers."""
    sent, fs = [0], [1.0]

    def count(chunk: Chunk) -> None:
        sent[0] += chunk.n_samples

    try:
        rec = load_recording(args.recording, args.subject)
        fs[0] = rec.fs
        import_pylsl()  # a missing extra is reported before anything is announced
        markers = "" if args.no_markers else f" and markers {marker_stream_name(args.name)!r}"
        pace = "in real time" if args.realtime else "as fast as possible"
        extent = (", looping" if args.loop else "") + (f", for {args.duration:g} s" if args.duration else "")
        print(
            f"publishing {args.recording} (subject {rec.subject_id}, {rec.n_channels} channels at "
            f"{rec.fs:g} Hz, {rec.duration_s:.1f} s, {rec.n_trials} trials) as LSL stream {args.name!r} "
            f"(type EMG, µV){markers}"
        )
        print(
            f"{pace}, {args.chunk_ms:g} ms chunks{extent}; Ctrl-C stops",
            flush=True,
        )
        result = publish_recording(
            rec,
            args.name,
            realtime=args.realtime,
            chunk_s=args.chunk_ms / 1000,
            markers=not args.no_markers,
            loop=args.loop,
            duration_s=args.duration,
            wait_s=args.wait,
            on_chunk=count,
        )
    except KeyboardInterrupt:
        print(f"stopped after {sent[0]} samples ({sent[0] / fs[0]:.1f} s)")
        return 130
    consumers = "" if result.had_consumers or args.wait == 0 else " (no consumer connected within --wait)"
    print(
        f"published {result.n_samples} samples ({result.duration_s:.1f} s) and {result.n_markers} markers"
        f"{consumers}"
    )
    return 0


STREAM_DESCRIPTION = """\
Publish a recording as a live Lab Streaming Layer (LSL) stream: the EMG in microvolts (type EMG,
the recording's channel count and rate) and, unless --no-markers, a marker stream NAME-markers with
the motion name at each trial start and "rest" at each trial end. Anyone can then try the live path
(him teleop --source lsl:NAME) without hardware. Ctrl-C stops."""

STREAM_EPILOG = """\
examples:
  him stream mini --subject 1 --name him-emg            a data-set folder and one of its subjects
  him stream mini/subject_01.h5 --name him-emg --loop    one recording, over and over
  him stream mini --subject 1 --name him-emg --no-realtime --duration 10"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``stream`` sub-command to ``sub``."""
    p = sub.add_parser(
        "stream",
        help="publish a recording as a live LSL stream",
        description=STREAM_DESCRIPTION,
        epilog=STREAM_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("recording", help="recording file (.h5) or data-set folder")
    p.add_argument("--name", required=True, type=_name, help="LSL stream name (markers: NAME-markers)")
    p.add_argument("--subject", type=_SUBJECT, default=None, help="subject id, to pick from a data set")
    p.add_argument("--no-realtime", dest="realtime", action="store_false", help="publish as fast as possible")
    p.add_argument("--chunk-ms", type=_CHUNK_MS, default=20.0, help="chunk length, 5–50 ms (default 20)")
    p.add_argument("--loop", action="store_true", help="start over at the end, until Ctrl-C or --duration")
    p.add_argument("--duration", type=_SECONDS, default=None, help="stop after this many seconds of signal")
    p.add_argument("--no-markers", action="store_true", help="do not publish the marker stream")
    p.add_argument(
        "--wait", type=_wait, default=0.0, help="wait up to this many s for a consumer before starting"
    )
    p.set_defaults(func=cmd_stream)
