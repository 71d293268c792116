"""Synthetic 16-channel surface EMG from a demonstrator's joint trajectory (Delsys Trigno-like).

The generator, step by step:

1. **Demand** per muscle (:func:`muscle_demand`): the joint effort of :func:`him.emg.muscles.joint_effort`
   (posture beyond a dead band, velocity with antagonist braking, torques when given) weighted by each
   muscle's joint actions, plus the subject's co-contraction share of the antagonist effort, wrist
   stabilisation coupled to the summed finger effort, and baseline tone; clipped to [0, 1] of MVC.
2. **Activation** (:func:`activation_dynamics`): first-order dynamics with a 15 ms activation and a
   50 ms deactivation time constant, exact for demand held between joint samples. The demand is read
   ``emd_s`` ahead of the kinematics (the electromechanical delay, 50 ms by default: muscle
   activity precedes the movement it causes, as in real recordings).
3. **Repetition variability**: each muscle's gain is multiplied by ``exp(σ z(t))``, with ``z`` a
   unit-variance Ornstein–Uhlenbeck process (correlation time ``variability_time_s``) started from its
   stationary law, so a call as short as one trial sees a fresh random gain per muscle and a long
   recording drifts from repetition to repetition. σ is :attr:`SubjectModel.repetition_variability`.
4. **Sources**: per muscle, white noise shaped by the classic sEMG spectrum
   ``H(s) = ωh² s / ((s + ωl)(s + ωh)²)`` (40 and 130 Hz corners, scaled by the subject's
   ``spectral_scale`` and by 0.88–1.15 per muscle; median frequency about 65–115 Hz), normalised to unit
   variance and amplitude-modulated by ``EMG_MVC_UV × muscle gain × activation``. The white noise is
   uniform (cheaper to draw than normal); the shaping filter sums tens of samples, so the sources are
   Gaussian by the central limit theorem.
5. **Volume conduction to bipolar electrodes** (:func:`him.emg.muscles.ring_gains`, physics in
   :mod:`him.emg.electrodes`): each channel is a bipolar pair whose gain for a muscle falls with the
   distance through the tissue (length constant λ per subject, inter-electrode distance ``d``), so
   crosstalk follows from the geometry; times per-channel contact gains. Thermal noise, motion
   artefacts and electrode-contact spikes (:mod:`him.emg.artefacts`) are added and the sum passes the
   sensor's 20–450 Hz band-pass (2nd-order Butterworth), then 50 Hz mains (per-channel amplitude and
   phase) and slow baseline wander (three sinusoids, 0.05–0.5 Hz).
6. **Quantisation** to int16 counts of :data:`SCALE_UV` µV (±11 mV range, 16 bit), with clipping.

Everything random comes from the caller's :class:`numpy.random.Generator`, in a fixed order and in
fixed-size blocks, so a seed gives the same signal bit for bit. Work is done in float32 blocks of
:data:`BLOCK_SAMPLES` samples with filter states carried across blocks, so memory stays flat for long
recordings.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy import signal

from him._validation import check_sampling_rate
from him.emg import synth_kernels
from him.emg.artefacts import add_contact_spikes, contact_spikes, motion_artefact
from him.emg.electrodes import REFERENCE_GAIN
from him.emg.muscles import MUSCLES, action_matrices, joint_effort, ring_gains
from him.emg.subject import EMG_MVC_UV, SubjectModel
from him.errors import InvalidInputError
from him.joints import validate_joint_trajectory

__all__ = [
    "ELECTROMECHANICAL_DELAY_S",
    "MIN_FS",
    "SCALE_UV",
    "EMGSignal",
    "activation_dynamics",
    "muscle_demand",
    "synthesize_emg",
]

logger = logging.getLogger(__name__)

RANGE_UV = 11_000.0
"""Input range of the sensor, ± µV."""
SCALE_UV = 2.0 * RANGE_UV / 65536.0
"""µV per count of the 16-bit converter (≈ 0.336)."""
MIN_FS = 1000.0
"""Lowest EMG sampling rate accepted, Hz (the 20–450 Hz sensor band needs it)."""
BLOCK_SAMPLES = 32768
"""EMG samples generated per block."""
ELECTROMECHANICAL_DELAY_S = 0.05
"""Default lead of muscle activity over the movement it causes, s (typically 30–100 ms)."""
TAU_ACTIVATION_S = 0.015
TAU_DEACTIVATION_S = 0.050
_F_LOW_HZ, _F_HIGH_HZ = 40.0, 130.0
_N_WANDER = 3


class EMGSignal(NamedTuple):
    """A synthetic recording.

    Attributes:
        counts: (n, n_channels) int16 converter counts; ``counts * scale_uV`` is µV.
        scale_uV: µV per count.
        fs: EMG sampling rate, Hz; ``n = round(k * fs / fs_joints)``.
        activation: (k, n_muscles) float32 muscle activation in [0, 1] at the joint rate, including
            the repetition variability (columns in the order of :data:`him.emg.muscles.MUSCLES`).
        fs_activation: sampling rate of ``activation`` (the joint rate), Hz.
    """

    counts: np.ndarray
    scale_uV: float
    fs: float
    activation: np.ndarray
    fs_activation: float

    @property
    def uV(self) -> np.ndarray:
        """(n, n_channels) float32 signal in µV."""
        return self.counts.astype(np.float32) * np.float32(self.scale_uV)


def muscle_demand(
    q: np.ndarray, fs_joints: float, subject: SubjectModel, torques: np.ndarray | None = None
) -> np.ndarray:
    """Neural demand of each muscle, fraction of MVC.

    Args:
        q: (k, 20) float64 joint angles in radians, canonical order.
        fs_joints: rate of ``q``, Hz.
        subject: supplies effort scale, co-contraction and tone.
        torques: optional (k, 20) joint torques, N·m, canonical order.

    Returns:
        (k, n_muscles) float64 in [0, 1].
    """
    flex_e, ext_e = joint_effort(q, fs_joints, torques)
    a_flex, a_ext, stab = _actions()
    agonist = flex_e @ a_flex.T + ext_e @ a_ext.T
    antagonist = ext_e @ a_flex.T + flex_e @ a_ext.T
    finger_effort = np.stack([flex_e.sum(axis=1), ext_e.sum(axis=1)], axis=1) / 5.0  # per finger
    drive = agonist + subject.co_contraction * antagonist + finger_effort @ stab.T
    return np.clip(subject.tone + subject.effort_scale * drive, 0.0, 1.0)


def activation_dynamics(
    demand: np.ndarray,
    fs: float,
    tau_activation_s: float = TAU_ACTIVATION_S,
    tau_deactivation_s: float = TAU_DEACTIVATION_S,
) -> np.ndarray:
    """First-order activation dynamics, faster rising than falling.

    ``a`` moves towards the demand ``u`` held over each sample with time constant ``tau_activation_s``
    when ``u > a`` and ``tau_deactivation_s`` otherwise; it starts at rest equilibrium, ``a[0] = u[0]``.

    Args:
        demand: (k, n_muscles) demand in [0, 1].
        fs: its sampling rate, Hz.

    Returns:
        (k, n_muscles) float64 activation.
    """
    dt = 1.0 / fs
    c_up = 1.0 - np.exp(-dt / tau_activation_s)
    c_down = 1.0 - np.exp(-dt / tau_deactivation_s)
    u = np.asarray(demand, dtype=np.float64)
    a = np.empty_like(u)
    state = u[0].copy()
    kern = synth_kernels.compiled()
    if kern is not None and u.ndim == 2:
        kern.activation_loop(np.ascontiguousarray(u), float(c_up), float(c_down), a)
        return a
    for i in range(u.shape[0]):
        d = u[i] - state
        state += d * np.where(d > 0.0, c_up, c_down)
        a[i] = state
    return a


def synthesize_emg(
    joints: npt.ArrayLike,
    joint_names: Sequence[str],
    fs_joints: float,
    subject: SubjectModel,
    *,
    rng: np.random.Generator,
    fs: float = 4000.0,
    torques: npt.ArrayLike | None = None,
    emd_s: float = ELECTROMECHANICAL_DELAY_S,
) -> EMGSignal:
    """Generate sEMG for a joint trajectory.

    Args:
        joints: (k, 20) joint angles, radians, columns named by ``joint_names`` (all canonical joints).
        joint_names: the 20 canonical joint names, any order.
        fs_joints: rate of ``joints``, Hz (1 Hz – 1 MHz).
        subject: the subject and electrode placement.
        rng: the only source of randomness.
        fs: EMG sampling rate, Hz (:data:`MIN_FS` – 1 MHz).
        torques: optional (k, 20) joint torques, N·m, same columns as ``joints``; they add to the
            demand derived from the kinematics.
        emd_s: electromechanical delay, s (≥ 0): the activation leads the kinematics by this much.

    Returns:
        The :class:`EMGSignal`, ``round(k * fs / fs_joints)`` samples × ``subject.n_channels``.

    Raises:
        InvalidInputError: wrong shape, missing, unknown or duplicate joint names, non-finite values
            (in ``joints`` or ``torques``), ``fs`` or ``fs_joints`` outside 1 Hz – 1 MHz, ``fs`` below
            :data:`MIN_FS`, ``rng`` not a Generator, or a trajectory shorter than one EMG sample.
    """
    fs_joints = check_sampling_rate(fs_joints, "fs_joints")
    fs = check_sampling_rate(fs)
    if fs < MIN_FS:
        raise InvalidInputError(f"fs must be ≥ {MIN_FS:g} Hz for the 20–450 Hz sEMG band, got {fs:g}")
    if not isinstance(rng, np.random.Generator):
        raise InvalidInputError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if not isinstance(subject, SubjectModel):
        raise InvalidInputError(f"subject must be a SubjectModel, got {type(subject).__name__}")
    q, _ = validate_joint_trajectory(joints, joint_names)
    tau = None
    if torques is not None:
        try:
            tau, _ = validate_joint_trajectory(torques, joint_names)
        except InvalidInputError as e:
            raise InvalidInputError(f"torques: {e}") from None
        if tau.shape[0] != q.shape[0]:
            raise InvalidInputError(f"torques have {tau.shape[0]} samples but joints have {q.shape[0]}")
    k = q.shape[0]
    n = round(k * fs / fs_joints)
    if n < 1:
        raise InvalidInputError(
            f"a trajectory of {k} samples at {fs_joints:g} Hz is shorter than one EMG sample at {fs:g} Hz"
        )

    if not (np.isfinite(emd_s) and 0.0 <= emd_s <= 1.0):
        raise InvalidInputError(f"emd_s must be within 0–1 s, got {emd_s!r}")
    demand = muscle_demand(q, fs_joints, subject, tau)
    lead = round(emd_s * fs_joints)
    if lead:
        demand = np.concatenate([demand[lead:], np.repeat(demand[-1:], min(lead, k), axis=0)])[:k]
    act = activation_dynamics(demand, fs_joints)
    rho = np.exp(-1.0 / (fs_joints * subject.variability_time_s))
    z0 = rng.standard_normal(len(MUSCLES))
    z, _ = signal.lfilter(
        [np.sqrt(1.0 - rho**2)],
        [1.0, -rho],
        rng.standard_normal((k, len(MUSCLES))),
        axis=0,
        zi=(rho * z0)[None, :],
    )
    act = np.clip(act * np.exp(subject.repetition_variability * z), 0.0, 1.0).astype(np.float32)
    amp = act * (EMG_MVC_UV * np.asarray(subject.muscle_gains, dtype=np.float32))

    counts = _render(act, amp, fs_joints, n, fs, subject, rng)
    clipped = int(np.count_nonzero((counts == 32767) | (counts == -32768)))
    if clipped:
        logger.warning("%d samples clipped at the ±%g µV range", clipped, RANGE_UV)
    return EMGSignal(counts, SCALE_UV, fs, act, fs_joints)


def _render(
    act: np.ndarray,
    amp: np.ndarray,
    fs_joints: float,
    n: int,
    fs: float,
    subject: SubjectModel,
    rng: np.random.Generator,
) -> np.ndarray:
    """Sources, conduction, artefacts, noise and quantisation: (n, n_channels) int16.

    ``act`` is the (k, M) activation and ``amp`` the (k, M) source amplitude in µV, at the joint rate.
    """
    n_m, n_c = amp.shape[1], subject.n_channels
    gains = _subject_gains(subject)
    mix = (gains * np.asarray(subject.channel_gains)[:, None]).astype(np.float32)
    scales = subject.spectral_scale * (0.88 + 0.27 * np.asarray(subject.muscle_spectral_shift))
    shapers = _shapers(fs, tuple(round(float(s), 3) for s in scales))
    zi_src = np.zeros((n_m, shapers.shape[1], 2), dtype=np.float32)
    band, band_gain = _sensor_band(fs)
    zi_band = np.zeros((band.shape[0], n_c, 2), dtype=np.float32)
    thermal_sd = np.float32(np.sqrt(12.0) * subject.thermal_noise_uV / band_gain)
    mains_a = np.asarray(subject.mains_amplitudes_uV)
    mains_p = np.asarray(subject.mains_phases_rad) + rng.uniform(0.0, 2.0 * np.pi)  # call's start phase
    w_freq = rng.uniform(0.05, 0.5, _N_WANDER)
    w_coef = rng.normal(0.0, subject.wander_uV / np.sqrt(_N_WANDER), (n_c, 2 * _N_WANDER))
    spikes = contact_spikes(n, fs, n_c, subject.spike_rate_hz, subject.spike_uV, rng)
    artefact = motion_artefact(act, fs_joints, gains, REFERENCE_GAIN, subject.motion_artefact_uV, rng)

    k = amp.shape[0]
    # Source amplitudes (M rows) and motion artefacts (C rows) are interpolated to the EMG rate together.
    slow = np.concatenate([amp, artefact], axis=1)
    amp_t = np.ascontiguousarray(slow.T)  # (M + C, k)
    slope_t = np.ascontiguousarray(np.diff(slow, axis=0, append=slow[-1:]).T)
    basis_hz = np.r_[subject.mains_hz, w_freq]
    coef = np.concatenate(
        [
            (mains_a * np.cos(mains_p))[:, None],
            w_coef[:, :_N_WANDER],
            (mains_a * np.sin(mains_p))[:, None],
            w_coef[:, _N_WANDER:],
        ],
        axis=1,
    )
    coef = coef.astype(np.float32)  # (C, 2 (1 + N_WANDER)): sine then cosine coefficients
    out = np.empty((n, n_c), dtype=np.int16)
    kern = synth_kernels.compiled()
    for start in range(0, n, BLOCK_SAMPLES):
        m = min(BLOCK_SAMPLES, n - start)
        t = (start + np.arange(m)) / fs
        pos = np.minimum(t * fs_joints, k - 1)
        i0 = pos.astype(np.int64)
        if kern is not None:  # the same arithmetic in three compiled passes (him.emg.synth_kernels)
            w = (pos - i0).astype(np.float32)
            src = rng.random((n_m, m), dtype=np.float32)
            kern.shape_sources(src, shapers, zi_src, amp_t, slope_t, i0, w)
            x = mix @ src  # (C, m)
            kern.add_noise(x, rng.random((n_c, m), dtype=np.float32), thermal_sd, amp_t, slope_t, i0, w, n_m)
            add_contact_spikes(x, start, spikes)
            scale = np.float32(1.0 / SCALE_UV)
            kern.band_quantise(x, band, zi_band, _mains(basis_hz, t, coef), scale, out, start)
            continue
        env = np.take(slope_t, i0, axis=1)  # linear interpolation of envelopes and artefacts, (M + C, m)
        env *= (pos - i0).astype(np.float32)
        env += np.take(amp_t, i0, axis=1)
        # Uniform noise of unit variance: the shaping filters average tens of samples, so the sources
        # are Gaussian to within the central limit theorem at a seventh of the cost of normal draws.
        src = rng.random((n_m, m), dtype=np.float32)
        src -= np.float32(0.5)
        for j, sos in enumerate(shapers):  # scipy takes writable sections only
            src[j], zi_src[j] = signal.sosfilt(sos.copy(), src[j], zi=zi_src[j])
        src *= env[:n_m]
        x = mix @ src  # (C, m)
        noise = rng.random((n_c, m), dtype=np.float32)
        noise -= np.float32(0.5)
        noise *= thermal_sd
        x += noise
        x += env[n_m:]
        add_contact_spikes(x, start, spikes)
        x, zi_band = signal.sosfilt(band, x, axis=1, zi=zi_band)
        x += _mains(basis_hz, t, coef)
        x *= np.float32(1.0 / SCALE_UV)
        np.rint(x, out=x)
        np.clip(x, -32768, 32767, out=x)
        out[start : start + m] = x.T
    return out


def _mains(basis_hz: np.ndarray, t: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """(C, m) float32 mains and wander at times ``t``, s: ``coef`` (C, 2 B) weighs the sines, then cosines."""
    ph = (2.0 * np.pi * np.outer(basis_hz, t)) % (2.0 * np.pi)
    ph = ph.astype(np.float32)
    return coef @ np.concatenate([np.sin(ph), np.cos(ph)])


@functools.lru_cache(maxsize=64)
def _shapers(fs: float, scales: tuple[float, ...]) -> np.ndarray:
    """(M, S, 6) float32 shapers of :func:`_shaping_sos` for each muscle's spectral scale (read-only)."""
    out = np.stack([_shaping_sos(fs, s) for s in scales])
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=64)
def _subject_gains(subject: SubjectModel) -> np.ndarray:
    """(n_channels, n_muscles) float64 electrode gains of a subject's ring placement and anatomy."""
    return ring_gains(
        subject.n_channels,
        subject.ring_rotation_rad,
        subject.fat_mm,
        np.asarray(subject.muscle_angle_offsets_rad),
        length_constant_mm=subject.length_constant_mm,
        inter_electrode_mm=subject.inter_electrode_mm,
    )


