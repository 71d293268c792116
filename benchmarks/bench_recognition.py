"""Recognition benchmarks: real Myo cross-session accuracy, per-window latency, the paper's workload.

1. Real Myo recordings (../shared/data/real/myo_readings_wrist, 8 ch, ~200 Hz): train on session 1,
   test on sessions 2 and 3 of the five participants with three sessions. Window-level accuracy
   (200 ms windows = 40 samples, 50 ms step) of ADAG, OvO (one shared SVC, C = 1, gamma = "scale") and
   LDA (scikit-learn's LinearDiscriminantAnalysis, the field's baseline) on the six Table 2 features,
   standardised; 7 gesture classes, rest windows excluded.
2. Per-window recognition latency: ``Recognizer.predict_window`` on 16 ch × 200 ms at 4 kHz (800
   samples), ADAG with ten classes; median over repeated calls (target ≤ 1 ms).
3. The paper's workload, on the ``paper`` preset's data set as ``him generate --preset paper`` writes it
   (10 subjects × 100 trials with 5 s rest, 16 channels at 4 kHz, 2 colour + depth crops per trial):
   read from ``--dataset`` (default ``/tmp/paper``), and generated there once by the simulator when it
   is absent (about 8 minutes on two cores; later runs reuse it; ``--quick`` uses its first subject,
   or generates one subject into ``<dataset>_quick``). Each stage is timed as
   ``him experiment`` times it: the segmentation of every recording (:func:`segment_recording`), the
   sEMG features of every trial (:func:`emg_trial_features`), the Kinect features of every trial in
   blocks of 50 (:func:`kinect_trial_features`) and the ADAG prediction of the hybrid features; beside
   each sEMG stage its memory floor, one ``np.abs(x).sum()`` pass over its input as stored (the int16
   recording; the float32 trials, and the int16 samples they were cut from), measured in the same run
   and interleaved with it (best of three each), printed as a ratio. Targets: the whole workload
   ≤ 4 s, each sEMG stage ≤ 3× its floor, Kinect features ≤ 1 ms per crop. The paper's 19.6 s were
   MATLAB on an i7-4790, another machine.

Run: ``python benchmarks/bench_recognition.py [--dataset DIR]`` (``--quick``: one participant, one
subject of the workload).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from him.classify import ADAGClassifier, make_ovo
from him.data import MYO_CLASS_NAMES, is_dataset, load_myo_recording, open_dataset
from him.recognition.features import (
    TrialData,
    emg_trial_features,
    kinect_trial_features,
    trials_from_recording,
    window_matrix,
)
from him.recognition.recognizer import Recognizer
from him.recognition.trials import segment_recording

MYO = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "real" / "myo_readings_wrist"
PARTICIPANTS = ("12345", "45612", "21547", "78945", "54321")
WINDOW_S, STEP_S = 0.2, 0.05


def _windows(path: Path) -> tuple[np.ndarray, np.ndarray]:
    ts = trials_from_recording(load_myo_recording(path))
    X, owner = window_matrix(ts.trials, WINDOW_S, STEP_S)
    return X, ts.labels[owner]


def myo_cross_session(participants: tuple[str, ...]) -> dict[str, dict[str, float]]:
    """{participant: {method: window accuracy on sessions 2+3}} after training on session 1."""
    out = {}
    for pid in participants:
        Xtr, ytr = _windows(MYO / "right_hand" / f"{pid}-1.npz")
        tests = [_windows(MYO / "right_hand" / f"{pid}-{s}.npz") for s in (2, 3)]
        Xte, yte = np.vstack([t[0] for t in tests]), np.concatenate([t[1] for t in tests])
        scaler = StandardScaler().fit(Xtr)
        A, B = scaler.transform(Xtr), scaler.transform(Xte)
        svc = make_ovo().fit(A, ytr)
        lda = make_pipeline(LinearDiscriminantAnalysis()).fit(A, ytr)
        out[pid] = {
            "ADAG": float(np.mean(ADAGClassifier.from_svc(svc).predict(B) == yte)),
            "OvO": float(np.mean(svc.predict(B) == yte)),
            "LDA": float(np.mean(lda.predict(B) == yte)),
            "n_train": float(len(ytr)),
            "n_test": float(len(yte)),
        }
    return out


def _synthetic_trials(n_motions: int, reps: int, fs: float, channels: int, trial_s: float, seed: int = 0):
    rng = np.random.default_rng(seed)
    patterns = rng.uniform(20, 120, (n_motions, channels))
    trials, labels = [], []
    for _r in range(reps):
        for m in range(n_motions):
            x = (rng.standard_normal((int(trial_s * fs), channels)) * patterns[m]).astype(np.float32)
            trials.append(TrialData(x, fs))
            labels.append(m)
    return trials, np.array(labels)


def window_latency(n_calls: int = 2000) -> float:
    """Median seconds of ``predict_window`` for 16 ch × 200 ms at 4 kHz, ADAG, 10 classes."""
    trials, y = _synthetic_trials(10, 4, 4000.0, 16, 0.5)
    model = Recognizer(modality="semg", classifier="adag", mode="window").fit(trials, y)
    w = trials[0].emg_uV[:800]
    for _ in range(50):
        model.predict_window(w)
    times = np.empty(n_calls)
    for i in range(n_calls):
        t0 = time.perf_counter()
        model.predict_window(w)
        times[i] = time.perf_counter() - t0
    return float(np.median(times))


def _dataset(path: Path, quick: bool) -> Path:
    """The paper preset's data set at ``path``, generated there by the simulator if absent (with
    ``quick``, one subject of it, at ``<path>_quick`` so that a full run never finds a short one)."""
    if is_dataset(path):
        return path
    from teleop.generate.dataset import generate_dataset
    from teleop.generate.protocol import get_preset

    preset = get_preset("paper")
    if quick:
        preset, path = preset.replace(n_subjects=1), path.with_name(path.name + "_quick")
        if is_dataset(path):
            return path
    print(f"  generating the {preset.n_subjects}-subject paper preset into {path} (once; reused later)")
    generate_dataset(preset, path, n_jobs=-1, progress=True)
    return path


def _best(fn, repeats: int = 3) -> tuple[float, object]:
    """Best time of ``repeats`` calls of ``fn``, s, and its last result."""
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _floor(arrays: list[np.ndarray]) -> float:
    return float(sum(np.abs(a).sum() for a in arrays))


def paper_workload(dataset: Path, subjects: int | None = None) -> dict[str, float]:
    """Seconds of each stage of the experiment's workload and of the memory floors beside them."""
    ds = open_dataset(dataset)
    n = len(ds) if subjects is None else min(subjects, len(ds))
    t = dict.fromkeys(("segmentation", "segmentation_floor", "emg", "emg_floor32", "emg_floor16"), 0.0)
    t.update(kinect=0.0, prediction=0.0, crops=0.0, trials=0.0)
    trials, labels, cut = [], [], []
    for i in range(n):
        rec = ds.read(i, load_frames=True)
        t["segmentation"] += _best(lambda rec=rec: segment_recording(rec))[0]
        t["segmentation_floor"] += _best(lambda rec=rec: _floor([rec.emg]))[0]
        ts = trials_from_recording(rec)
        trials += ts.trials
        labels += ts.labels.tolist()
        cut += [rec.emg[a:b] for a, b in zip(rec.trials["start"], rec.trials["stop"], strict=True)]
        print(
            f"  subject {rec.subject_id}: {rec.n_samples} samples x {rec.n_channels} ch, "
            f"{len(ts.trials)} trials"
        )
    emg_s, F_emg = _best(lambda: emg_trial_features(trials))
    t["emg"] = emg_s
    t["emg_floor32"] = _best(lambda: _floor([x.emg_uV for x in trials]))[0]
    t["emg_floor16"] = _best(lambda: _floor(cut))[0]
    t0 = time.perf_counter()
    F_kin = np.vstack([kinect_trial_features(trials[i : i + 50]) for i in range(0, len(trials), 50)])
    t["kinect"] = time.perf_counter() - t0
    t["crops"] = float(sum(x.n_frames for x in trials))
    t["trials"] = float(len(trials))
    X = StandardScaler().fit_transform(np.hstack([F_emg, F_kin]))
    model = ADAGClassifier().fit(X, np.array(labels))
    t["prediction"] = _best(lambda: model.predict(X))[0]
    return t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one participant, one subject of the workload")
    parser.add_argument(
        "--dataset",
        type=Path,
        default=Path("/tmp/paper"),
        help="the paper preset's data set (generated there once if absent; default /tmp/paper)",
    )
    args = parser.parse_args()

    if MYO.is_dir():
        res = myo_cross_session(PARTICIPANTS[:1] if args.quick else PARTICIPANTS)
        print("Myo cross-session (train session 1, test sessions 2+3), window accuracy, 7 gestures:")
        print(f"{'participant':<12} {'ADAG':>7} {'OvO':>7} {'LDA':>7} {'train/test windows':>20}")
        for pid, r in res.items():
            print(
                f"{pid:<12} {100 * r['ADAG']:>6.1f}% {100 * r['OvO']:>6.1f}% {100 * r['LDA']:>6.1f}% "
                f"{int(r['n_train']):>9d}/{int(r['n_test'])}"
            )
        mean = {k: np.mean([r[k] for r in res.values()]) for k in ("ADAG", "OvO", "LDA")}
        print(
            f"{'mean':<12} {100 * mean['ADAG']:>6.1f}% {100 * mean['OvO']:>6.1f}% {100 * mean['LDA']:>6.1f}%"
        )
        print(f"(chance 1/7 = 14.3 %; classes {', '.join(MYO_CLASS_NAMES[1:])})")
    else:
        print(f"Myo recordings not found at {MYO}; skipping the cross-session table")

    med = window_latency(300 if args.quick else 2000)
    print(f"\npredict_window, 16 ch x 200 ms at 4 kHz, ADAG 10 classes: median {1e3 * med:.3f} ms (<= 1 ms)")

    print(f"\npaper workload ({args.dataset}):")
    t = paper_workload(_dataset(args.dataset, args.quick), 1 if args.quick else None)
    total = t["segmentation"] + t["emg"] + t["kinect"] + t["prediction"]
    seg_r, emg_r = t["segmentation"] / t["segmentation_floor"], t["emg"] / t["emg_floor32"]
    print(f"  {int(t['trials'])} trials, {int(t['crops'])} colour + depth crops")
    print(
        f"  segmentation     {t['segmentation']:7.3f} s   floor {t['segmentation_floor']:.3f} s "
        f"(np.abs(emg).sum() of the int16 recordings): {seg_r:.2f} x (target <= 3 x)"
    )
    print(
        f"  sEMG features    {t['emg']:7.3f} s   floor {t['emg_floor32']:.3f} s (float32 trials as stored): "
        f"{emg_r:.2f} x (target <= 3 x); {t['emg'] / t['emg_floor16']:.2f} x the int16 samples they were "
        f"cut from ({t['emg_floor16']:.3f} s)"
    )
    print(
        f"  Kinect features  {t['kinect']:7.3f} s   {1e3 * t['kinect'] / max(t['crops'], 1):.2f} ms per crop "
        "(target <= 1 ms)"
    )
    print(f"  ADAG prediction  {t['prediction']:7.3f} s")
    print(
        f"  {'total':<16} {total:7.3f} s   (target <= 4 s; paper: 19.6 s for 1000 trials, MATLAB 2018b on "
        "an i7-4790, another machine)"
    )


if __name__ == "__main__":
    main()
