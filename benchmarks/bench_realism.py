"""Realism of the synthetic sensors, side by side with real recordings measured in the same run.

Run ``python benchmarks/bench_realism.py [--quick] [--only emg] [--dataset DIR]``.

One function per section, each printing its own table:

* ``emg`` (:func:`emg_section`): the real Myo armband recordings of ``../shared/data/real/
  myo_readings_wrist`` (8 bipolar channels, 200 Hz) against synthetic sEMG brought to the same device:
  every 2nd channel of the 16-channel ring (8 channels, the same angular spacing) resampled from 4 kHz
  to 200 Hz with an anti-aliasing polyphase filter. Statistics, on ACTIVE samples (inside trials; the
  Myo's gesture blocks):

  - correlation between channels: per recording, Pearson correlation over all its active samples;
    the median over recordings and pairs of adjacent electrodes (i, i+1 around the ring) and of
    opposite electrodes (i, i+4); bound: synthetic within ±0.15 of real;
  - median frequency (Welch, per trial and channel, median): at the device rate for both, and the
    synthetic signal's at its own 4 kHz (bound 60–130 Hz);
  - amplitude distribution: excess kurtosis per trial and channel (median) and the ratio of the RMS
    during activity to the RMS at rest, per channel (median).

  The synthetic data are simulated here by the data-set generator (:func:`teleop.generate.
  demonstrator.simulate_session`: the protocol through the hand model and IK, then
  :func:`him.emg.synthesize_emg`), or read from a generated data set with ``--dataset``.

* ``depth``: the Kinect depth section, not written yet (its function joins :data:`SECTIONS`).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Iterable
from fractions import Fraction
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy import signal, stats

from him.data.real import list_myo_recordings, load_myo_recording
from him.data.recording import Recording
from him.errors import DataFormatError
from him.motions import REST_LABEL

DEVICE_FS = 200.0
"""Rate of the real armband, Hz."""
DEVICE_CHANNELS = 8
"""Channels of the real armband."""
CORRELATION_BOUND = 0.15
"""Largest allowed difference between synthetic and real median correlations."""
MDF_BOUNDS_HZ = (60.0, 130.0)
"""Allowed median frequency of the synthetic signal at its own rate, Hz."""


class EmgStats(NamedTuple):
    """sEMG statistics of a set of recordings (see the module docstring)."""

    adjacent: float
    opposite: float
    adjacent_iqr: tuple[float, float]
    opposite_iqr: tuple[float, float]
    mdf_device_hz: float
    mdf_native_hz: float | None
    kurtosis: float
    active_rest_ratio: float
    n_recordings: int
    n_channels: int
    fs: float


def to_device(
    x: np.ndarray, fs: float, n_channels: int = DEVICE_CHANNELS, fs_out: float = DEVICE_FS
) -> np.ndarray:
    """Every ``C / n_channels``-th channel of ``x`` ((n, C) float), resampled from ``fs`` to ``fs_out``."""
    step = x.shape[1] // n_channels
    if step < 1 or x.shape[1] % n_channels:
        raise ValueError(f"{x.shape[1]} channels cannot be thinned to {n_channels}")
    y = x[:, ::step].astype(np.float64)
    if fs == fs_out:
        return y
    r = Fraction(fs_out / fs).limit_denominator(1000)
    return signal.resample_poly(y, r.numerator, r.denominator, axis=0)


def _mask_to(mask: np.ndarray, fs: float, n_out: int, fs_out: float) -> np.ndarray:
    idx = np.minimum((np.arange(n_out) * (fs / fs_out)).astype(np.int64), mask.size - 1)
    return mask[idx]


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    d = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def _mdf(x: np.ndarray, fs: float) -> np.ndarray:
    f, p = signal.welch(x, fs=fs, nperseg=min(256 if fs <= 500 else 1024, x.shape[0]), axis=0)
    c = np.cumsum(p, axis=0)
    return f[np.argmax(c >= c[-1] / 2, axis=0)]


def emg_stats(
    signals: Iterable[tuple[np.ndarray, np.ndarray, float]], native_fs: float | None = None
) -> EmgStats:
    """Statistics of ``(x, active, fs)`` recordings: (n, C) signal, (n,) bool active mask, rate in Hz.

    The ring's channels are in order around the forearm; opposite means ``C / 2`` apart.
    """
    adj, opp, mdf, kurt, ratio = [], [], [], [], []
    n_rec, n_c, fs_seen = 0, 0, 0.0
    for x, active, fs in signals:
        n_rec, n_c, fs_seen = n_rec + 1, x.shape[1], fs
        c = np.corrcoef(x[active].T)
        adj += [c[i, (i + 1) % n_c] for i in range(n_c)]
        opp += [c[i, i + n_c // 2] for i in range(n_c // 2)]
        for a, b in _runs(active):
            seg = x[a:b]
            if seg.shape[0] >= round(0.5 * fs):  # half a second at least
                mdf.append(np.median(_mdf(seg, fs)))
                kurt.append(np.median(stats.kurtosis(seg, axis=0)))
        rest = x[~active]
        ratio.append(np.median(np.sqrt(np.mean(x[active] ** 2, axis=0) / np.mean(rest**2, axis=0))))
    q = lambda v: (float(np.percentile(v, 25)), float(np.percentile(v, 75)))  # noqa: E731
    return EmgStats(
        float(np.median(adj)),
        float(np.median(opp)),
        q(adj),
        q(opp),
        float(np.median(mdf)),
        native_fs,
        float(np.median(kurt)),
        float(np.median(ratio)),
        n_rec,
        n_c,
        fs_seen,
    )


def real_myo(quick: bool) -> Iterable[tuple[np.ndarray, np.ndarray, float]]:
    """The real Myo recordings (right hand, session 1 only with ``quick``) as ``(x, active, fs)``."""
    for f in list_myo_recordings():
        if quick and (f.hand != "right" or f.session != 1):
            continue
        rec = load_myo_recording(f.path)
        yield rec.emg.astype(np.float64), rec.emg_label != REST_LABEL, rec.fs


def _synthetic_recordings(args: argparse.Namespace) -> Iterable[Recording]:
    if args.dataset is not None:
        from him.data.hdf5_read import read_recording

        paths = sorted(Path(args.dataset).glob("*.h5"))
        if not paths:
            raise SystemExit(f"{args.dataset}: no recordings (*.h5) found")
        for p in paths:
            yield read_recording(p, load_frames=False)
        return
    from teleop.generate.demonstrator import simulate_session
    from teleop.generate.protocol import get_preset

    n_subjects, reps = (2, 2) if args.quick else (3, 3)
    protocol = get_preset(args.preset).replace(n_subjects=n_subjects, repetitions=reps, store_rgb=False)
    for s in range(n_subjects):
        yield simulate_session(protocol, s, args.seed)


def synthetic_emg(
    args: argparse.Namespace, native_mdf: list[float]
) -> Iterable[tuple[np.ndarray, np.ndarray, float]]:
    """Synthetic recordings brought to the device as ``(x, active, fs)``; native MDFs go to ``native_mdf``."""
    for rec in _synthetic_recordings(args):
        uv = rec.emg.astype(np.float32) * np.float32(rec.scale_uV)
        active = rec.emg_label != REST_LABEL
        native_mdf += [
            float(np.median(_mdf(uv[a:b], rec.fs))) for a, b in _runs(active) if b - a >= rec.fs / 2
        ]
        y = to_device(uv, rec.fs)
        yield y, _mask_to(active, rec.fs, y.shape[0], DEVICE_FS), DEVICE_FS


def emg_section(args: argparse.Namespace) -> None:
    """Print the sEMG table: real Myo against synthetic, after matching rate and channel count."""
    t0 = time.perf_counter()
    try:
        real = emg_stats(real_myo(args.quick))
    except DataFormatError as e:
        raise SystemExit(f"real Myo recordings unavailable: {e}") from None
    t1 = time.perf_counter()
    native: list[float] = []
    synth = emg_stats(synthetic_emg(args, native))
    synth = synth._replace(mdf_native_hz=float(np.median(native)))
    t2 = time.perf_counter()
    src = (
        f"data set {args.dataset}"
        if args.dataset
        else f"{args.preset} protocol, simulated now, seed {args.seed}"
    )
    print(
        f"sEMG: real Myo ({real.n_recordings} recordings, {real.n_channels} ch, {real.fs:g} Hz; "
        f"{t1 - t0:.1f} s) "
        f"vs synthetic ({synth.n_recordings} subjects, {src}; every 2nd of 16 ch, 4 kHz → {DEVICE_FS:g} Hz; "
        f"{t2 - t1:.1f} s). Active samples only."
    )

    def within(s: float, r: float) -> str:
        return "ok" if abs(s - r) <= CORRELATION_BOUND else "OUT"

    lo, hi = MDF_BOUNDS_HZ
    nat = synth.mdf_native_hz or float("nan")
    rows = [
        (
            "median corr., adjacent electrodes",
            real.adjacent,
            synth.adjacent,
            f"±{CORRELATION_BOUND}",
            within(synth.adjacent, real.adjacent),
        ),
        ("  interquartile range", real.adjacent_iqr, synth.adjacent_iqr, "", ""),
        (
            "median corr., opposite electrodes",
            real.opposite,
            synth.opposite,
            f"±{CORRELATION_BOUND}",
            within(synth.opposite, real.opposite),
        ),
        ("  interquartile range", real.opposite_iqr, synth.opposite_iqr, "", ""),
        (f"median frequency at {DEVICE_FS:g} Hz, Hz", real.mdf_device_hz, synth.mdf_device_hz, "", ""),
        ("median frequency at 4 kHz, Hz", None, nat, f"{lo:g}–{hi:g}", "ok" if lo <= nat <= hi else "OUT"),
        ("excess kurtosis per trial", real.kurtosis, synth.kurtosis, "", ""),
        ("RMS active / RMS rest", real.active_rest_ratio, synth.active_rest_ratio, "", ""),
    ]
    print(f"| {'statistic':<36} | {'real Myo':>12} | {'synthetic':>12} | {'bound':>8} | {'':>3} |")
    print(f"|{'-' * 38}|{'-' * 14}|{'-' * 14}|{'-' * 10}|{'-' * 5}|")
    for name, r, s, bound, verdict in rows:
        print(f"| {name:<36} | {_fmt(r):>12} | {_fmt(s):>12} | {bound:>8} | {verdict:>3} |")


def _fmt(v: object) -> str:
    if v is None:
        return "—"
    if isinstance(v, tuple):
        return f"{v[0]:.2f}–{v[1]:.2f}"
    return f"{v:.2f}" if abs(float(v)) < 10 else f"{v:.1f}"  # type: ignore[arg-type]


# The Kinect depth section (real ASL Kinect v1 crops against synthetic crops) is a function of the
# same form, ``depth_section(args)``, registered here under "depth".
SECTIONS: dict[str, Callable[[argparse.Namespace], None]] = {"emg": emg_section}
"""The benchmark's sections by name, in the order they run."""


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer recordings (under a minute)")
    parser.add_argument("--only", choices=("emg", "depth"), help="run one section")
    parser.add_argument("--dataset", type=Path, help="measure this generated data set instead of simulating")
    parser.add_argument("--preset", default="paper", help="protocol preset simulated (default paper)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulated data (default 0)")
    args = parser.parse_args(argv)
    names = [args.only] if args.only else list(SECTIONS)
    for name in names:
        if name not in SECTIONS:
            parser.error(
                f"the {name} section is not part of this benchmark yet; sections: {', '.join(SECTIONS)}"
            )
        SECTIONS[name](args)


if __name__ == "__main__":
    from threadpoolctl import threadpool_limits  # installed with scikit-learn

    with threadpool_limits(1):
        main(sys.argv[1:])
