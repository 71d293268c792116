"""The experiment report: Markdown with the paper's numbers beside ours, PNG figures and results.json.

:func:`write_report` writes into a fresh staging directory next to the target and renames it into
place only when everything is written, so a failure or an interruption never leaves half a report
(and a replaced previous report is restored). The staging directory is made with the mode a plain
``mkdir`` gives (0o777 less the umask, usually 0o755), not ``tempfile.mkdtemp``'s private 0o700, so
the report has the usual permissions once renamed. The layout::

    OUT/report.md        tables (paper vs ours, every protocol) with the figures embedded
    OUT/results.json     him.evaluation.export.result_json: config, per-method rates, intervals, decisions
    OUT/figures/*.png    <protocol>_fig06_confusion_hybrid.png … (Figures 6–12 and node order)

The report states what every figure rests on: the protocol, the mode (trial, or window with its length,
hop and vote), the classes by name, and per accuracy its 95 % confidence interval and the number of
decisions (:mod:`him.evaluation.intervals`): Wilson's score interval where each trial is one decision,
the bootstrap over trials where a trial has several (windows; cross-session with every session pair),
whose Wilson interval over correlated windows would be too narrow (it is in results.json too).

An existing ``OUT`` is refused unless ``overwrite=True``; then it is replaced only when it holds a
previous report (a ``results.json`` and a ``report.md``), never an unrelated directory.
"""

from __future__ import annotations

import json
import logging
import os
import secrets
import shutil
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from him._version import __version__
from him.emg.features import DEFAULT_FEATURES
from him.errors import InvalidInputError
from him.evaluation.adaptation import describe_adaptation
from him.evaluation.export import result_json
from him.evaluation.figures import (
    figure_confusion,
    figure_methods,
    figure_modalities,
    figure_order,
    figure_subjects,
)
from him.evaluation.intervals import N_BOOTSTRAP
from him.evaluation.results import PAPER_SPLITS, ExperimentConfig, ExperimentResult
from him.recognition.model_file import check_writable_location

__all__ = [
    "PAPER_ACCURACY",
    "PAPER_PROCESSING_S",
    "check_report_target",
    "format_accuracy",
    "paper_accuracy",
    "render_markdown",
    "write_report",
]

logger = logging.getLogger(__name__)

PAPER_ACCURACY: dict[tuple[str, str], float] = {
    ("hybrid", "adag"): 0.9510,
    ("semg", "adag"): 0.9369,
    ("kinect", "adag"): 0.8996,
    ("hybrid", "dag"): 0.9152,
    ("hybrid", "ovo"): 0.9474,
    ("hybrid", "ovr"): 0.9061,
    ("hybrid", "knn"): 0.9157,
    ("hybrid", "fcm"): 0.9016,
}
"""Average recognition rates reported by the paper (within-subject five-fold CV; methods on hybrid)."""
_PAPER_METHOD = {"fcm_seeded": "fcm"}  # our variants set beside the paper's figure of their method
_FCM = ("hybrid", "fcm")
PAPER_PROCESSING_S = 19.6
"""The paper's time to segment, extract features and classify the ten subjects' data (MATLAB 2018b,
Intel i7-4790 at 3.6 GHz, 16 GB RAM: another machine and language)."""


def paper_accuracy(modality: str, classifier: str) -> float | None:
    """The paper's rate for a method (:data:`PAPER_ACCURACY`; ``fcm_seeded`` beside the paper's FCM),
    or None where the paper gives none."""
    return PAPER_ACCURACY.get((modality, _PAPER_METHOD.get(classifier, classifier)))


def format_accuracy(result: ExperimentResult, protocol: str, modality: str, classifier: str) -> str:
    """``"91.20 % [88.10–93.60] (n = 420)"``: accuracy, the reported 95 % interval and the decisions
    (``"n = 4032 windows / 42 trials"`` where a trial has several); ``"—"`` without decisions."""
    if not result.decisions(protocol, modality, classifier).trial.size:
        return "—"
    ci = result.interval(protocol, modality, classifier)
    lo, hi = ci.shown.low, ci.shown.high
    what = "windows" if result.config.mode == "window" else "decisions"
    n = (
        f"{ci.n_decisions}"
        if ci.n_decisions == ci.n_trials
        else f"{ci.n_decisions} {what} / {ci.n_trials} trials"
    )
    return f"{100 * ci.accuracy:.2f} % [{100 * lo:.2f}–{100 * hi:.2f}] (n = {n})"


