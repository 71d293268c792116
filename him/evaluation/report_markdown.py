"""report.md's text (:func:`render_markdown`): the paper's numbers beside ours, each accuracy with its
95 % interval and decisions (:func:`format_accuracy`), and what the run rests on (protocols, mode,
features, classes, intervals). :data:`PAPER_ACCURACY` and :data:`PAPER_PROCESSING_S` are the paper's
figures. :func:`him.evaluation.report.write_report` writes it with the figures and results.json.
"""

from __future__ import annotations

import numpy as np

from him._version import __version__
from him.emg.features import DEFAULT_FEATURES
from him.evaluation.adaptation import describe_adaptation
from him.evaluation.experiment_config import PAPER_SPLITS, ExperimentConfig
from him.evaluation.intervals import N_BOOTSTRAP
from him.evaluation.results import ExperimentResult

__all__ = [
    "PAPER_ACCURACY",
    "PAPER_PROCESSING_S",
    "format_accuracy",
    "paper_accuracy",
    "protocol_title",
    "render_markdown",
]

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


def protocol_title(protocol: str, config: ExperimentConfig) -> str:
    """How ``protocol`` was run under ``config``, as the report titles it."""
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
        f"- Protocols: {'; '.join(protocol_title(p, c) for p in c.protocols)}.",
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
        lines += ["", f"## {protocol_title(p, c)}", ""]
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
