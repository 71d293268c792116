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

The help texts are plain text (argparse prints them verbatim): no reStructuredText markup there.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from him.classify.baselines import CLASSIFIER_NAMES
from him.data import open_dataset
from him.emg.feature_sets import FEATURE_SETS
from him.emg.features import DEFAULT_FEATURES
from him.errors import InvalidInputError
from him.evaluation.adaptation import ADAPT_MODES, calibration_reps
from him.evaluation.experiment import ExperimentConfig, run_experiment
from him.evaluation.report import check_report_target, paper_accuracy, write_report
from him.evaluation.results import DEFAULT_PROTOCOLS, PAPER_SPLITS, PROTOCOLS, SESSION_PAIRS, ExperimentResult
from him.recognition.emg_columns import check_emg_features
from him.recognition.features import MODALITIES, TRIAL_SOURCES, TrialData, trials_from_recording
from him.recognition.model_file import check_output_file
from him.recognition.recognizer import MODES, Recognizer

__all__ = ["cmd_evaluate", "cmd_experiment", "cmd_train", "format_confusion", "load_trials", "register"]

_MAX_SEED = 2**32 - 1  # the largest seed numpy's RandomState (and so scikit-learn) accepts
FOLDS_RANGE = (2, 20)
"""Fold counts ``--folds`` accepts."""
INTERRUPTED = 130
"""Exit code after Ctrl-C (128 + SIGINT), as a shell reports it."""


