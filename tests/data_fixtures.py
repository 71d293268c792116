"""A small recording shared by the tests of him.data (model, HDF5 files, data sets)."""

from __future__ import annotations

import numpy as np

from him.data import Recording, make_trials
from him.depth.camera import KINECT_V1
from him.joints import CANONICAL_JOINTS

__all__ = ["make_recording"]


def make_recording(
    subject_id: int = 3, *, frames: bool = True, joints: bool = True, seed: int = 0
) -> Recording:
    """A small recording: 4 ch, 1000 Hz, 2 s, two trials, 5 frames of 12 × 10, 20 joints at 100 Hz."""
    rng = np.random.default_rng(seed)
    n, c = 2000, 4
    label = np.full(n, -1, np.int16)
    trial = np.full(n, -1, np.int16)
    label[200:700], trial[200:700] = 4, 0
    label[1200:1800], trial[1200:1800] = 7, 1
    kw: dict = {}
    if frames:
        m = 5
        kw.update(
            depth=rng.integers(0, 4000, (m, 12, 10)).astype(np.uint16),
            rgb=rng.integers(0, 256, (m, 12, 10, 3)).astype(np.uint8),
            frame_t=np.array([0.1, 0.4, 0.5, 1.3, 1.5]),
            frame_trial=np.array([-1, 0, 0, 1, 1], np.int16),
            crop_origin=rng.integers(-5, 400, (m, 2)).astype(np.int32),
            intrinsics=KINECT_V1,
        )
    if joints:
        kw.update(
            joints=rng.normal(0, 0.3, (200, 20)).astype(np.float32),
            joint_names=CANONICAL_JOINTS,
            joints_fs=100.0,
        )
    return Recording(
        subject_id=subject_id,
        fs=1000.0,
        emg=rng.integers(-3000, 3000, (n, c)).astype(np.int16),
        scale_uV=0.05,
        emg_label=label,
        emg_trial=trial,
        trials=make_trials([200, 1200], [700, 1800], [4, 7], [0, 0]),
        attrs={
            "generator_version": "0.1.0",
            "seed": 42,
            "protocol": "paper",
            "subject_model": {"mvc_uV": [120.5, 80.0], "fat_mm": 3.2, "name": "s03"},
            "flag": True,
            "nothing": None,
            "gain": 2.5,
        },
        **kw,
    )
