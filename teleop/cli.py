"""Verbs of the ``him`` command that need the simulator; registered through the ``him.commands``
entry points (see ``pyproject.toml``)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from him._validation import format_choices
from him.cli.argtypes import integer
from teleop.cli_signals import exit_code, how_stopped, sigterm_as_interrupt
from teleop.generate.protocol import FRAME_MODES, PRESETS, get_preset

__all__ = ["register_generate", "register_snapshot"]

_SEED = integer("an integer", 0)
_POSITIVE = integer("an integer", 1)


# -- argument types: refuse bad values while parsing, before any work ------------------------------


def _workers(text: str) -> int:
    what = "a number of worker processes ≥ 1, or -1 for one per core"
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if v < 1 and v != -1:
        raise argparse.ArgumentTypeError(
            f"expected a number of worker processes ≥ 1, or -1 for one per core, got {v}"
        )
    return v


def _hand_length(text: str) -> float:
    from teleop.sim.hand import HAND_LENGTH_RANGE

    lo, hi = HAND_LENGTH_RANGE
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a length in metres ({lo}–{hi}), got {text!r}") from None
    if not math.isfinite(v) or not lo <= v <= hi:
        raise argparse.ArgumentTypeError(f"the hand length must be within {lo}–{hi} m, got {text}")
    return v


def _export_format(text: str) -> str:
    from teleop.generate.export import EXPORT_FORMATS

    if text not in EXPORT_FORMATS:
        raise argparse.ArgumentTypeError(
            f"unknown export format {text!r}; expected one of: {format_choices(EXPORT_FORMATS)}"
        )
    return text


# -- interruptions -----------------------------------------------------------------------------------
def _interrupted(args: argparse.Namespace, exc: KeyboardInterrupt, what: str) -> int:
    how = how_stopped(exc)
    print(f"him {args.command}: {how}; {what}", file=sys.stderr)
    return exit_code(exc)


def _cmd_generate(args: argparse.Namespace) -> int:
    from teleop.generate.dataset import generate_dataset

    if args.export is not None:
        from teleop.generate.export import check_export_dir

        check_export_dir(args.out, overwrite=args.overwrite)  # before hours of generation
    picture = Path(args.out) / "motions.png"
    if args.pictures and Path(args.out).is_dir():
        from teleop.generate.snapshot import check_snapshot_target

        check_snapshot_target(picture, overwrite=args.overwrite)  # before hours of generation
    protocol = get_preset(args.preset)
    changes: dict[str, object] = {}
    if args.subjects is not None:
        changes["n_subjects"] = args.subjects
    if args.reps is not None:
        changes["repetitions"] = args.reps
    if args.frames is not None:
        changes["frames"] = args.frames
    if args.no_rgb:
        changes["store_rgb"] = False
    if changes:
        protocol = protocol.replace(**changes)
    try:
        with sigterm_as_interrupt():
            result = generate_dataset(
                protocol,
                args.out,
                seed=args.seed,
                n_jobs=args.n_jobs,
                scheduler=args.scheduler,
                overwrite=args.overwrite,
                progress=not args.quiet,
                export=args.export,
            )
    except KeyboardInterrupt as exc:
        return _interrupted(args, exc, f"the partial data set was removed and {args.out} left as it was")
    trials = sum(e.n_trials for e in result.files)
    frames = sum(e.n_frames for e in result.files)
    print(
        f"wrote {len(result.files)} recordings ({trials} trials, {frames} Kinect frames, "
        f"{result.size_bytes / 1e6:.1f} MB) to {result.path} in {result.wall_s:.1f} s"
    )
    if args.pictures:
        from teleop.generate.snapshot import write_snapshot

        try:
            with sigterm_as_interrupt():
                png = write_snapshot(picture, seed=args.seed, overwrite=args.overwrite)
        except KeyboardInterrupt as exc:
            return _interrupted(args, exc, "the data set was written, the picture was not")
        print(f"wrote {png}")
    return 0


def register_generate(sub: argparse._SubParsersAction) -> None:
    """Add ``him generate``."""
    p = sub.add_parser(
        "generate",
        help="generate a synthetic data set with the simulated demonstrator",
        description="Run the recording protocol through the human-like hand and mink IK and write "
        "sEMG, Kinect crops, joint angles and ground truth as one HDF5 file per subject plus a "
        "manifest.json. Presets: "
        + "; ".join(
            f"{k}: {v.n_subjects} subjects × {len(v.motions)} motions "
            f"× {v.repetitions} reps, {v.rest_s:g} s rest"
            for k, v in PRESETS.items()
        ),
    )
    p.add_argument("--preset", default="mini", choices=sorted(PRESETS), help="protocol preset (default mini)")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.add_argument("--subjects", type=_POSITIVE, help="number of subjects (overrides the preset)")
    p.add_argument("--reps", type=_POSITIVE, help="repetitions per motion (overrides the preset)")
    p.add_argument(
        "--frames", choices=FRAME_MODES, help="Kinect frames kept: key (2 per trial) or all (30 fps)"
    )
    p.add_argument("--seed", type=_SEED, default=0, help="seed of the data set, ≥ 0 (default 0)")
    p.add_argument(
        "--n-jobs", type=_workers, default=-1, help="local worker processes, ≥ 1 (default -1: all cores)"
    )
    p.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address: run subjects on its workers")
    p.add_argument("--overwrite", action="store_true", help="replace an existing data set or non-empty dir")
    p.add_argument("--no-rgb", action="store_true", help="store depth crops only")
    p.add_argument(
        "--export",
        type=_export_format,
        metavar="FORMAT",
        help="also write frames and ground truth for ML to OUT/export: png (16-bit depth PNGs in mm, "
        "label PNGs, keypoints JSON per sequence) or npz (one stack per sequence)",
    )
    p.add_argument("--pictures", action="store_true", help="also write OUT/motions.png, a picture per motion")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_generate)


def _cmd_snapshot(args: argparse.Namespace) -> int:
    from teleop.generate.snapshot import check_snapshot_target, write_snapshot

    check_snapshot_target(args.out, overwrite=args.overwrite)
    try:
        with sigterm_as_interrupt():
            png = write_snapshot(
                args.out, hand_length=args.hand_length, seed=args.seed, overwrite=args.overwrite
            )
    except KeyboardInterrupt as exc:
        return _interrupted(args, exc, f"{args.out} was not written")
    print(f"wrote {png}")
    return 0


def register_snapshot(sub: argparse._SubParsersAction) -> None:
    """Add ``him snapshot``."""
    p = sub.add_parser(
        "snapshot",
        help="write a picture per motion: Kinect colour, noisy depth and the 200×200 crop",
        description="Perform each of the ten motions on the human-like hand and write one PNG with, "
        "per motion, the Kinect colour frame, the noisy depth frame and the palm-centred crop.",
    )
    p.add_argument("--out", required=True, type=Path, help="PNG file to write (its folder must exist)")
    p.add_argument("--hand-length", type=_hand_length, default=0.19, help="hand length in metres (0.17–0.21)")
    p.add_argument("--seed", type=_SEED, default=0, help="seed of the sensor noise, ≥ 0")
    p.add_argument("--overwrite", action="store_true", help="replace an existing file at --out")
    p.set_defaults(func=_cmd_snapshot)
