"""The ``him teleop`` and ``him demo`` verbs; registered through the ``him.commands`` entry points.

``him teleop --model MODEL --source file:REC[#SUBJECT]|lsl:NAME|synthetic[:SUBJECT] --hand
human|robot|PATH.toml [--duration S] [--video out.mp4] [--summary out.json] [--viewer]
[--no-realtime] [--overwrite]``

Everything is checked before the loop starts, in this order: the model file loads and is a window-mode
recogniser of the motions; the video and summary paths can be written; the source opens and has the
model's sampling rate and channel count (the message names both); the hand resolves and its
description matches its MJCF (the message lists what the MJCF has). Ctrl-C (or SIGTERM) stops the
loop cleanly: the video so far is finalised, the summary written, and the exit code is 130 (143 for
SIGTERM), without a traceback.

``him demo [--out him-demo] [--overwrite] [--hand robot] [--quick]`` runs :func:`teleop.demo.run_demo`.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from him.cli.argtypes import number
from him.errors import InvalidInputError
from him.stream.source import Source
from teleop.choices import SWITCH_MODES
from teleop.cli_signals import exit_code, how_stopped, sigterm_as_interrupt

if TYPE_CHECKING:  # the recogniser loads scikit-learn: imported where a verb uses it
    from him.recognition.recognizer import Recognizer

__all__ = ["open_source", "parse_source", "register_demo", "register_teleop"]

_SECONDS = number("a number of seconds", 0, lo_open=True)
_SETTLE = number("a number of seconds", 0, 5)

SOURCE_KINDS = ("file", "lsl", "synthetic")


# -- sources ---------------------------------------------------------------------------------------
def parse_source(text: str) -> tuple[str, str | None, int | None]:
    """``file:REC[#SUBJECT]``, ``lsl:NAME`` or ``synthetic[:SUBJECT]`` → ``(kind, target, subject)``.

    Raises:
        InvalidInputError: another form (the message lists the three).
    """
    usage = (
        "expected file:RECORDING[#SUBJECT] (a recording .h5 or a data-set folder), lsl:NAME (a live "
        "LSL stream) or synthetic[:SUBJECT] (the simulated subject)"
    )
    if not isinstance(text, str) or not text:
        raise InvalidInputError(f"--source is empty; {usage}")
    kind, _, rest = text.partition(":")
    if kind not in SOURCE_KINDS:
        raise InvalidInputError(f"--source {text!r}: unknown kind {kind!r}; {usage}")
    subject = None
    if kind == "file":
        target, hash_, sub = rest.rpartition("#") if "#" in rest else (rest, "", "")
        if not target:
            raise InvalidInputError(f"--source {text!r} names no recording; {usage}")
        if hash_:
            subject = _subject(sub, text)
        return kind, target, subject
    if kind == "lsl":
        if not rest.strip():
            raise InvalidInputError(f"--source {text!r} names no stream; {usage}")
        return kind, rest, None
    if rest:
        subject = _subject(rest, text)
    return kind, None, subject


def _subject(text: str, spec: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise InvalidInputError(f"--source {spec!r}: the subject must be an integer id ≥ 0, got {text!r}")
    return n


def open_source(spec: str, *, realtime: bool = True, chunk_s: float = 0.02, seed: int = 0) -> Source:
    """Open the source of a ``--source`` value (see :func:`parse_source`).

    ``file:`` replays the recording (real time unless ``realtime`` is False); ``lsl:NAME`` reads the
    LSL stream ``NAME``, with the true labels of its marker stream ``NAME-markers`` when one is visible;
    ``synthetic`` is the simulated subject performing random rounds of the ten motions.

    Raises:
        InvalidInputError: a bad ``spec``, no such subject or LSL stream.
        DataFormatError: a missing or bad recording file or data set.
    """
    kind, target, subject = parse_source(spec)
    if kind == "file":
        from him.cli.stream import load_recording
        from him.stream.replay import ReplaySource

        return ReplaySource(load_recording(target, subject), chunk_s=chunk_s, realtime=realtime)
    if kind == "lsl":
        from him.stream import LSL_EXTRA_HINT, DependencyNotInstalledError, LSLSource, marker_stream_name

        try:
            import pylsl
        except ImportError as exc:
            raise DependencyNotInstalledError(
                f"--source lsl: needs pylsl, which is not installed ({exc}); install it with: "
                f"{LSL_EXTRA_HINT}"
            ) from exc
        markers = marker_stream_name(target)
        found = pylsl.resolve_byprop("name", markers, 1, 1.0)
        return LSLSource(target, marker_name=markers if found else None)
    from teleop.generate.live import SimulatedSubject

    return SimulatedSubject(subject=subject or 0, chunk_s=chunk_s, realtime=realtime, seed=seed)


# -- checks ----------------------------------------------------------------------------------------
def load_window_model(path: str | os.PathLike[str]) -> Recognizer:
    """The recogniser of a model file, checked to be usable online (a window-mode model).

    Raises:
        DataFormatError, ModelCompatibilityError: a missing or bad model file.
        InvalidInputError: a trial-mode model (the message says how to fit one).
    """
    from him.errors import DataFormatError
    from him.recognition.recognizer import Recognizer

    p = Path(path)
    if not p.is_file():
        raise DataFormatError(f"--model {p}: no such model file (write one with him train ... --mode window)")
    model = Recognizer.load(p)
    if model.mode != "window":
        raise InvalidInputError(
            f"--model {p} was fitted with mode={model.mode!r}; teleoperation classifies sliding windows "
            "as they arrive and needs a model fitted with --mode window (him train DATASET --mode window "
            "--modality semg --out MODEL)"
        )
    return model


def check_output(path: Path, what: str, suffix: str, overwrite: bool) -> None:
    """Refuse, before any work, an output file that cannot be written (or exists, without overwrite)."""
    where = f"{what} {path}"
    if path.suffix.lower() != suffix:
        raise InvalidInputError(f"{where}: expected a file name ending in {suffix}")
    if path.is_dir():
        raise InvalidInputError(f"{where} is a directory; expected a file name ending in {suffix}")
    folder = path.parent
    if folder.exists() and not folder.is_dir():
        raise InvalidInputError(f"{where} cannot be written: {folder} is a file, not a folder")
    if not folder.is_dir():
        raise InvalidInputError(f"{where} cannot be written: folder {folder} does not exist; create it first")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InvalidInputError(f"{where} cannot be written: no write permission in {folder}")
    if path.exists() and not overwrite:
        raise InvalidInputError(f"{where} exists; pass --overwrite to replace it")


# -- him teleop ------------------------------------------------------------------------------------
def _report(summary: Any) -> str:
    s, m = summary.stream, summary.metrics.get("overall", {})
    text = (
        f"{s['simulated_s']:.1f} s of stream in {s['wall_s']:.1f} s "
        f"(x{(s['x_realtime'] or 0):.1f} real time), {len(summary.decisions)} decisions, "
        f"{s['dropped_chunks']} dropped chunks"
    )
    if m.get("trials"):
        acc = m["decision_accuracy"]
        delay = m["decision_delay_s"]["median"]
        fid = m["fidelity"]["median"]
        ok = m["transfer_success"]
        text += (
            f"; {m['trials']} true trials: decision accuracy {100 * acc:.0f} %"
            + ("" if delay is None else f", delay median {delay:.2f} s")
            + ("" if fid is None else f", fidelity error median {100 * fid:.1f} % of the hand length")
            + ("" if ok is None else f", transfer success {100 * ok:.0f} %")
        )
    return text


def _cmd_teleop(args: argparse.Namespace) -> int:
    from teleop.session import TeleopSession, has_display
    from teleop.sim.ik import load_compiled_ik
    from teleop.video import VideoWriter

    model = load_window_model(args.model)
    video_path = None if args.video is None else Path(args.video)
    summary_path = None if args.summary is None else Path(args.summary)
    if video_path is not None:
        check_output(video_path, "--video", ".mp4", args.overwrite)
    if summary_path is not None:
        check_output(summary_path, "--summary", ".json", args.overwrite)
    if args.viewer and not has_display():
        raise InvalidInputError(
            "--viewer needs a display, and none is available (neither DISPLAY nor WAYLAND_DISPLAY is set); "
            "write a video with --video out.mp4 instead"
        )
    summary = None
    exc_seen: BaseException | None = None
    load_compiled_ik()  # before the stream's clock starts, not in its first tick
    try:
        with sigterm_as_interrupt():
            with contextlib.ExitStack() as stack:
                source = stack.enter_context(open_source(args.source, realtime=args.realtime))
                video = None
                if video_path is not None:
                    video = stack.enter_context(VideoWriter(video_path, fps=30, overwrite=args.overwrite))
                session = TeleopSession(
                    model,
                    source,
                    args.hand,
                    video=video,
                    duration_s=args.duration,
                    viewer=args.viewer,
                    switch=args.switch,
                    settle_s=args.settle_s,
                    settings={"command": "him teleop", "source_spec": args.source, "model_file": args.model},
                )
                print(
                    f"him teleop: {Path(args.model).name} ({model.modality}/{model.classifier}) on "
                    f"{args.source} → hand {session.hand.description.name}"
                    + (f", video {video_path}" if video_path else ""),
                    file=sys.stderr,
                )
                summary = session.run(progress=not args.quiet)
            # Here the video is finalised (the writer's context closed, also after Ctrl-C in the loop).
            if summary.status == "interrupted":
                exc_seen = session.interrupted_by or KeyboardInterrupt()
            if summary_path is not None:
                summary.write(summary_path)
    except KeyboardInterrupt as exc:
        if summary is None:
            print(
                f"him teleop: {how_stopped(exc)} before the loop started; nothing was written",
                file=sys.stderr,
            )
            return exit_code(exc)
        exc_seen = exc
        if summary_path is not None and not summary_path.exists():
            summary.write(summary_path)
    print(_report(summary))
    outputs = [str(p) for p in (video_path, summary_path) if p is not None and p.exists()]
    if outputs:
        print("wrote " + ", ".join(outputs))
    if summary.status == "error":
        print(f"him teleop: error: {summary.error}", file=sys.stderr)
        return 2
    if exc_seen is not None:
        print(
            f"him teleop: {how_stopped(exc_seen)}; the video so far and the summary were written",
            file=sys.stderr,
        )
        return exit_code(exc_seen)
    return 0


def register_teleop(sub: argparse._SubParsersAction) -> None:
    """Add ``him teleop``."""
    p = sub.add_parser(
        "teleop",
        help="drive a simulated hand with an EMG stream recognised online",
        description="Recognise an EMG stream online with a window-mode model and execute the recognised "
        "motions on a simulated hand (physics 500 Hz, IK 100 Hz); optionally write a side-by-side video "
        "and a JSON summary of every decision and the transfer metrics. Sources: file:RECORDING[#SUBJECT] "
        "(a recording or a data-set folder, replayed), lsl:NAME (a live LSL stream, with the markers of "
        "NAME-markers as true labels when present), synthetic[:SUBJECT] (the simulated subject).",
    )
    p.add_argument("--model", required=True, help="window-mode model file (him train ... --mode window)")
    p.add_argument("--source", required=True, help="file:REC[#SUBJECT], lsl:NAME or synthetic[:SUBJECT]")
    p.add_argument(
        "--hand", default="robot", help="human, robot, or the path of a hand .toml (default robot)"
    )
    p.add_argument("--duration", type=_SECONDS, default=None, help="stop after this many seconds of stream")
    p.add_argument("--video", default=None, help="MP4 file to write (demonstrator | hand, labels, EMG)")
    p.add_argument("--summary", default=None, help="JSON file to write: every decision, metrics, timings")
    p.add_argument("--viewer", action="store_true", help="open MuJoCo's viewer (needs a display)")
    p.add_argument(
        "--switch",
        default="commit",
        choices=SWITCH_MODES,
        help="which motion decision of a segment the hand executes: the first (commit, default), the "
        "one in effect --settle-s after it (settle), or every one (follow)",
    )
    p.add_argument("--settle-s", type=_SETTLE, default=0.3, help="the wait of --switch settle, 0–5 s (0.3)")
    p.add_argument(
        "--no-realtime",
        dest="realtime",
        action="store_false",
        help="replay as fast as possible (file, synthetic)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace existing --video / --summary files")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_teleop)


# -- him demo --------------------------------------------------------------------------------------
def _cmd_demo(args: argparse.Namespace) -> int:
    from teleop.demo import check_demo_target, run_demo

    check_demo_target(Path(args.out), overwrite=args.overwrite)
    try:
        with sigterm_as_interrupt():
            result = run_demo(
                args.out,
                overwrite=args.overwrite,
                hand=args.hand,
                quick=args.quick,
                progress=not args.quiet,
                log=print,
            )
    except KeyboardInterrupt as exc:
        print(f"him demo: {how_stopped(exc)}; {args.out} was left as it was", file=sys.stderr)
        return exit_code(exc)
    print(result.describe())
    return 0


def register_demo(sub: argparse._SubParsersAction) -> None:
    """Add ``him demo``."""
    p = sub.add_parser(
        "demo",
        help="the whole loop in about two minutes: data, model, report, and a robot hand driven by EMG",
        description="Generate a small synthetic data set, run the experiment report on it, train the ADAG "
        "window-mode sEMG recogniser, and replay a held-out subject's recording into the simulated robot "
        "hand; writes the video, the report, the model and a JSON summary into --out.",
    )
    p.add_argument("--out", default="him-demo", help="output folder (default ./him-demo)")
    p.add_argument("--overwrite", action="store_true", help="replace what a previous demo wrote in --out")
    p.add_argument(
        "--hand", default="robot", help="human, robot, or the path of a hand .toml (default robot)"
    )
    p.add_argument(
        "--quick", action="store_true", help="a smaller run (fewer subjects and motions) for tests"
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_demo)
