"""Surface EMG: synthetic generation, threshold segmentation (Eq. 12–15), time-domain features
(Table 2) and causal, stateful filters."""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from him._validation import MAX_EMG_CHANNELS
    from him.emg.calibration import EMG_UNITS, calibrate_rest_threshold, clip_for_unit, rest_runs
    from him.emg.feature_sets import (
        FEATURE_SET_COLUMNS,
        FEATURE_SETS,
        feature_set_names,
        parse_feature_set,
        segment_feature_set,
        window_feature_set,
    )
    from him.emg.features import (
        DEFAULT_FEATURES,
        FEATURES,
        Feature,
        feature_names,
        segment_features,
        window_features,
        window_starts,
    )
    from him.emg.filters import EMGFilter, FilterDesign, design_emg_filter, filter_emg
    from him.emg.muscles import MUSCLE_NAMES, MUSCLES, Muscle
    from him.emg.segmentation import (
        Segment,
        Segmenter,
        SegmentEvent,
        calibrate_threshold,
        moving_rms,
        segment,
        segment_sum,
        sum_counts,
    )
    from him.emg.subject import DIFFICULTY_PRESETS, DifficultyPreset, SubjectModel
    from him.emg.synth import SCALE_UV, EMGSignal, synthesize_emg

__all__ = [
    "DEFAULT_FEATURES",
    "DIFFICULTY_PRESETS",
    "EMG_UNITS",
    "FEATURES",
    "FEATURE_SETS",
    "FEATURE_SET_COLUMNS",
    "MAX_EMG_CHANNELS",
    "MUSCLES",
    "MUSCLE_NAMES",
    "SCALE_UV",
    "DifficultyPreset",
    "EMGFilter",
    "EMGSignal",
    "Feature",
    "FilterDesign",
    "Muscle",
    "Segment",
    "SegmentEvent",
    "Segmenter",
    "SubjectModel",
    "calibrate_rest_threshold",
    "calibrate_threshold",
    "clip_for_unit",
    "design_emg_filter",
    "feature_names",
    "feature_set_names",
    "filter_emg",
    "moving_rms",
    "parse_feature_set",
    "rest_runs",
    "segment",
    "segment_feature_set",
    "segment_features",
    "segment_sum",
    "sum_counts",
    "synthesize_emg",
    "window_feature_set",
    "window_features",
    "window_starts",
]

__getattr__, __dir__ = attach(__name__, __file__)
