"""Scoring against cue-based labels (him.emg.segmentation_eval.evaluate_cued_segmentation), by hand."""

from __future__ import annotations

import numpy as np
import pytest

from him.emg.segmentation_eval import evaluate_cued_segmentation
from him.errors import InvalidInputError

FS = 10.0  # lag 0.5 s = 5 samples, overlap 0.5 s = 5 samples


def _labels() -> np.ndarray:
    lab = np.full(100, -1)
    lab[10:30], lab[50:70] = 1, 2  # two gesture blocks, extended to [10, 35) and [50, 75)
    return lab


def test_cued_scoring_by_hand():
    segments = [(13, 30), (31, 34), (40, 44), (72, 80), (85, 90)]
    s = evaluate_cued_segmentation(segments, _labels(), FS)
    # block 1 is detected by (13, 30); (31, 34) overlaps it too, but is neither false nor a detection;
    # (72, 80) overlaps block 2 (extended to 75) by only 3 samples: not a detection, not false either
    assert (s.n_blocks, s.n_segments, s.n_detected, s.n_false, s.n_merged) == (2, 5, 1, 2, 0)
    assert s.detection_rate == 0.5
    assert s.rest_samples == 60 and s.false_rest_samples == 4 + 5
    assert s.false_rest_fraction == pytest.approx(9 / 60)
    # rest outside the extended blocks: 100 − 25 − 25 = 50 samples; under segments 40–44, 75–80, 85–90
    assert s.busy_rest_fraction == pytest.approx((4 + 5 + 5) / 50)


def test_a_segment_spanning_two_blocks_detects_one():
    s = evaluate_cued_segmentation([(12, 68)], _labels(), FS)
    assert (s.n_detected, s.n_merged, s.n_false) == (1, 1, 0)
    s = evaluate_cued_segmentation([(12, 68)], _labels(), FS, lag_s=0.0, min_overlap_s=2.0)
    assert s.n_detected == 0  # overlaps of 18 samples, fewer than 20


def test_cued_scoring_checks_its_arguments():
    with pytest.raises(InvalidInputError, match="lag_s"):
        evaluate_cued_segmentation([], _labels(), FS, lag_s=-1.0)
    with pytest.raises(InvalidInputError, match=r"segments\[0\] is \[5, 200\)"):
        evaluate_cued_segmentation([(5, 200)], _labels(), FS)
    empty = evaluate_cued_segmentation([], np.full(10, -1), FS)
    assert np.isnan(empty.detection_rate) and empty.false_rest_fraction == 0.0