def _protocol_title(protocol: str, config: ExperimentConfig) -> str:
    if protocol == "loso":
        return "leave-one-subject-out (cross-subject)"
    if protocol == "cross-session":
        pairs = (
            "train on each subject's first session, test on each later session"
            if config.session_pairs == "first"
            else "every ordered pair of a subject's sessions (train on one, test on another)"
        )
        return f"cross-session: {pairs}" + describe_adaptation(config.adapt, config.calibration_reps)
    k = config.n_splits  # None only in a result not made by run_experiment
    folds = "stratified" if k is None else f"stratified {k}-fold"
    paper = "the paper's protocol" if k == PAPER_SPLITS else f"the paper's protocol has {PAPER_SPLITS} folds"
    return f"within-subject, {folds} cross-validation ({paper})"


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.2f} %"


def _figures(result: ExperimentResult, fig_dir: Path) -> dict[str, list[tuple[str, str]]]:
    """Draw every figure the run supports; per protocol a list of (caption, relative path)."""
    c = result.config
    main = "hybrid" if "hybrid" in c.modalities else c.modalities[0]
    ref = "adag" if "adag" in c.classifiers else c.classifiers[0]
    jobs = []
    for p in c.protocols:
        for num, m in (("06", "hybrid"), ("07", "semg"), ("08", "kinect")):
            if m in c.modalities:
                jobs.append(
                    (
                        p,
                        f"Fig. {int(num)}: confusion matrix, {m}, {ref.upper()}",
                        f"{p}_fig{num}_confusion_{m}.png",
                        figure_confusion,
                        (p, m, ref),
                    )
                )
        jobs.append(
            (
                p,
                f"Fig. 9: per-sensor comparison, {ref.upper()}",
                f"{p}_fig09_sensors.png",
                figure_modalities,
                (p, ref),
            )
        )
        jobs.append(
            (
                p,
                f"Fig. 10: per-subject rates, {main}, {ref.upper()}",
                f"{p}_fig10_subjects.png",
                figure_subjects,
                (p, main, ref),
            )
        )
        svm = [k for k in ("adag", "dag", "ovo", "ovr") if k in c.classifiers]
        if len(svm) > 1:
            jobs.append(
                (
                    p,
                    "Fig. 11: ADAG vs the other multi-class SVMs",
                    f"{p}_fig11_svm_methods.png",
                    figure_methods,
                    (p, main, svm, "Multi-class SVM methods"),
                )
            )
        other = [k for k in ("adag", "knn", "fcm", "fcm_seeded", "lda") if k in c.classifiers]
        if len(other) > 1:
            jobs.append(
                (
                    p,
                    "Fig. 12: ADAG vs the other machine-learning methods",
                    f"{p}_fig12_ml_methods.png",
                    figure_methods,
                    (p, main, other, "Machine-learning methods"),
                )
            )
        if p in result.order:
            jobs.append((p, "Node-order sensitivity, DAG vs ADAG", f"{p}_node_order.png", figure_order, (p,)))
    out: dict[str, list[tuple[str, str]]] = {p: [] for p in c.protocols}
    with tqdm(jobs, desc="figures", unit="fig", leave=False) as bar:  # closed on Ctrl-C too
        for p, caption, name, draw, args in bar:
            draw(result, *args, fig_dir / name)
            out[p].append((caption, f"figures/{name}"))
    return out


def _decisions_text(c: ExperimentConfig) -> str:
    if c.mode == "trial":
        return "trial mode: one decision per trial, from the features of the whole trial"
    vote = (
        "no vote (each window decides alone)"
        if c.vote == 1
        else f"a causal majority vote over the last {c.vote} windows of the same trial (ties to the latest)"
    )
    return (
        f"window mode: one decision per {c.window_s:g} s window, one every {c.step_s:g} s inside each "
        f"trial, after {vote}"
    )


def _features_text(c: ExperimentConfig) -> str:
    f = c.emg_features
    if isinstance(f, str):
        return f"feature set {f!r} (him.emg.feature_sets)"
    return ", ".join(f) + (" (the paper's Table 2)" if tuple(f) == DEFAULT_FEATURES else " (of Table 2)")


