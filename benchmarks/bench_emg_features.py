"""Speed of sEMG feature extraction and segmentation (:mod:`him.emg.features`, :mod:`him.emg.segmentation`).

Run ``python benchmarks/bench_emg_features.py [--quick]``. It prints, measured side by side in one run
on 16 channels at 4 kHz:

* ``segment_features`` (the six features) on many 3 s segments stored as float64 µV, as float32 µV (as
  the trials of :func:`him.recognition.trials_from_recording` hold them) and as int16 counts, each
  beside one ``np.abs(x).sum()`` pass over the same arrays, the memory-bound floor of any feature; the
  ratio of the two (target ≤ 3×; one compiled pass, :func:`him.emg.feature_sums.fused_totals`);
* ``window_features`` (200 ms windows, 50 ms hop) on a long signal, in multiples of real time;
* the median time of ``segment_features`` on one 16 ch × 200 ms window (target well under 1 ms);
* ``segment`` on the long (n, C) signal and :func:`him.emg.segmentation.segment_sum` on its channel
  sum (:func:`him.emg.segmentation.sum_counts` of the int16 counts included), in multiples of real
  time.

Segments are drawn from a pool of distinct arrays larger than the CPU caches, so that both the
features and the floor read from memory.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from him.emg.features import segment_features, window_features
from him.emg.segmentation import segment, segment_sum, sum_counts

FS = 4000.0
N_CHANNELS = 16


def _pool(rng: np.random.Generator, n_arrays: int, seconds: float) -> list[np.ndarray]:
    n = int(seconds * FS)
    return [rng.normal(0.0, 30.0, (n, N_CHANNELS)) for _ in range(n_arrays)]


def _time_cycle(fn, arrays: list[np.ndarray], n_calls: int) -> float:
    """Seconds for ``n_calls`` calls of ``fn`` cycling over ``arrays``."""
    fn(arrays[0])  # warm-up
    t0 = time.perf_counter()
    for i in range(n_calls):
        fn(arrays[i % len(arrays)])
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer segments and a shorter signal")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    n_segments = 100 if args.quick else 1000
    long_s = 20.0 if args.quick else 120.0

    pool = _pool(rng, 16, 3.0)  # 16 × 1.5 MB: larger than the caches
    print(f"segment_features, {n_segments} segments of 3 s × {N_CHANNELS} ch at {FS:.0f} Hz:")
    for name, arrays in (
        ("float64 µV", pool),
        ("float32 µV", [a.astype(np.float32) for a in pool]),
        ("int16 counts", [np.round(a).astype(np.int16) for a in pool]),
    ):
        floor = feats = np.inf
        for _ in range(3):  # interleaved, best of three each
            floor = min(floor, _time_cycle(lambda x: np.abs(x).sum(), arrays, n_segments))
            feats = min(feats, _time_cycle(segment_features, arrays, n_segments))
        samples = n_segments * arrays[0].size
        print(
            f"  {name:<13} six features {feats:7.3f} s ({samples / feats / 1e6:6.1f} M values/s)   "
            f"np.abs(x).sum() {floor:7.3f} s   ratio {feats / floor:5.2f} ×  (target ≤ 3 ×)"
        )

    x = rng.normal(0.0, 30.0, (int(long_s * FS), N_CHANNELS))
    t0 = time.perf_counter()
    w = window_features(x, FS, window_s=0.2, step_s=0.05)
    t_win = time.perf_counter() - t0
    print(
        f"window_features, {long_s:.0f} s signal, 200 ms windows every 50 ms: {w.shape[0]} windows in "
        f"{t_win:.3f} s ({long_s / t_win:.0f} × real time)"
    )

    window = x[: int(0.2 * FS)]
    times = []
    for _ in range(200 if args.quick else 2000):
        t0 = time.perf_counter()
        segment_features(window)
        times.append(time.perf_counter() - t0)
    print(f"segment_features on one {N_CHANNELS} ch × 200 ms window: median {np.median(times) * 1e6:.0f} µs")

    x[int(2 * FS) : int(4 * FS)] *= 10.0  # one burst, so that the segmenter has work to do
    counts = np.round(x).astype(np.int16)
    t0 = time.perf_counter()
    segs = segment(counts, FS, threshold_uV=200.0)
    t_seg = time.perf_counter() - t0
    t0 = time.perf_counter()
    fast = segment_sum(sum_counts(counts), FS, N_CHANNELS, threshold_uV=200.0)
    t_sum = time.perf_counter() - t0
    t0 = time.perf_counter()
    np.abs(counts).sum()
    t_floor = time.perf_counter() - t0
    print(
        f"segment, {long_s:.0f} s of int16 counts: {len(segs)} segment(s) in {t_seg:.3f} s "
        f"({long_s / t_seg:.0f} × real time); sum_counts + segment_sum {t_sum:.3f} s "
        f"({long_s / t_sum:.0f} × real time, {t_sum / t_floor:.1f} × np.abs(x).sum()), "
        f"same segments: {fast == segs}"
    )


if __name__ == "__main__":
    main()
