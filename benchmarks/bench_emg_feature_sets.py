"""Cost per window of each sEMG feature set (:mod:`him.emg.feature_sets`) beside the paper's six.

Run ``python benchmarks/bench_emg_feature_sets.py [--quick]``. For two layouts, 16 channels × 800
samples (200 ms at 4 kHz, the synthetic data) and 8 channels × 40 samples (200 ms at 200 Hz, a Myo
armband), it prints for every set, measured side by side in one run on the same float64 µV signal:

* ``one window``: the median time of ``segment_feature_set`` on one window (the cost of a call online);
* ``sliding``: the median time of ``window_feature_set`` on a long signal (200 ms windows every 50 ms)
  divided by the number of windows (the cost of a window offline);

each beside the ``paper`` set as a ratio (``× paper``). The sets are timed in turn, call by call, so that
a load on the machine falls on all of them alike.

``--real`` adds the cross-session accuracy of every set on the real Myo recordings
(``$HIM_REAL_DATA/myo_readings_wrist``, default ``../shared/data/real``; skipped with a note when absent),
with the protocol of ``bench_recognition.py``: train on session 1, test on sessions 2 and 3 of the five
participants with three sessions, 200 ms windows every 50 ms of the cued gesture blocks (7 classes, rest
excluded), standardised, LDA. Beside each set, the same after a per-session rest standardisation of the
features, ``(X − mean_rest) / std_rest`` with the mean and deviation of that session's rest windows:
from a short calibration (the rest windows of the recording's first 10 s), and from every rest window
of the session (a bound no calibration reaches).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from him.data import load_myo_recording
from him.emg.feature_sets import FEATURE_SETS, segment_feature_set, window_feature_set
from him.emg.features import window_starts

LAYOUTS = ((16, 4000.0), (8, 200.0))
"""(channels, sampling rate in Hz); windows are 200 ms."""


def _interleaved(fns: dict[str, object], repeats: int) -> dict[str, float]:
    """Median seconds of each call, the calls taken in turn so that a load on the machine hits all alike."""
    for fn in fns.values():
        fn()  # warm-up
    times = {k: np.empty(repeats) for k in fns}
    for i in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[k][i] = time.perf_counter() - t0
    return {k: float(np.median(t)) for k, t in times.items()}


REAL = Path(os.environ.get("HIM_REAL_DATA", Path(__file__).resolve().parents[2] / "shared" / "data" / "real"))
PARTICIPANTS = ("12345", "45612", "21547", "78945", "54321")
CALIBRATION_S = 10.0


def _session(path: Path, feature_set: str) -> dict[str, np.ndarray]:
    """Features of the windows of the gesture blocks and of the rest windows of one recording."""
    rec = load_myo_recording(path)
    fs, size = rec.fs, round(0.2 * rec.fs)
    blocks = [
        window_feature_set(rec.emg[t["start"] : t["stop"]], fs, feature_set=feature_set) for t in rec.trials
    ]
    labels = np.concatenate([np.full(len(b), t["motion"]) for b, t in zip(blocks, rec.trials, strict=True)])
    starts = window_starts(rec.emg.shape[0], fs)
    rest = (rec.emg_label[starts] == -1) & (rec.emg_label[starts + size - 1] == -1)
    rest_x = window_feature_set(rec.emg, fs, feature_set=feature_set)[rest]
    first = starts[rest] + size <= CALIBRATION_S * fs
    return {"X": np.vstack(blocks), "y": labels, "rest": rest_x, "calibration": rest_x[first]}


def _standardise(x: np.ndarray, rest: np.ndarray) -> np.ndarray:
    std = rest.std(axis=0)
    return (x - rest.mean(axis=0)) / np.where(std > 0, std, 1.0)


def real_cross_session(sets: tuple[str, ...]) -> None:
    """Print the cross-session LDA accuracy of every set, without and with rest standardisation."""
    folder = REAL / "myo_readings_wrist" / "right_hand"
    if not folder.is_dir():
        print(f"real Myo recordings not found at {folder}: cross-session section skipped")
        return
    print(
        "cross-session accuracy, real Myo (train session 1, test 2 + 3, 5 participants, 7 gestures, LDA); "
        f"rest standardisation from the first {CALIBRATION_S:.0f} s / from all rest windows"
    )
    print(f"  {'set':14s} {'none':>7s} {'rest 10 s':>10s} {'all rest':>9s}")
    for fset in sets:
        acc: dict[str, list[float]] = {"none": [], "calibration": [], "rest": []}
        for pid in PARTICIPANTS:
            s = {k: _session(folder / f"{pid}-{k}.npz", fset) for k in (1, 2, 3)}
            for mode, scores in acc.items():
                xs = {k: v["X"] if mode == "none" else _standardise(v["X"], v[mode]) for k, v in s.items()}
                clf = make_pipeline(StandardScaler(), LinearDiscriminantAnalysis()).fit(xs[1], s[1]["y"])
                hits = np.concatenate([clf.predict(xs[k]) == s[k]["y"] for k in (2, 3)])
                scores.append(float(hits.mean()))
        means = {m: 100 * np.mean(v) for m, v in acc.items()}
        print(f"  {fset:14s} {means['none']:6.1f}% {means['calibration']:9.1f}% {means['rest']:8.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and a shorter signal")
    parser.add_argument("--real", action="store_true", help="add the cross-session accuracy on real Myo data")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    calls = 100 if args.quick else 1000
    long_s = 10.0 if args.quick else 60.0
    sets = (*FEATURE_SETS, "hudgins+ar4", "tdpsd+logvar")
    for channels, fs in LAYOUTS:
        size = int(0.2 * fs)
        x = rng.normal(0.0, 30.0, (int(long_s * fs), channels))
        window = x[:size]
        n_windows = window_feature_set(x, fs, feature_set="logvar").shape[0]
        one = _interleaved({s: (lambda s=s, w=window: segment_feature_set(w, s)) for s in sets}, calls)
        slide = _interleaved(
            {s: (lambda s=s, x=x, fs=fs: window_feature_set(x, fs, feature_set=s)) for s in sets}, 5
        )
        slide = {s: t / n_windows for s, t in slide.items()}
        print(
            f"{channels} ch × {size} samples (200 ms at {fs:.0f} Hz); sliding: {long_s:.0f} s signal, "
            f"{n_windows} windows every 50 ms"
        )
        print(f"  {'set':14s} {'one window':>12s} {'× paper':>8s} {'sliding':>12s} {'× paper':>8s}")
        for s in sets:
            print(
                f"  {s:14s} {one[s] * 1e6:9.1f} µs {one[s] / one['paper']:7.2f}× "
                f"{slide[s] * 1e6:9.2f} µs {slide[s] / slide['paper']:7.2f}×"
            )
    if args.real:
        real_cross_session(("paper", "logvar") if args.quick else sets)


if __name__ == "__main__":
    main()
