"""The ``him import`` verb: researchers' recordings as a data set of the recording format.

:func:`register` adds the sub-parser. The verb prints one line per imported session and the data
set's directory; errors of the package propagate to :func:`him.cli.app.main` (one line, exit code
2); Ctrl-C leaves no partial output and gives exit code 130 and one line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from him.cli.argtypes import INTERRUPTED, integer, number
from him.data.importers.choices import FORMAT_HELP, IMPORT_FORMATS
from him.data.importers.core import EMG_UNITS, LABEL_TRACKS
from him.data.recording import Recording

__all__ = ["cmd_import", "register"]

_RATE = number("a sampling rate", 0, unit="Hz", lo_open=True)
_SUBJECT = integer("a subject id", 0)
_SESSION = integer("a session number", 1)


def _names(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


def _summary(rec: Recording, path: Path) -> str:
    a = rec.attrs
    motions = len({int(m) for m in rec.trials["motion"]})
    unit = "µV" if a.get("emg_unit") == "uV" else "counts (unit unknown)"
    return (
        f"subject {rec.subject_id} session {a.get('session', 1)}: {rec.n_channels} ch at {rec.fs:g} Hz, "
        f"{rec.duration_s:.1f} s, {rec.n_trials} trials of {motions} classes "
        f"({a.get('label_track')} labels), "
        f"{unit} <- {a.get('provenance', {}).get('source_file', '?')} -> {path.name}"
    )


def cmd_import(args: argparse.Namespace) -> int:
    """``him import``: convert a file or folder of recordings into a data set."""
    from him.data.importers.to_dataset import import_to_dataset  # the readers and h5py: when it runs

    options = {
        "fs": args.fs,
        "unit": args.unit,
        "classes": args.classes,
        "pattern": args.pattern,
        "time_column": args.time_column,
        "emg_stream": args.emg_stream,
        "marker_stream": args.marker_stream,
        "subject": args.subject,
        "session": args.session,
        "label_track": args.label_track,
    }
    try:
        ds = import_to_dataset(
            args.src,
            args.out,
            fmt=args.format,
            overwrite=args.overwrite,
            on_recording=lambda rec, path: print(_summary(rec, path), flush=True),
            **{k: v for k, v in options.items() if v is not None},
        )
    except KeyboardInterrupt:
        print(f"him import: interrupted; nothing was written, {args.out} left as it was", file=sys.stderr)
        return INTERRUPTED
    except ImportError as exc:  # the format's optional reader is missing; the message names the extra
        print(f"him import: error: {exc}", file=sys.stderr)
        return 2
    print(f"{len(ds)} recording(s) written to {ds.root} (manifest {ds.root / 'manifest.json'})")
    return 0


DESCRIPTION = """\
Convert recordings of an EMG lab into a data set of this package's recording
format: one HDF5 file per subject session and a manifest, each file keeping
its provenance (source file, SHA-256, importer and options). SRC is a file
or a folder (searched without following symbolic links); its format is
recognised from the files' content unless --format names it.

Samples are stored as int16 counts with one scale (µV per count) chosen so
that nothing clips and no precision that matters is lost (lossless for
16-bit sources). A file that states no unit is stored as counts of unknown
unit when its values are integers; otherwise pass --unit. Labels from a cue
schedule (markers, annotations, stimuli) are marked as cue labels.

formats:
""" + "\n".join(f"  {k:<8} {v}" for k, v in FORMAT_HELP.items())

EPILOG = """\
examples:
  him import session.xdf --out ds --classes rest,fist,pinch
  him import recordings/ --out ds --format edf --subject 3
  him import S1_A1_E1.mat --out ds --fs 2000 --unit V
  him import trials/ --out ds --pattern "S{subject}_G{gesture}_R{repetition}.csv" --fs 1000
  him import ../shared/data/real/myo_readings_wrist --out myo
then: him train ds --modality semg --out model.skops"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``import`` sub-command to ``sub``."""
    p = sub.add_parser(
        "import",
        help="convert XDF, EDF/BDF, NinaPro .mat, CSV or NPZ recordings into a data set",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("src", help="a recording file or a folder of them")
    p.add_argument("--out", required=True, help="data set directory to create (absent or empty)")
    p.add_argument(
        "--format", choices=IMPORT_FORMATS, default=None, help="the source format (default: recognised)"
    )
    p.add_argument(
        "--pattern", help="csv: file names, fields {subject} {session} {gesture} {repetition}, * wildcards"
    )
    p.add_argument("--fs", type=_RATE, help="EMG sampling rate, Hz (overrides the file's)")
    p.add_argument("--unit", choices=EMG_UNITS, help="EMG unit (overrides the file's; counts = unknown)")
    p.add_argument(
        "--classes", type=_names, help="class names in motion-id order, comma-separated (rest allowed)"
    )
    p.add_argument("--time-column", help="csv: a time column to drop (header name or 0-based index)")
    p.add_argument("--emg-stream", help="xdf: name of the EMG stream")
    p.add_argument("--marker-stream", help="xdf: name of the marker stream")
    p.add_argument("--subject", type=_SUBJECT, help="subject id (overrides the file's)")
    p.add_argument("--session", type=_SESSION, help="session number >= 1 (overrides the file's)")
    p.add_argument(
        "--label-track", choices=LABEL_TRACKS, help="what the labels follow (default: the format's)"
    )
    p.add_argument("--overwrite", action="store_true", help="replace a data set of ours in --out")
    p.set_defaults(func=cmd_import)
