"""The recording protocol of a synthetic data set: subjects × motions × repetitions with rest.

The paper's protocol (Section 3.3): ten subjects perform the ten motions ten times each with 5 s of
relaxation between motions; sEMG at 4 kHz, Kinect at 30 fps with two colour + depth images kept per
trial. :data:`PRESETS` holds it as ``paper`` and a small ``mini`` for tests and the quick start.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from him._validation import check_positive, format_choices
from him.errors import InvalidInputError
from him.motions import MOTIONS, get_motion

__all__ = ["FRAME_MODES", "PRESETS", "Protocol", "TrialPlan", "get_preset"]

FRAME_MODES = ("key", "all")


@dataclass(frozen=True)
class TrialPlan:
    """One trial of a session: what is performed when (seconds on the EMG clock)."""

    index: int
    motion: int
    repetition: int
    start_s: float
    amplitude: float
    speed: float
    wrist_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wrist_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Protocol:
    """How one data set is recorded.

    Attributes:
        name: preset name (stored in the manifest).
        n_subjects: number of simulated subjects.
        repetitions: repetitions of each motion per subject.
        motions: motion ids performed, in order (all repetitions of one motion, then the next).
        rest_s: relaxation between consecutive trials, seconds.
        lead_in_s: rest before the first trial, seconds (the 3 s sample that calibrates the
            segmentation threshold of Eq. 12).
        frames: ``"key"`` keeps ``key_frames`` Kinect frames per trial, ``"all"`` every frame at ``fps``
            during trials.
        key_frames: Kinect frames kept per trial in ``"key"`` mode (the paper kept 2).
        fps: Kinect frame rate, Hz.
        control_hz: IK control rate of the demonstrator, Hz (also the rate of the stored joints).
        emg_fs: sEMG sampling rate, Hz.
        difficulty: preset of :mod:`him.emg.subject` for the subjects' sEMG.
        amplitude_jitter, speed_jitter: standard deviation of the per-repetition amplitude and speed
            factors (1.0 nominal), clipped to ±2.5 σ.
        style_sd: standard deviation of a subject's own amplitude and speed bias (how large and how
            fast this person performs the motions), added to every repetition's factor.
        wrist_pos_sd_m, wrist_rot_sd_deg: standard deviation of where a subject holds the hand
            (offset of the palm frame in the world) and how (rotation about the palm axes:
            pronation–supination, flexion–extension, radial–ulnar deviation), per subject.
        trial_wrist_pos_sd_m, trial_wrist_rot_sd_deg: the same, drawn again for every trial.
        camera_pos_sd_m, camera_rot_sd_deg: standard deviation of where the subject's Kinect stands
            (offset of the camera in the world) and how it is aimed (rotation about the camera axes),
            per subject: people put a Kinect on their desk roughly, not on a mark.
        store_rgb: keep the colour crops beside the depth crops.
        crop_size: side of the square Kinect crop centred on the palm, pixels (the paper: 200).
    """

    name: str
    n_subjects: int
    repetitions: int
    motions: tuple[int, ...] = tuple(m.id for m in MOTIONS)
    rest_s: float = 5.0
    lead_in_s: float = 3.0
    frames: str = "key"
    key_frames: int = 2
    fps: float = 30.0
    control_hz: float = 100.0
    emg_fs: float = 4000.0
    difficulty: str = "default"
    amplitude_jitter: float = 0.1
    speed_jitter: float = 0.1
    style_sd: float = 0.08
    wrist_pos_sd_m: float = 0.01
    wrist_rot_sd_deg: float = 8.0
    trial_wrist_pos_sd_m: float = 0.003
    trial_wrist_rot_sd_deg: float = 2.5
    camera_pos_sd_m: float = 0.02
    camera_rot_sd_deg: float = 2.0
    store_rgb: bool = True
    crop_size: int = 200

    def __post_init__(self) -> None:
        for name in ("n_subjects", "repetitions", "key_frames", "crop_size"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidInputError(f"{name} must be a positive integer, got {v!r}")
        for name in ("rest_s", "lead_in_s", "fps", "control_hz", "emg_fs"):
            check_positive(getattr(self, name), name)
        for name, hi in (
            ("amplitude_jitter", 0.3),
            ("speed_jitter", 0.3),
            ("style_sd", 0.3),
            ("wrist_pos_sd_m", 0.05),
            ("wrist_rot_sd_deg", 20.0),
            ("trial_wrist_pos_sd_m", 0.05),
            ("trial_wrist_rot_sd_deg", 20.0),
            ("camera_pos_sd_m", 0.1),
            ("camera_rot_sd_deg", 10.0),
        ):
            v = getattr(self, name)
            if not 0 <= v <= hi:
                raise InvalidInputError(f"{name} must be within 0–{hi}, got {v!r}")
        if self.frames not in FRAME_MODES:
            raise InvalidInputError(
                f"unknown frames mode {self.frames!r}; expected one of: {format_choices(FRAME_MODES)}"
            )
        if not self.motions:
            raise InvalidInputError("a protocol needs at least one motion")
        object.__setattr__(self, "motions", tuple(get_motion(m).id for m in self.motions))

    def replace(self, **changes: object) -> Protocol:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, object]:
        """JSON-able fields, for manifests and HDF5 root attributes."""
        d = dataclasses.asdict(self)
        d["motions"] = list(self.motions)
        return d


PRESETS: dict[str, Protocol] = {
    "paper": Protocol("paper", n_subjects=10, repetitions=10, rest_s=5.0),
    "mini": Protocol("mini", n_subjects=2, repetitions=2, rest_s=1.0),
}
"""``paper``: 10 subjects × 10 motions × 10 repetitions, 5 s rest; ``mini``: 2 × 10 × 2, 1 s rest."""


def get_preset(name: str) -> Protocol:
    """The protocol preset ``name``; an unknown name raises listing the valid ones."""
    try:
        return PRESETS[name]
    except KeyError:
        raise InvalidInputError(
            f"unknown preset {name!r}; expected one of: {format_choices(PRESETS)}"
        ) from None
