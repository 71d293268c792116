"""What an experiment runs (:func:`him.evaluation.experiment.run_experiment`): :class:`ExperimentConfig`,
its protocol names (:data:`PROTOCOLS`, :data:`DEFAULT_PROTOCOLS`), cross-session designs
(:data:`SESSION_PAIRS`) and the paper's fold count (:data:`PAPER_SPLITS`), every setting validated on
construction."""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from him._validation import format_choices
from him.classify.baselines import CLASSIFIER_NAMES
from him.depth.features import KinectFeatureParams
from him.emg.features import DEFAULT_FEATURES
from him.errors import InvalidInputError
from him.evaluation.adaptation import check_adapt
from him.evaluation.choices import DEFAULT_PROTOCOLS, PAPER_SPLITS, PROTOCOLS, SESSION_PAIRS
from him.evaluation.windows import check_search_stride
from him.recognition.checks import check_number
from him.recognition.emg_columns import check_emg_features
from him.recognition.features import MODALITIES, TRIAL_SOURCES
from him.recognition.recognizer import MODES
from him.recognition.thresholds import AUTO_EPS, check_eps

__all__ = ["DEFAULT_PROTOCOLS", "PAPER_SPLITS", "PROTOCOLS", "SESSION_PAIRS", "ExperimentConfig"]


_MAX_SEED = 2**32 - 1  # the largest seed numpy's RandomState (and so scikit-learn) accepts


def _is_int(value: object) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _check_names(given: Iterable[str], valid: Sequence[str], what: str) -> tuple[str, ...]:
    out = (given,) if isinstance(given, str) else tuple(given)
    bad = [g for g in out if g not in valid]
    if bad or not out:
        raise InvalidInputError(
            f"unknown {what} {', '.join(map(repr, bad)) if bad else '(none given)'}; "
            f"expected some of: {format_choices(valid)}"
        )
    return tuple(dict.fromkeys(out))