def _interval_text(c: ExperimentConfig) -> str:
    wilson = "Wilson's score interval over the decisions"
    if c.mode == "trial" and not ("cross-session" in c.protocols and c.session_pairs == "all"):
        return f"{wilson} (each trial is one decision)"
    return (
        f"where a trial has several decisions (windows, or tests by several models), the bootstrap over "
        f"trials ({N_BOOTSTRAP} resamples of whole trials; Wilson's over the trials when every decision "
        f"is right or every one wrong; the decisions of a trial are correlated, so {wilson} — given in "
        f"results.json — would be too narrow); elsewhere {wilson}"
    )


def _method_notes(c: ExperimentConfig) -> list[str]:
    notes = []
    if "fcm" in c.classifiers or "fcm_seeded" in c.classifiers:
        notes.append(
            "FCM: `fcm` is the paper's method as it describes it (unsupervised fuzzy C-means, 10 clusters, "
            "random start, clusters named by optimal assignment to the training labels); `fcm_seeded` seeds "
            "one cluster per class at that class's mean of the standardised training features and names it "
            f"by that class. Both are set beside the paper's FCM figure, {_pct(PAPER_ACCURACY[_FCM])}."
        )
    if "lda" in c.classifiers:
        notes.append("LDA: linear discriminant analysis, the field's usual baseline (the paper has none).")
    return notes


def render_markdown(result: ExperimentResult, figures: dict[str, list[tuple[str, str]]] | None = None) -> str:
    """The report text; ``figures`` (per protocol, (caption, path)) are embedded when given."""
    c = result.config
    n_trials = result.trials.motion.size
    source = "the ground-truth table" if c.source == "trials" else "the segmentation"
    cg = "from the grid search on each training fold" if c.grid_search else f"= ({c.C}, {c.gamma})"
    sessions = np.unique(result.trials.sessions)
    names = ", ".join(f"{n} ({i})" for i, n in zip(result.labels.tolist(), result.label_names, strict=True))
    lines = [
        "# In-hand motion recognition: experiment report",
        "",
        f"him {__version__}; {result.subjects.size} subjects, {sessions.size} session(s), "
        f"{result.labels.size} classes, {n_trials} trials (trial boundaries from {source}); (C, γ) {cg}.",
        "",
        f"- Protocols: {'; '.join(_protocol_title(p, c) for p in c.protocols)}.",
        f"- Decisions: {_decisions_text(c)}.",
        f"- sEMG features: {_features_text(c)}.",
        f"- Classes (id): {names}.",
        f"- Each accuracy is over the decisions counted after it (n), with its 95 % confidence interval in "
        f"brackets: {_interval_text(c)}.",
        "",
        "Paper: Symmetry 2022, 14, 2093, Section 5 (within-subject five-fold cross-validation, 10 subjects × "
        "10 motions × 10 repetitions, real recordings, one decision per trial). Our data are whatever data "
        "set was given here, so the numbers are set side by side, not expected to agree.",
        "",
        "## Accuracy",
        "",
        "| modality | classifier | paper | " + " | ".join(c.protocols) + " |",
        "|---|---|---|" + "---|" * len(c.protocols),
    ]
    for m in c.modalities:
        for k in c.classifiers:
            row = [format_accuracy(result, p, m, k) for p in c.protocols]
            lines.append(f"| {m} | {k} | {_pct(paper_accuracy(m, k))} | " + " | ".join(row) + " |")
    notes = _method_notes(c)
    if notes:
        lines += ["", *notes]
    t = result.timing
    lines += [
        "",
        "## Processing time",
        "",
        f"Segmentation of every recording {t.segmentation_s:.2f} s, sEMG features of every "
        f"{'window' if c.mode == 'window' else 'trial'} {t.emg_features_s:.2f} s, Kinect features "
        f"{t.kinect_features_s:.2f} s (this machine, Python).",
        "",
        "| protocol | modality | classifier | processing (s) | training, all folds (s) |",
        "|---|---|---|---|---|",
    ]
    ref = "adag" if "adag" in c.classifiers else c.classifiers[0]
    main = "hybrid" if "hybrid" in c.modalities else c.modalities[0]
    for p, m, k in result.keys():
        if k == ref:
            lines.append(
                f"| {p} | {m} | {k} | {result.processing_s(p, m, k):.2f} | {result.train_s(p, m, k):.2f} |"
            )
    lines += [
        "",
        f"Processing = segmentation + features + prediction of every decision once trained. The paper "
        f"reports {PAPER_PROCESSING_S} s for its ten subjects on another machine (MATLAB 2018b, Intel "
        "i7-4790, 3.6 GHz, 16 GB RAM): not a like-for-like comparison.",
    ]
    for p in c.protocols:
        lines += ["", f"## {_protocol_title(p, c)}", ""]
        d = result.decisions(p, main, ref)
        if not d.trial.size:
            lines.append("No decisions.")
            continue
        ci = result.interval(p, main, ref)
        w, b = ci.wilson, ci.cluster
        lines.append(
            f"{main}, {ref}: {format_accuracy(result, p, main, ref)}; Wilson's interval over the "
            f"{ci.n_decisions} decisions [{100 * w.low:.2f}–{100 * w.high:.2f}], the bootstrap over the "
            f"{ci.n_trials} trials [{100 * b.low:.2f}–{100 * b.high:.2f}]."
        )
        rates = result.per_subject(p, main, ref)
        tested = ~np.isnan(rates)
        subj = result.subjects[tested]
        r = rates[tested]
        lines.append(
            f"Per-subject accuracy ({main}, {ref}) over {subj.size} subject(s): mean {_pct(r.mean())}, "
            f"std {_pct(r.std())}, min {_pct(r.min())} (subject {subj[r.argmin()]}), max {_pct(r.max())}."
        )
        if p == "cross-session":
            lines += [
                "",
                "| trained on session | tested on session | accuracy | decisions |",
                "|---|---|---|---|",
            ]
            for a, b, acc, n in result.by_session_pair(p, main, ref):
                lines.append(f"| {a} | {b} | {_pct(acc)} | {n} |")
            lines.append("")
        if p in result.order:
            o = result.order[p]
            lines.append(
                f"Node order over {o.dag.accuracies.size} random orders: DAG {_pct(o.dag.mean)} ± "
                f"{_pct(o.dag.std)} (range {_pct(o.dag.range)}), ADAG {_pct(o.adag.mean)} ± "
                f"{_pct(o.adag.std)} (range {_pct(o.adag.range)})."
            )
        for caption, rel in (figures or {}).get(p, []):
            lines += ["", f"![{caption}]({rel})", "", f"*{caption}*"]
    return "\n".join(lines) + "\n"


