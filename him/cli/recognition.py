"""The recognition verbs of the ``him`` command: ``train``, ``evaluate`` and ``experiment``.

:func:`register` adds the three sub-parsers to the ``him`` parser. Each verb prints its results and
returns an exit code (0 success; errors of the package propagate as :class:`~him.errors.HimError`, which
:func:`him.cli.app.main` prints and turns into exit code 2; Ctrl-C gives exit code 130 and one line).

Every argument is checked before any recording is read or any model trained: numbers by their argparse
types (``--C``, ``--gamma``, ``--window-s``, ``--step-s`` finite and > 0; ``--n-jobs`` -1 or >= 1;
``--seed`` in numpy's [0, 2**32 − 1]; ``--n-orders`` >= 0; ``--folds`` 2–20), the data set argument
by its type (an existing directory), names and the other settings by
:meth:`Recognizer.validate_params` / :class:`ExperimentConfig`, and ``--out`` by
:func:`~him.recognition.model_file.check_output_file` / :func:`~him.evaluation.report.check_report_target`
(an existing directory, not under a file, accepting new files; ``him train`` refuses an existing model
file unless ``--overwrite``).

``him experiment`` without ``--folds`` runs the paper's five folds, or fewer when the data set has
fewer repetitions of a motion (``ExperimentConfig(n_splits=None)``, see
:func:`~him.evaluation.experiment.within_splits`), and says so; with ``--folds K`` a data set with
fewer than K repetitions is refused with the largest K that fits. Its protocols: ``--protocol NAME``,
which may be repeated and may hold a comma list (``--protocol within --protocol loso`` is
``--protocol within,loso``); ``--protocols`` is the same option under its older name. Without either,
the default protocols (within, loso) run. ``--mode window`` decides per window (``--window-s``,
``--step-s``, ``--vote``, see :mod:`him.evaluation.windows`). The console table gives each accuracy
with its 95 % interval (the report's) and the number of decisions.

The help texts are plain text (argparse prints them verbatim): no reStructuredText markup there. The
verbs import the recogniser, the data set reader and the model file when they run, so building the
parser (for ``him --help`` or any other verb) does not load scikit-learn, h5py or skops.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from him.classify.choices import CLASSIFIER_NAMES
from him.cli.experiment import register_experiment
from him.cli.recognition_args import dataset_dir, features_option, gamma, interrupted, positive, train_stride
from him.recognition.choices import MODALITIES, MODES, TRIAL_SOURCES
from him.recognition.window_stride import AUTO_MAX_WINDOWS

if TYPE_CHECKING:
    from him.recognition.features import TrialData

__all__ = ["cmd_evaluate", "cmd_train", "format_confusion", "load_trials", "register"]


def load_trials(dataset: str, source: str = "trials") -> tuple[list[TrialData], np.ndarray, list[str] | None]:
    """All trials of a data set directory, their labels, and the class names its recordings declare."""
    from him.data import open_dataset
    from him.recognition.features import trials_from_recording

    ds = open_dataset(dataset)
    trials: list[TrialData] = []
    labels: list[np.ndarray] = []
    names = None
    for rec in ds.recordings():
        ts = trials_from_recording(rec, source=source)
        trials += ts.trials
        labels.append(ts.labels)
        names = names or rec.attrs.get("class_names")
    return trials, np.concatenate(labels) if labels else np.zeros(0, np.int64), names


def format_confusion(cm: np.ndarray, names: Sequence[str]) -> str:
    """A plain-text confusion matrix: rows true, columns predicted, counts."""
    width = max(5, *(len(n) for n in names)) if names else 5
    head = " " * width + " " + " ".join(f"{i:>4d}" for i in range(len(names)))
    rows = [f"{n:>{width}} " + " ".join(f"{v:>4d}" for v in row) for n, row in zip(names, cm, strict=True)]
    return "\n".join([head, *rows])


def cmd_train(args: argparse.Namespace) -> int:
    """``him train``: fit a Recognizer on every trial of a data set and save it."""
    from him.recognition import window_stride as ws
    from him.recognition.model_file import check_output_file
    from him.recognition.recognizer import Recognizer

    model = Recognizer(
        modality=args.modality,
        classifier=args.classifier,
        mode=args.mode,
        C=args.C,
        gamma=args.gamma,
        window_s=args.window_s,
        step_s=args.step_s,
        emg_features=args.features,
        train_stride=1 if args.train_stride == "auto" else args.train_stride,
    )
    model.validate_params()
    check_output_file(args.out, overwrite=args.overwrite)
    try:
        trials, y, names = load_trials(args.dataset, args.source)
        total = 0
        if args.mode == "window":
            counts = ws.window_counts(trials, args.window_s, args.step_s)
            total = int(counts.sum())
            auto = args.train_stride == "auto"
            stride = ws.auto_train_stride(counts, ws.AUTO_MAX_WINDOWS) if auto else args.train_stride
            if stride > 1:
                how = (
                    f"at most {ws.AUTO_MAX_WINDOWS:,}; --train-stride 1 fits on every window, for longer"
                    if auto
                    else "--train-stride"
                )
                print(
                    f"fitting on every {_ordinal(stride)} window of each trial: "
                    f"{ws.kept_windows(counts, stride):,} of {total:,} windows ({how})",
                    flush=True,
                )
            model.set_params(train_stride=stride)
        model.set_params(class_names=names).fit(trials, y)
        model.save(args.out)
    except KeyboardInterrupt:
        return interrupted("train", f"no model was written; {args.out} left as it was")
    if model.train_stride > 1:  # classifying every window of the data set would take longer than the fit
        accuracy = f"training accuracy not measured ('him evaluate {args.out} {args.dataset}' classifies "
        accuracy += f"all {total:,} windows)"
    else:
        accuracy = f"training accuracy {100 * model.score(trials, y):.2f} %"
    print(
        f"trained {args.modality}/{args.classifier} ({args.mode} mode) on {len(trials)} trials, "
        f"{len(model.classes_)} classes, {model.n_channels_} channels at {model.fs_:g} Hz; {accuracy}"
    )
    print(f"model written to {args.out}")
    return 0


def _ordinal(k: int) -> str:
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def cmd_evaluate(args: argparse.Namespace) -> int:
    """``him evaluate``: accuracy and confusion matrix of a saved model on a data set."""
    from him.recognition.recognizer import Recognizer

    model = Recognizer.load(args.model)
    trials, y, _ = load_trials(args.dataset, args.source)
    if not trials:
        print(f"{args.dataset}: no trials to evaluate")
        return 1
    pred = model.predict(trials)
    labels = np.union1d(model.classes_, np.unique(y))
    cm = np.zeros((labels.size, labels.size), dtype=np.int64)
    np.add.at(cm, (np.searchsorted(labels, y), np.searchsorted(labels, pred)), 1)
    known = dict(zip(model.classes_.tolist(), model.class_names_, strict=True))
    names = [f"{i}:{known.get(c, c)}" for i, c in enumerate(labels.tolist())]
    acc = 100 * np.mean(pred == y)
    print(f"{model.modality}/{model.classifier} on {len(trials)} trials: accuracy {acc:.2f} %")
    print("confusion matrix (rows true, columns predicted):")
    print(format_confusion(cm, names))
    return 0


# Help texts: argparse prints descriptions and epilogs verbatim (RawDescriptionHelpFormatter), so they
# are plain text wrapped at 78 columns.
TRAIN_DESCRIPTION = """\
Fit a recogniser on every trial of a data set and save it as a model file
(skops format) that 'him evaluate' reads. The default is the paper's method:
hybrid sEMG + Kinect features with the ADAG-SVM, one prediction per trial.
--mode window trains on sliding windows instead (--window-s, --step-s), for
classifying a live signal window by window."""

TRAIN_EPILOG = """\
examples:
  him train mini --out hybrid.skops
  him train mini --modality semg --mode window --out window.skops
  him train mini --classifier knn --out knn.skops --overwrite"""

EVALUATE_DESCRIPTION = """\
Print the accuracy and the confusion matrix (rows true motion, columns
predicted) of a model written by 'him train' on every trial of a data set."""

EVALUATE_EPILOG = """\
example:
  him evaluate hybrid.skops mini"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``train``, ``evaluate`` and ``experiment`` sub-commands to ``sub``."""
    raw = {"formatter_class": argparse.RawDescriptionHelpFormatter}
    src = {"choices": TRIAL_SOURCES, "default": "trials", "help": "trial boundaries (default: trials)"}
    data = {"type": dataset_dir, "help": "data set directory (written by 'him generate' or 'him import')"}
    features = features_option()
    p = sub.add_parser(
        "train",
        help="train a recogniser on a data set",
        description=TRAIN_DESCRIPTION,
        epilog=TRAIN_EPILOG,
        **raw,
    )
    p.add_argument("dataset", **data)
    p.add_argument("--modality", default="hybrid", help=f"one of {', '.join(MODALITIES)} (default hybrid)")
    p.add_argument(
        "--classifier", default="adag", help=f"one of {', '.join(CLASSIFIER_NAMES)} (default adag)"
    )
    p.add_argument("--mode", default="trial", help=f"one of {', '.join(MODES)} (default trial)")
    p.add_argument("--C", type=positive, default=1.0, help="SVM penalty C > 0 (default 1)")
    p.add_argument(
        "--gamma",
        type=gamma,
        default="scale",
        help="RBF gamma: a number > 0, 'scale' or 'auto' (default scale)",
    )
    p.add_argument(
        "--window-s", type=positive, default=0.2, help="window length of the window mode, s (default 0.2)"
    )
    p.add_argument(
        "--step-s", type=positive, default=0.05, help="window hop of the window mode, s (default 0.05)"
    )
    p.add_argument(
        "--train-stride",
        type=train_stride,
        default="auto",
        metavar="K",
        help="window mode: fit on every K-th window of each trial; 'auto' (default) the smallest K "
        f"that keeps at most {AUTO_MAX_WINDOWS:,} windows",
    )
    p.add_argument("--features", **features)
    p.add_argument("--source", **src)
    p.add_argument("--out", required=True, help="model file to write (.skops)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing model file at --out")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser(
        "evaluate",
        help="evaluate a saved model on a data set",
        description=EVALUATE_DESCRIPTION,
        epilog=EVALUATE_EPILOG,
        **raw,
    )
    p.add_argument("model", help="model file written by 'him train'")
    p.add_argument("dataset", **data)
    p.add_argument("--source", **src)
    p.set_defaults(func=cmd_evaluate)
    register_experiment(sub, {"raw": raw, "src": src, "data": data, "features": features})
