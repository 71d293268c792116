"""Motion artefacts and electrode-contact spikes of surface electrodes.

Both enter the synthetic signal before the sensor's 20–450 Hz band-pass, as they do in a real
amplifier, so the band-pass shapes them the way it shapes recorded artefacts.

**Motion artefact.** When muscles contract and relax the skin under the electrodes shifts and the
electrode–skin double layer is disturbed; the artefact's energy lies almost wholly below 20 Hz, the
reason for the standard 20 Hz high-pass corner (De Luca et al. 2010, J Biomech 43:1573–1579; Clancy
et al. 2002, J Electromyogr Kinesiol 12:1–16). Model: per channel, band-limited noise
(:data:`MOTION_BAND_HZ`, unit variance, :data:`MOTION_COMMON_SHARE` of its variance common to the whole
ring, which moves as one piece) times the channel's *movement drive*, the rate of change of the
activation of the muscles under it,

    artefact_c(t) = A · Σ_m (g_cm / g_ref) · |da_m/dt| · n_c(t),

with ``A`` = :attr:`~him.emg.subject.SubjectModel.motion_artefact_uV` (µV per unit of activation per
second), ``g`` the electrode gains of :func:`him.emg.muscles.ring_gains` and ``g_ref`` their
reference gain. At rest and in steady contraction there is no artefact; a quick grasp (activation
rising by 0.3 in 0.2 s) under the pair gives ``1.5 A`` before the band-pass, which removes most of it
(its 2nd-order 20 Hz high-pass passes a 10 Hz component at a quarter of its amplitude).

**Contact spikes.** A dry electrode that loses and regains contact, or a cable that is tugged, makes a
sudden offset of the half-cell potential that recovers exponentially; after the band-pass it is a sharp
spike of about the offset's size. They come as a Poisson process on each channel at
:attr:`~him.emg.subject.SubjectModel.spike_rate_hz` (events per channel per second), amplitude
log-normal about :attr:`~him.emg.subject.SubjectModel.spike_uV` (log-sd :data:`SPIKE_LOG_SD`), random
sign, recovery time uniform in :data:`SPIKE_TAU_S`. No standard rate exists: the presets' rates (one
per channel every 1–5 min) are a choice, rare enough to leave rest and activity statistics intact,
frequent enough that a long synthetic recording holds a few, as real armband recordings do.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import signal

__all__ = [
    "MOTION_BAND_HZ",
    "MOTION_COMMON_SHARE",
    "SPIKE_LOG_SD",
    "SPIKE_TAU_S",
    "ContactSpikes",
    "add_contact_spikes",
    "contact_spikes",
    "motion_artefact",
]

MOTION_BAND_HZ = (1.0, 10.0)
"""Band of the motion-artefact noise, Hz (the upper corner is capped at 0.4 × the joint rate)."""
MOTION_COMMON_SHARE = 0.5
"""Share of the motion-artefact noise variance common to all channels of the ring."""
SPIKE_LOG_SD = 0.5
"""Log-sd of the contact-spike amplitude about its median."""
SPIKE_TAU_S = (0.005, 0.030)
"""Range of the exponential recovery time of a contact spike, s."""
_SPIKE_SPAN = 8.0  # a spike is added over this many recovery times


class ContactSpikes(NamedTuple):
    """Contact-spike events of one recording, sorted by onset.

    Attributes:
        onset: (e,) int64 EMG sample index of each onset.
        channel: (e,) int64 channel of each event.
        amplitude_uV: (e,) float32 signed offset at onset, µV.
        tau_samples: (e,) float64 recovery time constant, EMG samples.
    """

    onset: np.ndarray
    channel: np.ndarray
    amplitude_uV: np.ndarray
    tau_samples: np.ndarray


def motion_artefact(
    activation: np.ndarray,
    fs_joints: float,
    gains: np.ndarray,
    reference_gain: float,
    amplitude_uV: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Motion artefact of each channel at the joint rate (see the module docstring).

    Args:
        activation: (k, n_muscles) muscle activation in [0, 1] at ``fs_joints``.
        fs_joints: its rate, Hz.
        gains: (n_channels, n_muscles) electrode gains.
        reference_gain: the gain of a muscle right under a pair.
        amplitude_uV: artefact per unit of activation per second, µV·s (0 disables it).
        rng: source of the noise; draws ``(k + round(fs_joints), n_channels + 1)`` normals whenever
            ``amplitude_uV > 0`` and the joint rate allows the band (≥ 5 Hz).

    Returns:
        (k, n_channels) float32 artefact in µV, before the sensor band-pass.
    """
    k, n_c = activation.shape[0], gains.shape[0]
    if amplitude_uV == 0.0 or k < 2 or fs_joints < 5.0:
        return np.zeros((k, n_c), dtype=np.float32)
    rate = np.abs(np.gradient(activation.astype(np.float64), 1.0 / fs_joints, axis=0))  # (k, M) 1/s
    drive = rate @ (gains / reference_gain).T  # (k, C)
    hi = min(MOTION_BAND_HZ[1], 0.4 * fs_joints)
    sos = signal.butter(2, [MOTION_BAND_HZ[0], hi], "bandpass", fs=fs_joints, output="sos")
    warm = round(fs_joints)  # 1 s of warm-up, dropped: the filter starts in its stationary state
    w = rng.standard_normal((warm + k, n_c + 1))
    w = np.sqrt(1.0 - MOTION_COMMON_SHARE) * w[:, :n_c] + np.sqrt(MOTION_COMMON_SHARE) * w[:, n_c:]
    noise = signal.sosfilt(sos, w, axis=0)[warm:]
    h = signal.sosfilt(sos, np.r_[1.0, np.zeros(round(10.0 * fs_joints))])
    noise /= np.sqrt(np.sum(h**2))  # unit variance
    return (amplitude_uV * drive * noise).astype(np.float32)