@functools.lru_cache(maxsize=4)
def _actions() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return action_matrices(MUSCLES)


@functools.lru_cache(maxsize=256)
def _shaping_sos(fs: float, scale: float) -> np.ndarray:
    """Digital sEMG spectrum shaper, float32 SOS: unit output variance for white noise of variance 1/12."""
    wl, wh = 2.0 * np.pi * _F_LOW_HZ * scale, 2.0 * np.pi * _F_HIGH_HZ * scale
    b, a = signal.bilinear([wh**2, 0.0], np.polymul([1.0, wl], np.polymul([1.0, wh], [1.0, wh])), fs)
    sos = signal.tf2sos(b, a)
    h = signal.sosfilt(sos, np.r_[1.0, np.zeros(int(20 * fs / (_F_LOW_HZ * scale)))])
    sos[0, :3] *= np.sqrt(12.0 / np.sum(h**2))  # unit variance out for uniform noise of variance 1/12
    return sos.astype(np.float32)


@functools.lru_cache(maxsize=8)
def _sensor_band(fs: float) -> tuple[np.ndarray, float]:
    """The sensor's 20–450 Hz band-pass (float32 SOS) and its rms gain for white noise."""
    sos = signal.butter(2, [20.0, min(450.0, 0.45 * fs)], "bandpass", fs=fs, output="sos")
    h = signal.sosfilt(sos, np.r_[1.0, np.zeros(int(fs))])
    return sos.astype(np.float32), float(np.sqrt(np.sum(h**2)))
