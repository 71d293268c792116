"""The report's figures (the paper's Figures 6–12 and the node-order histogram), drawn headless.

Every function takes an :class:`~him.evaluation.results.ExperimentResult`, draws with matplotlib's Agg
backend (no display needed) and writes one PNG, returning its path. Rates are in percent. Error bars
are one standard deviation over subjects of the per-subject rate of each motion (the paper's
"variance ... the dispersion of different subjects for the same action").
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from him.evaluation.results import ExperimentResult
from him.motions import MOTIONS

__all__ = [
    "figure_confusion",
    "figure_methods",
    "figure_modalities",
    "figure_order",
    "figure_subjects",
    "motion_labels",
]

_NAMES = {"semg": "sEMG", "kinect": "Kinect", "hybrid": "Hybrid"}
_DPI = 120


def motion_labels(labels: Sequence[int]) -> list[str]:
    """Display names ``Motion 1`` … for motion ids 0–9, the number otherwise."""
    return [MOTIONS[int(m)].display_name if 0 <= int(m) < len(MOTIONS) else str(m) for m in labels]


def _class_labels(result: ExperimentResult) -> list[str]:
    """The data set's class names where its recordings give them, else the paper's ``Motion 1`` …."""
    if result.trials.class_names is None:
        return motion_labels(result.labels)
    return result.label_names


def _spread(rates: np.ndarray, axis: int) -> np.ndarray:
    """Standard deviation ignoring NaN, 0 where a row or column has no value."""
    valid = np.isfinite(rates)
    n = np.maximum(valid.sum(axis=axis), 1)
    mean = np.where(valid, rates, 0.0).sum(axis=axis) / n
    dev = np.where(valid, rates - np.expand_dims(mean, axis), 0.0)
    return np.sqrt((dev**2).sum(axis=axis) / n)


def _save(fig: plt.Figure, path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    fig.tight_layout()
    fig.savefig(p, dpi=_DPI)
    plt.close(fig)
    return p


def figure_confusion(
    result: ExperimentResult, protocol: str, modality: str, classifier: str, path: str | os.PathLike[str]
) -> Path:
    """Figures 6–8: row-normalised confusion matrix in %, rows true motion, columns predicted."""
    cm = result.confusion(protocol, modality, classifier).astype(float)
    pct = 100 * cm / np.maximum(cm.sum(axis=1, keepdims=True), 1)
    names = _class_labels(result)
    k = len(names)
    fig, ax = plt.subplots(figsize=(1.0 + 0.62 * k, 0.8 + 0.55 * k))
    im = ax.imshow(pct, cmap="Greys", vmin=0, vmax=100)
    for i in range(k):
        for j in range(k):
            if pct[i, j] > 0:
                ax.text(
                    j,
                    i,
                    f"{pct[i, j]:.0f}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white" if pct[i, j] > 50 else "black",
                )
    ax.set_xticks(range(k), names, rotation=60, ha="right", fontsize=7)
    ax.set_yticks(range(k), names, fontsize=7)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    acc = 100 * result.accuracy(protocol, modality, classifier)
    n = int(cm.sum())
    ax.set_title(f"{_NAMES[modality]}, {classifier.upper()} ({protocol}): {acc:.2f} %, n = {n}", fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.046, label="%")
    return _save(fig, path)


def _bars(
    result: ExperimentResult,
    series: Sequence[tuple[str, str, str]],
    labels: Sequence[str],
    title: str,
    path: str | os.PathLike[str],
) -> Path:
    """Grouped per-motion bars, one series per (protocol, modality, classifier), ±1 std over subjects."""
    names = _class_labels(result)
    k, n = len(names), len(series)
    width = 0.8 / n
    fig, ax = plt.subplots(figsize=(max(6.0, 0.7 * k * max(1, n / 2)), 3.6))
    x = np.arange(k)
    for i, (key, label) in enumerate(zip(series, labels, strict=True)):
        rates = 100 * result.per_motion(*key)
        sm = 100 * result.per_subject_motion(*key)
        sm = sm[~np.isnan(sm).all(axis=1)]  # the subjects the protocol tests
        err = _spread(sm, axis=0) if sm.shape[0] > 1 else None
        acc = 100 * result.accuracy(*key)
        ax.bar(
            x + (i - (n - 1) / 2) * width, rates, width, yerr=err, capsize=2, label=f"{label} ({acc:.1f} %)"
        )
    ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("recognition rate (%)")
    ax.set_ylim(0, 105)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, path)


def figure_modalities(
    result: ExperimentResult, protocol: str, classifier: str, path: str | os.PathLike[str]
) -> Path:
    """Figure 9: per-motion rates of each sensor (modality) with ``classifier``, ±1 std over subjects."""
    mods = list(result.config.modalities)
    return _bars(
        result,
        [(protocol, m, classifier) for m in mods],
        [_NAMES[m] for m in mods],
        f"Per-sensor comparison, {classifier.upper()} ({protocol})",
        path,
    )


def figure_methods(
    result: ExperimentResult,
    protocol: str,
    modality: str,
    classifiers: Sequence[str],
    title: str,
    path: str | os.PathLike[str],
) -> Path:
    """Figures 11 and 12: per-motion rates of several classifiers on one modality."""
    return _bars(
        result,
        [(protocol, modality, c) for c in classifiers],
        [c.upper() for c in classifiers],
        f"{title}, {_NAMES[modality]} ({protocol})",
        path,
    )


def figure_subjects(
    result: ExperimentResult, protocol: str, modality: str, classifier: str, path: str | os.PathLike[str]
) -> Path:
    """Figure 10: each tested subject's rate (bar, ±1 std over motions) and its per-motion rates (heat
    map); subjects the protocol does not test (cross-session: one session only) are left out."""
    rates = 100 * result.per_subject(protocol, modality, classifier)
    tested = ~np.isnan(rates)
    sm = 100 * result.per_subject_motion(protocol, modality, classifier)[tested]
    rates = rates[tested]
    subjects = [f"S{s}" for s in result.subjects[tested]]
    spread = _spread(sm, axis=1)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [1, 1.4]})
    a.bar(subjects, rates, yerr=spread, capsize=3, color="0.5")
    a.set_ylim(0, 105)
    a.set_ylabel("recognition rate (%)")
    a.set_title(f"Per subject, {_NAMES[modality]} {classifier.upper()} ({protocol})", fontsize=9)
    a.tick_params(axis="x", labelsize=7, rotation=45)
    im = b.imshow(sm, cmap="viridis", vmin=0, vmax=100, aspect="auto")
    b.set_yticks(range(len(subjects)), subjects, fontsize=7)
    b.set_xticks(range(result.labels.size), _class_labels(result), rotation=45, ha="right", fontsize=7)
    b.set_title("rate per subject and motion (%)", fontsize=9)
    fig.colorbar(im, ax=b, fraction=0.046)
    return _save(fig, path)


def figure_order(result: ExperimentResult, protocol: str, path: str | os.PathLike[str]) -> Path:
    """Histogram of DAG and ADAG accuracy over random node orders (pooled over the protocol's folds)."""
    o = result.order[protocol]
    fig, ax = plt.subplots(figsize=(6, 3.4))
    lo = 100 * min(o.dag.min, o.adag.min)
    hi = 100 * max(o.dag.max, o.adag.max)
    bins = np.linspace(lo - 0.5, hi + 0.5, 30)
    for name, s in (("DAG", o.dag), ("ADAG", o.adag)):
        ax.hist(
            100 * s.accuracies,
            bins=bins,
            alpha=0.6,
            label=f"{name}: {100 * s.mean:.2f} ± {100 * s.std:.2f} %, range {100 * s.range:.2f}",
        )
    ax.set_xlabel("accuracy (%)")
    ax.set_ylabel("node orders")
    ax.set_title(
        f"Node-order sensitivity over {o.dag.accuracies.size} random orders ({protocol})", fontsize=9
    )
    ax.legend(fontsize=7)
    return _save(fig, path)
