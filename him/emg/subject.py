"""One subject's sEMG parameters (:class:`SubjectModel`) and the difficulty presets they are drawn from.

Difficulty presets (spreads between subjects; "sd" is a standard deviation, "log-sd" that of the
natural logarithm, a range ``a–b`` is uniform):

========================  ===========  ===========  =============  =========================================
parameter                 easy         default      hard           meaning
========================  ===========  ===========  =============  =========================================
ring_rotation_sd_deg      5            15           30             ring placement about the forearm axis
muscle_angle_sd_deg       2            5            8              anatomy: muscle position in the ring
channel_gain_log_sd       0.10         0.20         0.30           electrode contact per channel
muscle_gain_log_sd        0.15         0.30         0.40           muscle size / strength per muscle
fat_mm                    2–4          2–7          2–10           skin + fat layer (blurs and attenuates)
spectral_scale            0.95–1.05    0.88–1.12    0.87–1.15      conduction velocity (shifts the spectrum)
effort_scale              0.9–1.1      0.8–1.25     0.65–1.5       activation per unit of kinematic demand
co_contraction            0.10–0.20    0.15–0.35    0.25–0.50      antagonist share of the agonist's demand
tone                      1.0e-3       1.0–1.7e-3   1.3–1.8e-3     baseline activation, fraction of MVC
repetition_variability    0.10         0.22         0.32           log-sd of per-repetition muscle gains
thermal_noise_uV          1.8–2.2      1.6–2.5      2.0–3.0        amplifier + electrode noise (in band), µV
mains_uV                  0.3–1.0      0.5–2.5      1.0–3.0        mean 50 Hz amplitude per channel, µV
wander_uV                 0.5–1.0      1.0–2.0      1.5–3.0        slow baseline wander amplitude, µV
length_constant_log_sd    0.05         0.10         0.15           volume conductor's length constant λ
motion_artefact_uV        10–25        25–50        40–80          motion artefact, µV per (activation/s)
spike_rate_hz             0.003        0.006        0.015          contact spikes per channel per second
spike_uV                  100          150          250            median contact-spike offset, µV
========================  ===========  ===========  =============  =========================================

The electrodes are bipolar pairs :data:`him.emg.electrodes.INTER_ELECTRODE_MM` apart for every subject;
λ is log-normal about :data:`him.emg.electrodes.LENGTH_CONSTANT_MM` (tissue conductivity, fat and
muscle anatomy differ between people). Artefacts and their rates: :mod:`him.emg.artefacts`.

All subjects share the maximal source amplitude (:data:`EMG_MVC_UV`, µV rms of a muscle at full
activation under an electrode before the ring gain) up to their muscle gains.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from him._validation import MAX_EMG_CHANNELS, format_choices
from him.emg.electrodes import INTER_ELECTRODE_MM, LENGTH_CONSTANT_MM
from him.emg.muscles import MUSCLES
from him.errors import InvalidInputError

__all__ = ["DIFFICULTY_PRESETS", "EMG_MVC_UV", "DifficultyPreset", "SubjectModel"]

EMG_MVC_UV = 2700.0
"""Source amplitude of a muscle at full activation, µV rms (before ring gain and muscle gain).

