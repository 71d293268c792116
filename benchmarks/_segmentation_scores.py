"""The segmenter settings :mod:`bench_segmentation` searches, and their figures pooled over recordings.

:class:`Config` is one setting (threshold rule and the keywords of :func:`him.emg.segmentation.segment`),
:func:`settings_grid` the settings tried, :func:`segment_all` scores each on one signal; :func:`pool`
takes the scores of several recordings together, :func:`rank` orders settings against the targets
(:data:`TARGET_DETECTION`, :data:`TARGET_ONSET_S`, :data:`TARGET_FALSE_REST`) and :func:`best_setting`
picks one; :func:`row` and :func:`report` print the figures.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from him.emg.segmentation import calibrate_threshold, segment
from him.emg.segmentation_eval import SegmentationScore, evaluate_segmentation

__all__ = [
    "DEFAULT",
    "TARGET_DETECTION",
    "TARGET_FALSE_REST",
    "TARGET_ONSET_S",
    "UNCLIPPED",
    "Config",
    "best_setting",
    "pool",
    "rank",
    "report",
    "row",
    "segment_all",
    "settings_grid",
]

TARGET_DETECTION = 0.98
TARGET_ONSET_S = 0.050
TARGET_FALSE_REST = 0.01
UNCLIPPED = (1e-9, 1e9)  # a clip range that never binds: Eq. 12 as computed


class Config(NamedTuple):
    """One setting of the segmenter: threshold rule and the keywords of :func:`segment`."""

    threshold: str  # "eq12" (clipped to 30–100 per channel, the default) or "eq12_unclipped"
    window_s: float = 0.05
    hold_s: float = 0.0125
    min_duration_s: float = 0.3
    wave_ratio: float = 0.5

    def label(self) -> str:
        return (
            f"T={self.threshold:<14s} window={self.window_s:<6g} hold={self.hold_s:<7g} "
            f"min_dur={self.min_duration_s:<4g} wave={self.wave_ratio:g}"
        )


DEFAULT = Config("eq12")


def settings_grid(quick: bool, myo: bool) -> list[Config]:
    """The settings tried, :data:`DEFAULT` first: the Myo grid or the synthetic one (smaller if ``quick``)."""
    thresholds = ("eq12", "eq12_unclipped")
    if myo:
        axes = (thresholds, (0.05, 0.2), (0.0125, 0.1), (0.1, 0.5), (0.5,))
    elif quick:
        axes = (thresholds, (0.05,), (0.0125,), (0.1, 0.3), (0.5, 0.3))
    else:
        axes = (thresholds, (0.025, 0.05), (0.0125, 0.025), (0.1, 0.2, 0.3), (0.5, 0.3))
    grid = [Config(*c) for c in itertools.product(*axes)]
    return [DEFAULT, *[c for c in grid if c != DEFAULT]]


def segment_all(
    x: np.ndarray, fs: float, configs: list[Config], labels: np.ndarray, truth: np.ndarray
) -> tuple[dict[Config, SegmentationScore], dict[str, float]]:
    """Score of every config on one filtered signal (n, C)."""
    thresholds = {
        "eq12": calibrate_threshold(x, fs),
        "eq12_unclipped": calibrate_threshold(x, fs, clip_uV=UNCLIPPED),
    }
    out = {}
    for c in configs:
        segs = segment(
            x,
            fs,
            threshold_uV=thresholds[c.threshold],
            window_s=c.window_s,
            hold_s=c.hold_s,
            min_duration_s=c.min_duration_s,
            wave_ratio=c.wave_ratio,
        )
        out[c] = evaluate_segmentation(segs, truth, x.shape[0], fs, labels=labels)
    return out, thresholds


def pool(scores: list[SegmentationScore]) -> dict[str, float]:
    """Figures of several recordings taken together (trials, segments and rest samples pooled)."""
    n_trials = sum(s.n_trials for s in scores)
    onset = np.concatenate([s.onset_error_s for s in scores]) if scores else np.zeros(0)
    offset = np.concatenate([s.offset_error_s for s in scores]) if scores else np.zeros(0)
    rest_s = sum(s.rest_s for s in scores)
    false_rest_s = sum(s.false_rest_fraction * s.rest_s for s in scores if s.rest_s > 0)
    n_false = sum(s.n_false for s in scores)
    return {
        "detection": sum(s.n_detected for s in scores) / n_trials if n_trials else float("nan"),
        "onset": float(np.median(np.abs(onset))) if onset.size else float("nan"),
        "offset": float(np.median(np.abs(offset))) if offset.size else float("nan"),
        "onset_pct": np.percentile(onset, [5, 25, 50, 75, 95]) if onset.size else np.full(5, np.nan),
        "false_rest": false_rest_s / rest_s if rest_s else float("nan"),
        "false_per_min": n_false / (rest_s / 60.0) if rest_s else float("nan"),
        "n_false": n_false,
        "split": sum(s.n_split for s in scores),
        "merged": sum(s.n_merged for s in scores),
        "split_share": sum(s.n_split for s in scores) / n_trials if n_trials else 0.0,
    }


def _met(p: dict[str, float]) -> tuple[bool, bool, bool]:
    return (
        p["detection"] >= TARGET_DETECTION,
        p["onset"] <= TARGET_ONSET_S,
        p["false_rest"] <= TARGET_FALSE_REST,
    )


def rank(p: dict[str, float]) -> tuple[float, float, float]:
    """Sort key of pooled figures: targets met, detection − false share of rest − split share, −|onset|."""
    onset = p["onset"] if np.isfinite(p["onset"]) else np.inf
    return (sum(_met(p)), p["detection"] - p["false_rest"] - p["split_share"], -onset)


def row(name: str, p: dict[str, float]) -> str:
    """One line of the pooled figures ``p`` (:func:`pool`), headed ``name``."""
    return (
        f"{name:>10s}  det {100 * p['detection']:6.1f} %  |onset| {1000 * p['onset']:6.1f} ms  "
        f"|offset| {1000 * p['offset']:6.0f} ms  false-in-rest {100 * p['false_rest']:6.2f} % "
        f"({p['n_false']:4d} segs, {p['false_per_min']:5.2f}/min)  "
        f"split {p['split']:3d}  merged {p['merged']:3d}"
    )


def _verdict(p: dict[str, float]) -> str:
    names = ("detection ≥ 98 %", "median |onset| ≤ 50 ms", "false in rest ≤ 1 %")
    return "  ".join(f"{'PASS' if ok else 'MISS'} {n}" for ok, n in zip(_met(p), names, strict=True))


def report(
    title: str, per_unit: dict[str, dict[Config, SegmentationScore]], config: Config
) -> dict[str, float]:
    """Print ``config``'s figures per unit and over all units; the pooled figures."""
    print(f"\n{title}\n  {config.label()}")
    for unit, by_cfg in per_unit.items():
        print(row(unit, pool([by_cfg[config]])))
    overall = pool([by_cfg[config] for by_cfg in per_unit.values()])
    print(row("overall", overall))
    pct = ", ".join(f"{1000 * v:.0f}" for v in overall["onset_pct"])
    print(f"  signed onset error, percentiles 5/25/50/75/95: {pct} ms  →  {_verdict(overall)}")
    return overall


def best_setting(
    per_unit: dict[str, dict[Config, SegmentationScore]], units: list[str], configs: list[Config]
) -> Config:
    """The setting of ``configs`` ranked first (:func:`rank`) on the figures of ``units`` pooled."""
    return max(configs, key=lambda c: rank(pool([per_unit[u][c] for u in units])))