def check_report_target(out_dir: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Check that a report can be written to ``out_dir`` (before an experiment is run).

    Returns:
        ``out_dir`` as a :class:`~pathlib.Path`.

    Raises:
        InvalidInputError: ``out_dir`` exists and ``overwrite`` is False, or it exists and is not a
            previous report; its parent directory does not exist, is (or is under) a file, or does not
            accept new files (:func:`him.recognition.model_file.check_writable_location`).
    """
    out = check_writable_location(out_dir)
    if out.exists():
        previous = out.is_dir() and (out / "results.json").is_file() and (out / "report.md").is_file()
        if not overwrite or not previous:
            what = (
                "holds a previous report; pass overwrite=True (--overwrite)"
                if previous
                else ("exists and is not a previous report; choose another directory")
            )
            raise InvalidInputError(f"output {out} {what}")
    return out


def _staging_dir(out: Path) -> Path:
    """A new empty directory ``.<name>.<8 hex>.tmp`` beside ``out``, mode 0o777 less the umask."""
    for _ in range(100):
        tmp = out.with_name(f".{out.name}.{secrets.token_hex(4)}.tmp")
        try:
            tmp.mkdir()  # mode 0o777 & ~umask, as any directory the user makes
        except FileExistsError:
            continue
        return tmp
    raise FileExistsError(f"cannot create a staging directory beside {out}: every name tried exists")


def write_report(
    result: ExperimentResult, out_dir: str | os.PathLike[str], *, overwrite: bool = False
) -> Path:
    """Write report.md, results.json and figures/ into ``out_dir`` (see the module docstring).

    Raises:
        InvalidInputError: as :func:`check_report_target`.
    """
    out = check_report_target(out_dir, overwrite=overwrite)
    tmp = _staging_dir(out)
    old = out.with_name(f".{out.name}.old")
    moved = False  # the previous report is at ``old``, and nothing at ``out`` yet
    try:
        (tmp / "figures").mkdir()
        figures = _figures(result, tmp / "figures")
        (tmp / "results.json").write_text(json.dumps(result_json(result), indent=1, default=str))
        (tmp / "report.md").write_text(render_markdown(result, figures), encoding="utf-8")
        if out.exists():
            shutil.rmtree(old, ignore_errors=True)
            os.replace(out, old)
            moved = True
            os.replace(tmp, out)
            moved = False
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        if moved and not out.exists():
            os.replace(old, out)
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    logger.info("report written to %s", out)
    return out
