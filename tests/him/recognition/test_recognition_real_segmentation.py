"""Segmenting the real Myo recordings (raw counts, cue-based labels) with the library's defaults, and the
online recogniser's clip for a replayed recording of unknown unit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from him.data import list_myo_recordings, load_myo_recording
from him.emg.envelope import REST_CLIP, calibrate_threshold
from him.emg.filters import filter_emg
from him.emg.segmentation_eval import evaluate_cued_segmentation
from him.recognition.recognizer import Recognizer
from him.recognition.trials import segment_recording, trials_from_recording
from him.stream import OnlineRecognizer, ReplaySource


def _pooled(paths: list[Path]) -> tuple[float, float]:
    det = blocks = false = rest = 0
    for p in paths:
        rec = load_myo_recording(p)
        s = evaluate_cued_segmentation(segment_recording(rec), rec.emg_label, rec.fs)
        det, blocks = det + s.n_detected, blocks + s.n_blocks
        false, rest = false + s.false_rest_samples, rest + s.rest_samples
    return det / blocks, false / rest


@pytest.mark.real_data
def test_defaults_detect_the_gestures_of_a_few_myo_recordings(real_data_dir: Path):
    root = real_data_dir / "myo_readings_wrist"
    paths = [root / "right_hand" / f"{p}-1.npz" for p in ("12345", "45612", "21547", "78945", "54321")]
    if not all(p.is_file() for p in paths):
        pytest.skip("Myo recordings of the cross-session participants not found")
    detection, false_rest = _pooled(paths)
    assert detection >= 0.90, f"detected {100 * detection:.1f} % of the cued gestures"
    assert false_rest <= 0.03, f"{100 * false_rest:.2f} % of the rest under false segments"


@pytest.mark.real_data
@pytest.mark.slow
def test_defaults_meet_the_targets_on_every_myo_recording(real_data_dir: Path):
    files = list_myo_recordings(real_data_dir / "myo_readings_wrist")
    assert len(files) >= 40
    detection, false_rest = _pooled([f.path for f in files])
    assert detection >= 0.90, f"detected {100 * detection:.1f} % of the cued gestures"
    assert false_rest <= 0.03, f"{100 * false_rest:.2f} % of the rest under false segments"


@pytest.mark.real_data
def test_online_recognizer_takes_the_rest_clip_for_a_replayed_recording_in_counts(real_data_dir: Path):
    path = real_data_dir / "myo_readings_wrist" / "right_hand" / "12345-1.npz"
    if not path.is_file():
        pytest.skip(f"Myo recording {path} not found")
    rec = load_myo_recording(path)
    ts = trials_from_recording(rec)
    model = Recognizer(modality="semg", mode="window").fit(ts.trials[::3], ts.labels[::3])
    online = OnlineRecognizer(model)
    list(online.run(ReplaySource(rec, realtime=False, stop_s=4.0)))
    first = filter_emg(rec.emg_uV()[:600], rec.fs, (20.0, None), notch_hz=None)
    want = calibrate_threshold(first, rec.fs, clip_uV=REST_CLIP)
    online.check_source(ReplaySource(rec, realtime=False))
    for chunk in ReplaySource(rec, realtime=False, stop_s=3.5):
        online.update(chunk)
    assert online.threshold_uV_ == pytest.approx(want)
    assert want < 0.5 * 30.0 * np.sqrt(8)  # the paper's µV clip would have raised it above twice that
