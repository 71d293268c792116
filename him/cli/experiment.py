"""The ``him experiment`` verb: the paper's protocols (and cross-session, window mode, adaptation) on a
data set, its report, figures and console table. See :mod:`him.cli.recognition` for the checks every
argument goes through before any recording is read."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from him.classify.choices import CLASSIFIER_NAMES
from him.cli.recognition_args import (
    FOLDS_RANGE,
    MAX_SEED,
    count,
    folds,
    interrupted,
    n_jobs,
    names,
    positive,
    seed,
    stride,
    vote,
)
from him.evaluation.choices import ADAPT_MODES, DEFAULT_PROTOCOLS, PAPER_SPLITS, PROTOCOLS, SESSION_PAIRS
from him.recognition.choices import MODALITIES

if TYPE_CHECKING:  # the experiment's modules load scikit-learn and matplotlib: imported when it runs
    from him.evaluation.results import ExperimentResult

__all__ = ["EXPERIMENT_DESCRIPTION", "EXPERIMENT_EPILOG", "cmd_experiment", "register_experiment"]


def _experiment_header(result: ExperimentResult) -> list[str]:
    """What the console table rests on: protocols, decisions, classes, the interval."""
    from him.evaluation.adaptation import calibration_reps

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
    from him.evaluation.experiment import ExperimentConfig, run_experiment
    from him.evaluation.report import check_report_target, write_report
    from him.evaluation.report_markdown import paper_accuracy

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
        return interrupted("experiment", f"no report was written; {args.out} left as it was")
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


def register_experiment(sub: argparse._SubParsersAction, shared: dict[str, dict]) -> None:
    """Add ``experiment`` to ``sub``; ``shared`` holds the option keywords the recognition verbs share
    (``raw``, ``src``, ``data``, ``features``)."""
    raw, src, data, features = shared["raw"], shared["src"], shared["data"], shared["features"]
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
        type=folds,
        default=None,
        metavar="K",
        help=f"folds of the within-subject CV, {FOLDS_RANGE[0]}-{FOLDS_RANGE[1]} (default: the paper's "
        f"{PAPER_SPLITS}, or fewer if the data set has fewer repetitions of a motion)",
    )
    p.add_argument(
        "--protocol",
        "--protocols",
        dest="protocols",
        type=names,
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
        type=count,
        default=None,
        metavar="K",
        help="cross-session: the first K repetitions of each motion of a test session are its calibration "
        "trials, not tested (default 1 with recalibrate, else 0: rescale then uses every window)",
    )
    p.add_argument(
        "--mode", default="trial", help="one decision per trial or per window: trial (default), window"
    )
    p.add_argument(
        "--window-s", type=positive, default=0.2, help="window length of the window mode, s (default 0.2)"
    )
    p.add_argument(
        "--step-s", type=positive, default=0.05, help="window hop of the window mode, s (default 0.05)"
    )
    p.add_argument(
        "--vote",
        type=vote,
        default=1,
        metavar="N",
        help="window mode: causal majority vote over the last N windows of a trial (default 1: none)",
    )
    p.add_argument(
        "--modalities",
        type=names,
        default=MODALITIES,
        help=f"comma list of: {', '.join(MODALITIES)} (default all)",
    )
    p.add_argument(
        "--classifiers",
        type=names,
        default=CLASSIFIER_NAMES,
        help=f"comma list of: {', '.join(CLASSIFIER_NAMES)} (default all)",
    )
    p.add_argument("--grid-search", action="store_true", help="tune (C, gamma) on each training fold (slow)")
    p.add_argument(
        "--search-stride",
        type=stride,
        default=None,
        metavar="K",
        help="window mode: the grid search sees every K-th window of each training trial (1: every "
        "window; default: non-overlapping windows, round(window-s / step-s)); the final fit uses all",
    )
    p.add_argument(
        "--n-jobs",
        type=n_jobs,
        default=None,
        metavar="N",
        help="parallel workers over folds: >= 1, or -1 for every core (default 1); reading and features "
        "run on N threads (default every core; 1: serial)",
    )
    p.add_argument(
        "--n-orders", type=count, default=200, help="random node orders, DAG vs ADAG (0: skip; default 200)"
    )
    p.add_argument(
        "--seed", type=seed, default=0, help=f"seed of folds, orders and FCM, 0 to {MAX_SEED} (default 0)"
    )
    p.add_argument("--features", **features)
    p.add_argument("--source", **src)
    p.add_argument("--overwrite", action="store_true", help="replace a previous report in --out")
    p.set_defaults(func=cmd_experiment)