def _number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def _positive(text: str) -> float:
    v = _number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def _gamma(text: str) -> float | str:
    if text in ("scale", "auto"):
        return text
    try:
        return _positive(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, 'scale' or 'auto', got {text!r}") from None


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def _count(text: str) -> int:
    v = _integer(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return v


def _n_jobs(text: str) -> int:
    v = _integer(text)
    if v != -1 and v < 1:
        raise argparse.ArgumentTypeError(f"expected -1 (one per core) or an integer >= 1, got {text!r}")
    return v


def _seed(text: str) -> int:
    v = _integer(text)
    if not 0 <= v <= _MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected an integer in [0, {_MAX_SEED}], got {text!r}")
    return v


def _vote(text: str) -> int:
    v = _integer(text)
    if v < 1:
        raise argparse.ArgumentTypeError(
            f"expected an integer >= 1 (windows voted over; 1: no vote), got {text!r}"
        )
    return v


def _stride(text: str) -> int:
    v = _integer(text)
    if v < 1:
        raise argparse.ArgumentTypeError(
            f"expected an integer >= 1 (every K-th window of a trial; 1: every window), got {text!r}"
        )
    return v


def _folds(text: str) -> int:
    lo, hi = FOLDS_RANGE
    v = _integer(text)
    if not lo <= v <= hi:
        raise argparse.ArgumentTypeError(f"expected an integer from {lo} to {hi}, got {text!r}")
    return v


def _dataset_dir(text: str) -> str:
    p = Path(text)
    if not p.exists():
        raise argparse.ArgumentTypeError(f"no such directory: {text!r}")
    if not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file, not a data set directory")
    return text


def _names(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


def _features(text: str) -> str:
    try:
        return check_emg_features(text.strip())
    except InvalidInputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def load_trials(dataset: str, source: str = "trials") -> tuple[list[TrialData], np.ndarray, list[str] | None]:
    """All trials of a data set directory, their labels, and the class names its recordings declare."""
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


def _interrupted(command: str, what: str) -> int:
    print(f"him {command}: interrupted; {what}", file=sys.stderr)
    return INTERRUPTED


def cmd_train(args: argparse.Namespace) -> int:
    """``him train``: fit a Recognizer on every trial of a data set and save it."""
    model = Recognizer(
        modality=args.modality,
        classifier=args.classifier,
        mode=args.mode,
        C=args.C,
        gamma=args.gamma,
        window_s=args.window_s,
        step_s=args.step_s,
        emg_features=args.features,
    )
    model.validate_params()
    check_output_file(args.out, overwrite=args.overwrite)
    try:
        trials, y, names = load_trials(args.dataset, args.source)
        model.set_params(class_names=names).fit(trials, y)
        model.save(args.out)
    except KeyboardInterrupt:
        return _interrupted("train", f"no model was written; {args.out} left as it was")
    print(
        f"trained {args.modality}/{args.classifier} ({args.mode} mode) on {len(trials)} trials, "
        f"{len(model.classes_)} classes, {model.n_channels_} channels at {model.fs_:g} Hz; "
        f"training accuracy {100 * model.score(trials, y):.2f} %"
    )
    print(f"model written to {args.out}")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    """``him evaluate``: accuracy and confusion matrix of a saved model on a data set."""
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


def _experiment_header(result: ExperimentResult) -> list[str]:
    """What the console table rests on: protocols, decisions, classes, the interval."""
    c = result.config
    if c.mode == "window":
        vote = "no vote" if c.vote == 1 else f"causal majority vote over the last {c.vote} windows"
        mode = f"window mode ({c.window_s:g} s windows every {c.step_s:g} s, {vote})"
    else:
        mode = "trial mode (one decision per trial)"
    pairs = f", cross-session pairs: {c.session_pairs}" if "cross-session" in c.protocols else ""
    k = calibration_reps(c.adapt, c.calibration_reps)
    if c.adapt != "none" or k:
        pairs += f", adaptation: {c.adapt}"
        pairs += f" ({k} calibration repetition(s) per motion, not tested)" if k else " (every test window)"
    names = ", ".join(result.label_names)
    return [
        f"protocols: {', '.join(c.protocols)}{pairs}; {mode}",
        f"classes ({result.labels.size}): {names}",
        "accuracy [95 % CI] (n decisions): Wilson's interval, or where a trial has several decisions the "
        "bootstrap over trials",
    ]


def _cell(result: ExperimentResult, p: str, m: str, c: str) -> str:
    if not result.decisions(p, m, c).trial.size:
        return "—"
    ci = result.interval(p, m, c)
    n = str(ci.n_decisions) if ci.n_decisions == ci.n_trials else f"{ci.n_decisions}/{ci.n_trials}t"
    return f"{100 * ci.accuracy:6.2f}% [{100 * ci.shown.low:5.1f}-{100 * ci.shown.high:5.1f}] ({n})"


def cmd_experiment(args: argparse.Namespace) -> int:
    """``him experiment``: the paper's protocols, report and figures."""
    protocols = tuple(p for names in args.protocols for p in names) if args.protocols else DEFAULT_PROTOCOLS
    cfg = ExperimentConfig(
        protocols=protocols,
        modalities=args.modalities,
        classifiers=args.classifiers,
        n_splits=args.folds,
        session_pairs=args.session_pairs,
        adapt=args.adapt,
        calibration_reps=args.calibration_reps,
        mode=args.mode,
        window_s=args.window_s,
        step_s=args.step_s,
        vote=args.vote,
        emg_features=args.features,
        grid_search=args.grid_search,
        search_stride=args.search_stride,
        n_orders=args.n_orders,
        n_jobs=args.n_jobs,
        source=args.source,
        random_state=args.seed,
    )
    check_report_target(args.out, overwrite=args.overwrite)
    try:
        result = run_experiment(args.dataset, cfg)
        out = write_report(result, args.out, overwrite=args.overwrite)
    except KeyboardInterrupt:
        return _interrupted("experiment", f"no report was written; {args.out} left as it was")
    k = result.config.n_splits
    if "within" in cfg.protocols and args.folds is None and k < PAPER_SPLITS:
        print(
            f"note: within-subject cross-validation used {k} folds, not the paper's {PAPER_SPLITS}: "
            f"some subject has only {k} trials of some motion" + "; --folds K sets the count"
        )
    for line in _experiment_header(result):
        print(line)
    rows = [[_cell(result, p, m, c) for p in cfg.protocols] for m in cfg.modalities for c in cfg.classifiers]
    width = [max(len(p), *(len(r[i]) for r in rows)) for i, p in enumerate(cfg.protocols)]
    print(
        f"{'modality':<8} {'classifier':<10} {'paper':>8} "
        + " ".join(f"{p:>{w}}" for p, w in zip(cfg.protocols, width, strict=True))
    )
    keys = [(m, c) for m in cfg.modalities for c in cfg.classifiers]
    for (m, c), row in zip(keys, rows, strict=True):
        paper = paper_accuracy(m, c)
        cells = " ".join(f"{v:>{w}}" for v, w in zip(row, width, strict=True))
        print(f"{m:<8} {c:<10} {'—' if paper is None else f'{100 * paper:.2f}%':>8} {cells}")
    print(f"report written to {out / 'report.md'}")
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

EXPERIMENT_DESCRIPTION = f"""\
Run the paper's evaluation on a data set and write OUT/report.md (the
paper's accuracies beside ours), OUT/figures/*.png (Figures 6-12 and the
node-order sensitivity) and OUT/results.json.

Protocols (--protocol, repeatable or a comma list; --protocols is the same
option): 'within' is the paper's, stratified k-fold cross-validation over
each subject's trials (k = {PAPER_SPLITS} by default; --folds sets it);
'loso' leaves one subject out; 'cross-session' trains on one session of a
subject and tests on another (--session-pairs first: train on the first
session, test on each later one; all: every ordered pair). Without
--protocol: within and loso. Every fold needs a trial of each motion, so
without --folds a data set with fewer repetitions per motion gets fewer
folds, with a note (the mini preset has 2 repetitions: 2 folds, each
holding out one trial of every motion). With --folds K, a data set with
fewer than K repetitions of a motion is refused.

Cross-session adaptation (--adapt, the same for every classifier): 'rescale'
standardises each test session with the mean and SD of its own unlabelled
windows (all of them, or with --calibration-reps K those of its first K
repetitions of each motion); 'recalibrate' labels the first K repetitions
of each motion of a test session (K = 1 by default) and adds them to the
training set, one model per test session; 'rescale+recalibrate' does both.
Calibration repetitions are never tested, so runs with the same K (e.g.
--adapt none --calibration-reps 1) score the same test windows.

Modes: 'trial' (the paper's) decides once per trial; 'window' once per
sliding window (--window-s, --step-s) of each test trial, after a causal
majority vote over the last --vote windows of the same trial (1: none).
Every accuracy is printed with its 95 % confidence interval and the number
of decisions: Wilson's interval, or where a trial has several decisions
(windows) the bootstrap over trials."""

EXPERIMENT_EPILOG = """\
examples:
  him experiment mini --out report
  him experiment paper --out report --folds 5 --n-jobs -1
  him experiment paper --out report --protocols loso --modalities semg
  him experiment myo --out report --protocol cross-session --modalities semg \\
      --mode window --window-s 0.2 --step-s 0.05 --vote 5 \\
      --classifiers adag,ovo,lda,knn
  him experiment myo --out report --protocol cross-session --modalities semg \\
      --mode window --features logvar --adapt recalibrate"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``train``, ``evaluate`` and ``experiment`` sub-commands to ``sub``."""
    raw = {"formatter_class": argparse.RawDescriptionHelpFormatter}
    src = {"choices": TRIAL_SOURCES, "default": "trials", "help": "trial boundaries (default: trials)"}
    data = {"type": _dataset_dir, "help": "data set directory (written by 'him generate' or 'him import')"}
    features = {
        "type": _features,
        "default": DEFAULT_FEATURES,
        "metavar": "SET",
        "help": f"sEMG features: a feature set, {', '.join(FEATURE_SETS)}, or several joined by '+' "
        "(e.g. tdpsd+logvar); default: the paper's six (= paper)",
    }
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
    p.add_argument("--C", type=_positive, default=1.0, help="SVM penalty C > 0 (default 1)")
    p.add_argument(
        "--gamma",
        type=_gamma,
        default="scale",
        help="RBF gamma: a number > 0, 'scale' or 'auto' (default scale)",
    )
    p.add_argument(
        "--window-s", type=_positive, default=0.2, help="window length of the window mode, s (default 0.2)"
    )
    p.add_argument(
        "--step-s", type=_positive, default=0.05, help="window hop of the window mode, s (default 0.05)"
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

    p = sub.add_parser(
        "experiment",
        help="run the paper's evaluation protocol",
        description=EXPERIMENT_DESCRIPTION,
        epilog=EXPERIMENT_EPILOG,
        **raw,
    )
    p.add_argument("dataset", **data)
    p.add_argument("--out", required=True, help="report directory to create")
    p.add_argument(
        "--folds",
        type=_folds,
        default=None,
        metavar="K",
        help=f"folds of the within-subject CV, {FOLDS_RANGE[0]}-{FOLDS_RANGE[1]} (default: the paper's "
        f"{PAPER_SPLITS}, or fewer if the data set has fewer repetitions of a motion)",
    )
    p.add_argument(
        "--protocol",
        "--protocols",
        dest="protocols",
        type=_names,
        action="append",
        default=None,
        metavar="NAME",
        help=f"protocol(s): {', '.join(PROTOCOLS)}; repeat or give a comma list "
        f"(default: {', '.join(DEFAULT_PROTOCOLS)})",
    )
    p.add_argument(
        "--session-pairs",
        choices=SESSION_PAIRS,
        default="first",
        help="cross-session: train on the first session, test on each later one (first, default), "
        "or every ordered pair (all)",
    )
    p.add_argument(
        "--adapt",
        choices=ADAPT_MODES,
        default="none",
        help="cross-session, for every classifier: none (default); rescale: standardise the test session "
        "on its own unlabelled windows; recalibrate: add its labelled calibration trials to the training "
        "set; rescale+recalibrate: both",
    )
    p.add_argument(
        "--calibration-reps",
        type=_count,
        default=None,
        metavar="K",
        help="cross-session: the first K repetitions of each motion of a test session are its calibration "
        "trials, not tested (default 1 with recalibrate, else 0: rescale then uses every window)",
    )
    p.add_argument(
        "--mode", default="trial", help="one decision per trial or per window: trial (default), window"
    )
    p.add_argument(
        "--window-s", type=_positive, default=0.2, help="window length of the window mode, s (default 0.2)"
    )
    p.add_argument(
        "--step-s", type=_positive, default=0.05, help="window hop of the window mode, s (default 0.05)"
    )
    p.add_argument(
        "--vote",
        type=_vote,
        default=1,
        metavar="N",
        help="window mode: causal majority vote over the last N windows of a trial (default 1: none)",
    )
    p.add_argument(
        "--modalities",
        type=_names,
        default=MODALITIES,
        help=f"comma list of: {', '.join(MODALITIES)} (default all)",
    )
    p.add_argument(
        "--classifiers",
        type=_names,
        default=CLASSIFIER_NAMES,
        help=f"comma list of: {', '.join(CLASSIFIER_NAMES)} (default all)",
    )
    p.add_argument("--grid-search", action="store_true", help="tune (C, gamma) on each training fold (slow)")
    p.add_argument(
        "--search-stride",
        type=_stride,
        default=None,
        metavar="K",
        help="window mode: the grid search sees every K-th window of each training trial (1: every "
        "window; default: non-overlapping windows, round(window-s / step-s)); the final fit uses all",
    )
    p.add_argument(
        "--n-jobs",
        type=_n_jobs,
        default=None,
        metavar="N",
        help="parallel workers over folds: >= 1, or -1 for every core (default 1); reading and features "
        "run on N threads (default every core; 1: serial)",
    )
    p.add_argument(
        "--n-orders", type=_count, default=200, help="random node orders, DAG vs ADAG (0: skip; default 200)"
    )
    p.add_argument(
        "--seed", type=_seed, default=0, help=f"seed of folds, orders and FCM, 0 to {_MAX_SEED} (default 0)"
    )
    p.add_argument("--features", **features)
    p.add_argument("--source", **src)
    p.add_argument("--overwrite", action="store_true", help="replace a previous report in --out")
    p.set_defaults(func=cmd_experiment)
