"""Argument types of the recognition verbs (``train``, ``evaluate``, ``experiment``): numbers, counts,
seeds, fold counts, data set directories, comma lists and sEMG feature sets, refused while parsing."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from him.cli.argtypes import INTERRUPTED
from him.emg.feature_sets import FEATURE_SETS
from him.emg.features import DEFAULT_FEATURES
from him.errors import InvalidInputError
from him.recognition.emg_columns import check_emg_features

__all__ = [
    "FOLDS_RANGE",
    "INTERRUPTED",
    "MAX_SEED",
    "count",
    "dataset_dir",
    "feature_set",
    "features_option",
    "folds",
    "gamma",
    "interrupted",
    "n_jobs",
    "names",
    "positive",
    "seed",
    "stride",
    "train_stride",
    "vote",
]

MAX_SEED = 2**32 - 1  # the largest seed numpy's RandomState (and so scikit-learn) accepts
FOLDS_RANGE = (2, 20)
"""Fold counts ``--folds`` accepts."""


def _number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def positive(text: str) -> float:
    v = _number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def gamma(text: str) -> float | str:
    if text in ("scale", "auto"):
        return text
    try:
        return positive(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, 'scale' or 'auto', got {text!r}") from None


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def count(text: str) -> int:
    v = _integer(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return v


def n_jobs(text: str) -> int:
    v = _integer(text)
    if v != -1 and v < 1:
        raise argparse.ArgumentTypeError(f"expected -1 (one per core) or an integer >= 1, got {text!r}")
    return v


def seed(text: str) -> int:
    v = _integer(text)
    if not 0 <= v <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected an integer in [0, {MAX_SEED}], got {text!r}")
    return v


def vote(text: str) -> int:
    v = _integer(text)
    if v < 1:
        raise argparse.ArgumentTypeError(
            f"expected an integer >= 1 (windows voted over; 1: no vote), got {text!r}"
        )
    return v


def stride(text: str) -> int:
    v = _integer(text)
    if v < 1:
        raise argparse.ArgumentTypeError(
            f"expected an integer >= 1 (every K-th window of a trial; 1: every window), got {text!r}"
        )
    return v


def train_stride(text: str) -> int | str:
    if text == "auto":
        return text
    try:
        return stride(text)
    except argparse.ArgumentTypeError:
        wanted = "'auto' or an integer >= 1 (every K-th window of a trial; 1: every window)"
        raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}") from None


def folds(text: str) -> int:
    lo, hi = FOLDS_RANGE
    v = _integer(text)
    if not lo <= v <= hi:
        raise argparse.ArgumentTypeError(f"expected an integer from {lo} to {hi}, got {text!r}")
    return v


def dataset_dir(text: str) -> str:
    p = Path(text)
    if not p.exists():
        raise argparse.ArgumentTypeError(f"no such directory: {text!r}")
    if not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file, not a data set directory")
    return text


def names(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


def feature_set(text: str) -> str:
    try:
        return check_emg_features(text.strip())
    except InvalidInputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def features_option() -> dict:
    """The keyword arguments of the verbs' ``--features`` option."""
    return {
        "type": feature_set,
        "default": DEFAULT_FEATURES,
        "metavar": "SET",
        "help": f"sEMG features: a feature set, {', '.join(FEATURE_SETS)}, or several joined by '+' "
        "(e.g. tdpsd+logvar); default: the paper's six (= paper)",
    }


def interrupted(command: str, what: str) -> int:
    """Say that ``him command`` was interrupted and what that left; return :data:`INTERRUPTED`."""
    print(f"him {command}: interrupted; {what}", file=sys.stderr)
    return INTERRUPTED