@dataclass(frozen=True)
class ExperimentConfig:
    """What to run. Names are validated on construction (InvalidInputError listing the valid ones).

    Attributes:
        protocols, modalities, classifiers: subsets of :data:`PROTOCOLS` (default
            :data:`DEFAULT_PROTOCOLS`), :data:`MODALITIES`, :data:`~him.classify.CLASSIFIER_NAMES`.
        n_splits: folds of the within-subject CV, an integer >= 2 (the paper's 5, the default), or
            None: the paper's 5 folds, or fewer when some subject has fewer trials of some motion (as
            many folds as the fewest trials, at least 2). The result's config holds the number
            actually used. An integer is a requirement: a data set with fewer trials of some motion
            is refused (:func:`him.evaluation.experiment.within_splits`).
        session_pairs: the cross-session design, one of :data:`SESSION_PAIRS` (default ``"first"``).
        adapt: cross-session adaptation to the test session, one of
            :data:`~him.evaluation.adaptation.ADAPT_MODES` (default ``"none"``), the same for every
            classifier; ``calibration_reps``: the first K repetitions of each motion of a test session
            set aside as its calibration trials and not tested (None: 1 for a recalibration, else 0;
            :mod:`him.evaluation.adaptation`). Both need the cross-session protocol alone.
        mode: ``"trial"`` (the paper's: one decision per trial) or ``"window"`` (a decision per sliding
            window of ``window_s`` seconds every ``step_s`` seconds inside each trial, voted causally
            over the last ``vote`` windows; :mod:`him.evaluation.windows`).
        window_s, step_s: window length and hop of the window mode, s (> 0).
        vote: windows of the causal majority vote, an integer >= 1 (1: none); above 1 only in window
            mode.
        grid_search: tune (C, γ) per training fold (see :mod:`him.evaluation.experiment`); else ``C``,
            ``gamma``.
        search_stride: window mode, the search sees every k-th window of each training trial: None
            (default) for non-overlapping windows, ``round(window_s / step_s)``, or an integer >= 1
            (1: every window); the final fit uses every window (:mod:`him.evaluation.windows`).
        n_orders: random node orders of the order-sensitivity analysis (0: skip it).
        source: trial boundaries, ``"trials"`` (ground truth) or ``"segmentation"`` (Eq. 12–15).
        random_state: seed of the fold shuffles, the orders and FCM: an integer in [0, 2**32 − 1]
            (numpy's range), or None for fresh entropy.
        n_jobs: joblib workers over folds: None (one), -1 (one per core) or an integer >= 1 (the other
            negative counts of joblib are refused as likely typos). Reading, segmentation and features
            run on threads (:mod:`him.recognition.parallel`): ``n_jobs`` of them, every core for None
            or -1, and 1 the serial loop; their results do not depend on it.
        C, gamma: the SVM parameters without grid search, C > 0, gamma > 0 or ``"scale"``/``"auto"``.
        emg_features, zc_eps_uV, ssc_eps_uV, kinect_params: feature settings as in
            :class:`~him.recognition.recognizer.Recognizer`.
    """

    protocols: tuple[str, ...] = DEFAULT_PROTOCOLS
    modalities: tuple[str, ...] = MODALITIES
    classifiers: tuple[str, ...] = CLASSIFIER_NAMES
    n_splits: int | None = PAPER_SPLITS
    session_pairs: str = "first"
    adapt: str = "none"
    calibration_reps: int | None = None
    mode: str = "trial"
    window_s: float = 0.2
    step_s: float = 0.05
    vote: int = 1
    grid_search: bool = False
    search_stride: int | None = None
    C: float = 1.0
    gamma: float | str = "scale"
    n_orders: int = 200
    source: str = "trials"
    random_state: int | None = 0
    n_jobs: int | None = None
    emg_features: tuple[str, ...] = DEFAULT_FEATURES
    zc_eps_uV: float | str = AUTO_EPS
    ssc_eps_uV: float | str = AUTO_EPS
    kinect_params: KinectFeatureParams | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "protocols", _check_names(self.protocols, PROTOCOLS, "protocol(s)"))
        object.__setattr__(self, "modalities", _check_names(self.modalities, MODALITIES, "modality(ies)"))
        object.__setattr__(
            self, "classifiers", _check_names(self.classifiers, CLASSIFIER_NAMES, "classifier(s)")
        )
        for value, valid, what in (
            (self.source, TRIAL_SOURCES, "source"),
            (self.session_pairs, SESSION_PAIRS, "session_pairs"),
            (self.mode, MODES, "mode"),
        ):
            if not isinstance(value, str) or value not in valid:
                raise InvalidInputError(f"unknown {what} {value!r}; expected one of: {format_choices(valid)}")
        check_number(self.window_s, "window_s")
        check_number(self.step_s, "step_s")
        if not _is_int(self.vote) or self.vote < 1:
            raise InvalidInputError(f"vote must be an integer >= 1 (windows voted over), got {self.vote!r}")
        if self.vote > 1 and self.mode != "window":
            raise InvalidInputError(
                f"vote={self.vote} votes over windows; it needs mode='window' (--mode window), "
                f"got mode={self.mode!r}"
            )
        if self.search_stride is not None:
            check_search_stride(self.search_stride, self.mode)
        if self.n_splits is not None and (not _is_int(self.n_splits) or self.n_splits < 2):
            raise InvalidInputError(f"n_splits must be None or an integer >= 2, got {self.n_splits!r}")
        if not _is_int(self.n_orders) or self.n_orders < 0:
            raise InvalidInputError(f"n_orders must be an integer >= 0, got {self.n_orders!r}")
        if self.n_jobs is not None and (
            not _is_int(self.n_jobs) or not (self.n_jobs == -1 or self.n_jobs >= 1)
        ):
            raise InvalidInputError(
                f"n_jobs must be None (one worker), -1 (one per core) or an integer >= 1, got {self.n_jobs!r}"
            )
        rs = self.random_state
        if rs is not None and (not _is_int(rs) or not 0 <= rs <= _MAX_SEED):
            raise InvalidInputError(f"random_state must be None or an integer in [0, 2**32 - 1], got {rs!r}")
        check_number(self.C, "C")
        if isinstance(self.gamma, str):
            if self.gamma not in ("scale", "auto"):
                raise InvalidInputError(f"gamma must be a number > 0, 'scale' or 'auto', got {self.gamma!r}")
        else:
            check_number(self.gamma, "gamma")
        for name in ("zc_eps_uV", "ssc_eps_uV"):  # µV, or "auto" (him.recognition.thresholds)
            value = getattr(self, name)
            if isinstance(value, str):
                check_eps(value, name)
            else:
                check_number(value, name, inclusive=True)
        check_emg_features(self.emg_features)  # Table 2 names or a feature set; raises on unknown names
        check_adapt(self.adapt, self.calibration_reps, self.protocols)
        if self.kinect_params is not None and not isinstance(self.kinect_params, KinectFeatureParams):
            got = type(self.kinect_params).__name__
            raise InvalidInputError(f"kinect_params must be a KinectFeatureParams or None, got {got}")