def contact_spikes(
    n: int,
    fs: float,
    n_channels: int,
    rate_hz: float,
    amplitude_uV: float,
    rng: np.random.Generator,
) -> ContactSpikes:
    """Draw the contact-spike events of a recording of ``n`` samples at ``fs`` Hz.

    Args:
        n: EMG samples.
        fs: EMG rate, Hz.
        n_channels: channels.
        rate_hz: events per channel per second (≥ 0).
        amplitude_uV: median absolute offset, µV (≥ 0).
        rng: source of the events (draws one Poisson count, then 4 values per event).

    Returns:
        The events, sorted by onset.
    """
    count = int(rng.poisson(rate_hz * n_channels * n / fs)) if rate_hz > 0.0 and amplitude_uV > 0.0 else 0
    onset = rng.integers(0, n, count)
    channel = rng.integers(0, n_channels, count)
    amp = amplitude_uV * np.exp(SPIKE_LOG_SD * rng.standard_normal(count))
    amp *= rng.choice(np.array([-1.0, 1.0]), count)
    tau = rng.uniform(SPIKE_TAU_S[0], SPIKE_TAU_S[1], count) * fs
    order = np.argsort(onset, kind="stable")
    return ContactSpikes(onset[order], channel[order], amp[order].astype(np.float32), tau[order])


def add_contact_spikes(x: np.ndarray, start: int, spikes: ContactSpikes) -> None:
    """Add the spikes that overlap the block ``x`` ((n_channels, m), samples ``start`` on) in place."""
    if spikes.onset.size == 0:
        return
    m = x.shape[1]
    stop = start + m
    span = np.ceil(_SPIKE_SPAN * spikes.tau_samples).astype(np.int64)
    sel = np.flatnonzero((spikes.onset < stop) & (spikes.onset + span > start))
    for i in sel:
        t0 = int(spikes.onset[i])
        a, b = max(t0, start), min(t0 + int(span[i]), stop)
        t = np.arange(a - t0, b - t0, dtype=np.float64)
        x[spikes.channel[i], a - start : b - start] += (
            spikes.amplitude_uV[i] * np.exp(-t / spikes.tau_samples[i])
        ).astype(np.float32)