With the bipolar pick-up of :mod:`him.emg.electrodes` (gain 0.6 right over a superficial muscle) a
muscle at MVC gives about 1.6 mV rms on the channel over it, and a channel carries 20–100 µV rms
during the in-hand motions (tens of µV, as forearm recordings of fine finger movements do)."""

Range = tuple[float, float]


@dataclass(frozen=True)
class DifficultyPreset:
    """Spreads from which :meth:`SubjectModel.sample` draws a subject (see the module table)."""

    ring_rotation_sd_deg: float
    muscle_angle_sd_deg: float
    channel_gain_log_sd: float
    muscle_gain_log_sd: float
    fat_mm: Range
    spectral_scale: Range
    effort_scale: Range
    co_contraction: Range
    tone: Range
    repetition_variability: float
    thermal_noise_uV: Range
    mains_uV: Range
    wander_uV: Range
    length_constant_log_sd: float
    motion_artefact_uV: Range
    spike_rate_hz: float
    spike_uV: float


DIFFICULTY_PRESETS: dict[str, DifficultyPreset] = {
    "easy": DifficultyPreset(
        ring_rotation_sd_deg=5,
        muscle_angle_sd_deg=2,
        channel_gain_log_sd=0.10,
        muscle_gain_log_sd=0.15,
        fat_mm=(2, 4),
        spectral_scale=(0.95, 1.05),
        effort_scale=(0.9, 1.1),
        co_contraction=(0.10, 0.20),
        tone=(0.001, 0.001),
        repetition_variability=0.10,
        thermal_noise_uV=(1.8, 2.2),
        mains_uV=(0.3, 1.0),
        wander_uV=(0.5, 1.0),
        length_constant_log_sd=0.05,
        motion_artefact_uV=(10, 25),
        spike_rate_hz=0.003,
        spike_uV=100,
    ),
    "default": DifficultyPreset(
        ring_rotation_sd_deg=15,
        muscle_angle_sd_deg=5,
        channel_gain_log_sd=0.20,
        muscle_gain_log_sd=0.30,
        fat_mm=(2, 7),
        spectral_scale=(0.88, 1.12),
        effort_scale=(0.8, 1.25),
        co_contraction=(0.15, 0.35),
        tone=(0.001, 0.0017),
        repetition_variability=0.22,
        thermal_noise_uV=(1.6, 2.5),
        mains_uV=(0.5, 2.5),
        wander_uV=(1.0, 2.0),
        length_constant_log_sd=0.10,
        motion_artefact_uV=(25, 50),
        spike_rate_hz=0.006,
        spike_uV=150,
    ),
    "hard": DifficultyPreset(
        ring_rotation_sd_deg=30,
        muscle_angle_sd_deg=8,
        channel_gain_log_sd=0.30,
        muscle_gain_log_sd=0.40,
        fat_mm=(2, 10),
        spectral_scale=(0.87, 1.15),
        effort_scale=(0.65, 1.5),
        co_contraction=(0.25, 0.50),
        tone=(0.0013, 0.0018),
        repetition_variability=0.32,
        thermal_noise_uV=(2.0, 3.0),
        mains_uV=(1.0, 3.0),
        wander_uV=(1.5, 3.0),
        length_constant_log_sd=0.15,
        motion_artefact_uV=(40, 80),
        spike_rate_hz=0.015,
        spike_uV=250,
    ),
}
"""The difficulty presets by name: ``"easy"``, ``"default"``, ``"hard"``."""

_TUPLE_FIELDS = (
    "channel_gains",
    "muscle_gains",
    "muscle_angle_offsets_rad",
    "muscle_spectral_shift",
    "mains_amplitudes_uV",
    "mains_phases_rad",
)
_POSITIVE_FIELDS = (
    "fat_mm",
    "spectral_scale",
    "effort_scale",
    "variability_time_s",
    "mains_hz",
    "inter_electrode_mm",
    "length_constant_mm",
)
_NON_NEGATIVE_FIELDS = (
    "co_contraction",
    "tone",
    "repetition_variability",
    "thermal_noise_uV",
    "wander_uV",
    "motion_artefact_uV",
    "spike_rate_hz",
    "spike_uV",
)


@dataclass(frozen=True)
class SubjectModel:
    """The sEMG-relevant parameters of one subject and electrode placement.

    Attributes:
        subject_id: the subject's number (≥ 0).
        difficulty: the preset the parameters were drawn from (a key of :data:`DIFFICULTY_PRESETS`).
        n_channels: electrodes in the ring, 1–256 (the channel limit of :mod:`him.emg`).
        ring_rotation_rad: rotation of the ring about the forearm axis, radians (radial positive).
        channel_gains: (n_channels,) electrode contact gains, about 1.
        muscle_gains: (n_muscles,) muscle size/strength gains, about 1, in the order of
            :data:`him.emg.muscles.MUSCLES`.
        muscle_angle_offsets_rad: (n_muscles,) anatomical shifts of the muscle positions, radians.
        muscle_spectral_shift: (n_muscles,) in [0, 1]: 0 keeps the subject's base spectrum, 1 moves
            it to the upper band (small, fast motor units; superficial muscles higher).
        fat_mm: skin and fat thickness, mm.
        spectral_scale: factor on the base spectrum's corner frequencies (conduction velocity).
        effort_scale: factor on the demand from kinematics and torques.
        co_contraction: share of the antagonists' demand that a muscle also receives.
        tone: baseline activation, fraction of MVC.
        repetition_variability: log-sd of the per-repetition muscle gain perturbation.
        variability_time_s: correlation time of that perturbation within a long call, s.
        thermal_noise_uV: in-band amplifier and electrode noise, µV rms.
        mains_hz: mains frequency, Hz.
        mains_amplitudes_uV: (n_channels,) mains amplitude per channel, µV.
        mains_phases_rad: (n_channels,) mains phase per channel, radians.
        wander_uV: amplitude of the slow baseline wander, µV.
        inter_electrode_mm: distance between the two electrodes of each bipolar pair, mm (> 0).
        length_constant_mm: length constant λ of the volume conductor, mm (> 0).
        motion_artefact_uV: motion artefact per unit of activation per second under a pair, µV (≥ 0).
        spike_rate_hz: electrode-contact spikes per channel per second (≥ 0).
        spike_uV: median absolute offset of a contact spike, µV (≥ 0).
    """

    subject_id: int
    difficulty: str
    n_channels: int
    ring_rotation_rad: float
    channel_gains: tuple[float, ...]
    muscle_gains: tuple[float, ...]
    muscle_angle_offsets_rad: tuple[float, ...]
    muscle_spectral_shift: tuple[float, ...]
    fat_mm: float
    spectral_scale: float
    effort_scale: float
    co_contraction: float
    tone: float
    repetition_variability: float
    variability_time_s: float
    thermal_noise_uV: float
    mains_hz: float
    mains_amplitudes_uV: tuple[float, ...]
    mains_phases_rad: tuple[float, ...]
    wander_uV: float
    inter_electrode_mm: float
    length_constant_mm: float
    motion_artefact_uV: float
    spike_rate_hz: float
    spike_uV: float

    def __post_init__(self) -> None:
        _check_count(self.n_channels, "n_channels")
        for name in _TUPLE_FIELDS:
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        expected = {
            "channel_gains": self.n_channels,
            "mains_amplitudes_uV": self.n_channels,
            "mains_phases_rad": self.n_channels,
            "muscle_gains": len(MUSCLES),
            "muscle_angle_offsets_rad": len(MUSCLES),
            "muscle_spectral_shift": len(MUSCLES),
        }
        for name, n in expected.items():
            got = len(getattr(self, name))
            if got != n:
                raise InvalidInputError(f"SubjectModel.{name} has {got} values, expected {n}")
        for name in _POSITIVE_FIELDS:
            if not float(getattr(self, name)) > 0:
                raise InvalidInputError(f"SubjectModel.{name} must be > 0, got {getattr(self, name)!r}")
        for name in _NON_NEGATIVE_FIELDS:
            if not float(getattr(self, name)) >= 0:
                raise InvalidInputError(f"SubjectModel.{name} must be ≥ 0, got {getattr(self, name)!r}")
        for name in (*_POSITIVE_FIELDS, *_NON_NEGATIVE_FIELDS):
            if not np.isfinite(float(getattr(self, name))):
                raise InvalidInputError(f"SubjectModel.{name} must be finite, got {getattr(self, name)!r}")
        if min(self.channel_gains) <= 0 or min(self.muscle_gains) <= 0:
            raise InvalidInputError("SubjectModel channel_gains and muscle_gains must all be > 0")

    @classmethod
    def sample(
        cls,
        subject_id: int,
        seed: int | np.random.Generator,
        difficulty: str = "default",
        n_channels: int = 16,
    ) -> SubjectModel:
        """Draw a subject from a difficulty preset.

        Args:
            subject_id: the subject's number (≥ 0); with an integer ``seed`` the parameters depend on
                both, so subjects of one seed differ and the same (id, seed) gives the same subject.
            seed: an integer seed, or a generator to draw from (advanced by the call).
            difficulty: a key of :data:`DIFFICULTY_PRESETS`.
            n_channels: electrodes in the ring (an int in 1–256, the channel limit of :mod:`him.emg`).

        Raises:
            InvalidInputError: for an unknown difficulty, a negative or non-integer subject id, or an
                ``n_channels`` that is not a positive int.
        """
        _check_count(n_channels, "n_channels")
        if isinstance(subject_id, bool) or not isinstance(subject_id, (int, np.integer)) or subject_id < 0:
            raise InvalidInputError(f"subject_id must be an int ≥ 0, got {subject_id!r}")
        if difficulty not in DIFFICULTY_PRESETS:
            raise InvalidInputError(
                f"unknown difficulty {difficulty!r}; expected one of: {format_choices(DIFFICULTY_PRESETS)}"
            )
        if isinstance(seed, np.random.Generator):
            rng = seed
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0:
            rng = np.random.default_rng([int(seed), int(subject_id)])
        else:
            raise InvalidInputError(f"seed must be an int ≥ 0 or a numpy Generator, got {seed!r}")
        p = DIFFICULTY_PRESETS[difficulty]
        n_m = len(MUSCLES)
        depth = np.array([m.depth_mm for m in MUSCLES])
        superficial = np.clip((18.0 - depth) / 13.0, 0.0, 1.0)  # 1 at 5 mm, 0 at 18 mm
        shift = np.clip(0.25 + 0.5 * superficial + rng.normal(0.0, 0.15, n_m), 0.0, 1.0)

        def u(r: Range) -> float:
            return float(rng.uniform(r[0], r[1]))

        return cls(
            subject_id=int(subject_id),
            difficulty=difficulty,
            n_channels=int(n_channels),
            ring_rotation_rad=float(np.deg2rad(rng.normal(0.0, p.ring_rotation_sd_deg))),
            channel_gains=tuple(np.exp(rng.normal(0.0, p.channel_gain_log_sd, n_channels))),
            muscle_gains=tuple(np.exp(rng.normal(0.0, p.muscle_gain_log_sd, n_m))),
            muscle_angle_offsets_rad=tuple(np.deg2rad(rng.normal(0.0, p.muscle_angle_sd_deg, n_m))),
            muscle_spectral_shift=tuple(shift),
            fat_mm=u(p.fat_mm),
            spectral_scale=u(p.spectral_scale),
            effort_scale=u(p.effort_scale),
            co_contraction=u(p.co_contraction),
            tone=u(p.tone),
            repetition_variability=float(p.repetition_variability),
            variability_time_s=3.0,
            thermal_noise_uV=u(p.thermal_noise_uV),
            mains_hz=50.0,
            mains_amplitudes_uV=tuple(u(p.mains_uV) * rng.uniform(0.3, 1.7, n_channels)),
            mains_phases_rad=tuple(rng.uniform(0.0, 2.0 * np.pi, n_channels)),
            wander_uV=u(p.wander_uV),
            inter_electrode_mm=INTER_ELECTRODE_MM,
            length_constant_mm=float(LENGTH_CONSTANT_MM * np.exp(rng.normal(0.0, p.length_constant_log_sd))),
            motion_artefact_uV=u(p.motion_artefact_uV),
            spike_rate_hz=float(p.spike_rate_hz),
            spike_uV=float(p.spike_uV),
        )

    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain ints, floats, strings and lists (JSON and HDF5-attribute friendly)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = [float(x) for x in v] if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SubjectModel:
        """Rebuild a subject from :meth:`to_dict` output (lists or arrays for the per-item fields).

        Raises:
            InvalidInputError: for missing or unknown keys, or values that fail the checks.
        """
        names = [f.name for f in dataclasses.fields(cls)]
        missing = [n for n in names if n not in d]
        unknown = [k for k in d if k not in names]
        if missing or unknown:
            raise InvalidInputError(
                f"SubjectModel.from_dict: missing key(s) [{format_choices(missing)}], unknown key(s) "
                f"[{format_choices(unknown)}]; expected exactly: {format_choices(names)}"
            )
        kw: dict[str, Any] = {}
        for n in names:
            v = d[n]
            if n in _TUPLE_FIELDS:
                kw[n] = tuple(float(x) for x in np.asarray(v, dtype=np.float64).ravel())
            elif n == "difficulty":
                kw[n] = v.decode() if isinstance(v, bytes) else str(v)
            elif n in ("subject_id", "n_channels"):
                kw[n] = int(v)
            else:
                kw[n] = float(v)
        return cls(**kw)


def _check_count(n: object, name: str) -> None:
    """Raise unless ``n`` is an int in 1–:data:`him._validation.MAX_EMG_CHANNELS` (bools excluded)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n <= 0:
        raise InvalidInputError(f"{name} must be a positive int, got {n!r}")
    if n > MAX_EMG_CHANNELS:
        raise InvalidInputError(
            f"{name} must be at most {MAX_EMG_CHANNELS} (the largest high-density grids), got {n!r}"
        )
