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
   or generates one subject into ``<dataset>_quick``). Each stage is timed twice in the same run, serial
   (``n_jobs=1``) and on ``--n-jobs`` threads (default every core, as ``him experiment``), with the
   functions ``him experiment`` calls: the segmentation of every recording (:func:`segment_recording`;
   on threads, the recordings side by side), the sEMG features of every trial
   (:func:`emg_trial_features`), the Kinect features of every trial (:func:`kinect_trial_features`, blocks
   of 50 trials) and the ADAG prediction of the hybrid features; the threaded results are checked equal
   to the serial ones, bit for bit. Beside each sEMG stage its memory floor, one ``np.abs(x).sum()`` pass
   over its input as stored (the int16 recording; the float32 trials, and the int16 samples they were
   cut from), measured in the same run and interleaved with it (best of three each), printed as a
   ratio. Then ``him experiment``'s reading (:func:`read_trials`: read, segment and cut every recording,
   serial and on threads, where each recording is segmented while the next is read), with the
   wall-clock time during which a recording was being segmented: the segmentation figure
   ``him experiment`` reports, and the one in the threaded total. Targets: the whole workload ≤ 4 s,
   each sEMG stage ≤ 3× its floor, Kinect features ≤ 1 ms per crop. The paper's 19.6 s were MATLAB on an
   i7-4790, another machine.

Run: ``python benchmarks/bench_recognition.py [--dataset DIR] [--n-jobs N]`` (``--quick``: one
participant, one subject of the workload).
"""

from __future__ import annotations

import argparse
import dataclasses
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
from him.recognition.parallel import busy_seconds, n_workers, thread_map
from him.recognition.recognizer import Recognizer
from him.recognition.trials import read_trials, segment_recording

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


def _interleaved(fns: dict[str, object], repeats: int = 3) -> dict[str, tuple[float, object]]:
    """Best time of each of ``fns`` over ``repeats`` rounds that call them in turn, s, and its result."""
    best = {k: (np.inf, None) for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            out = fn()
            best[k] = (min(best[k][0], time.perf_counter() - t0), out)
    return best


def paper_workload(dataset: Path, subjects: int | None = None, n_jobs: int | None = None) -> dict[str, float]:
    """Seconds of each stage of the experiment's workload, serial and on ``n_jobs`` threads, and of the
    memory floors beside the sEMG stages."""
    ds = open_dataset(dataset)
    n = len(ds) if subjects is None else min(subjects, len(ds))
    t = dict.fromkeys(("segmentation", "segmentation_floor"), 0.0)
    recs, trials, labels, cut = [], [], [], []
    for i in range(n):
        rec = ds.read(i, load_frames=True)
        t["segmentation"] += _best(lambda rec=rec: segment_recording(rec))[0]
        t["segmentation_floor"] += _best(lambda rec=rec: _floor([rec.emg]))[0]
        ts = trials_from_recording(rec)
        trials += ts.trials
        labels += ts.labels.tolist()
        cut += [rec.emg[a:b] for a, b in zip(rec.trials["start"], rec.trials["stop"], strict=True)]
        recs.append(dataclasses.replace(rec, depth=None, rgb=None))  # the sEMG stays: the cuts view it
        print(
            f"  subject {rec.subject_id}: {rec.n_samples} samples x {rec.n_channels} ch, "
            f"{len(ts.trials)} trials"
        )
    serial = [segment_recording(r) for r in recs]
    par, _ = _best(lambda: thread_map(segment_recording, recs, n_jobs))
    t["segmentation_par"] = par
    t["segmentation_same"] = float(thread_map(segment_recording, recs, n_jobs) == serial)
    r = _interleaved(
        {
            "emg": lambda: emg_trial_features(trials),
            "emg_par": lambda: emg_trial_features(trials, n_jobs=n_jobs),
            "emg_floor32": lambda: _floor([x.emg_uV for x in trials]),
            "emg_floor16": lambda: _floor(cut),
        }
    )
    t.update({k: v[0] for k, v in r.items()})
    F_emg = r["emg"][1]
    t["emg_same"] = float(F_emg.tobytes() == r["emg_par"][1].tobytes())
    kinect_trial_features(trials[:4])  # kernels compiled (or loaded from their cache) before timing
    r = _interleaved(
        {
            "kinect": lambda: kinect_trial_features(trials, n_jobs=1, progress=True),
            "kinect_par": lambda: kinect_trial_features(trials, n_jobs=n_jobs, progress=True),
        },
        repeats=1,
    )
    t.update({k: v[0] for k, v in r.items()})
    F_kin = r["kinect"][1]
    t["kinect_same"] = float(F_kin.tobytes() == r["kinect_par"][1].tobytes())
    t["crops"] = float(sum(x.n_frames for x in trials))
    t["trials"] = float(len(trials))
    X = StandardScaler().fit_transform(np.hstack([F_emg, F_kin]))
    model = ADAGClassifier().fit(X, np.array(labels))
    t["prediction"] = _best(lambda: model.predict(X))[0]
    recs.clear()  # the recordings and their cuts are no longer needed
    cut.clear()
    # him experiment's reading (its _load): read, segment (timed) and cut every recording
    sub = _Subset(ds, n)
    for key, jobs in (("load", 1), ("load_par", n_jobs)):
        t0 = time.perf_counter()
        out = read_trials(sub, segment=True, n_jobs=jobs, progress=True)
        t[key] = time.perf_counter() - t0
        t[key + "_seg"] = busy_seconds(x.segmentation for x in out)
    return t


class _Subset:
    """The first ``n`` recordings of a data set, read as the data set reads them."""

    def __init__(self, ds, n: int) -> None:
        self.ds, self.n = ds, n

    def __len__(self) -> int:
        return self.n

    def read(self, i: int, *, load_frames: bool = True):
        return self.ds.read(i, load_frames=load_frames)


def _row(name: str, serial: float, par: float, note: str = "") -> None:
    print(f"  {name:<16} {serial:7.3f} s  {par:7.3f} s  {serial / par:5.2f} x{note}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one participant, one subject of the workload")
    parser.add_argument(
        "--dataset",
        type=Path,
        default=Path("/tmp/paper"),
        help="the paper preset's data set (generated there once if absent; default /tmp/paper)",
    )
    parser.add_argument(
        "--n-jobs",
        type=int,
        default=None,
        help="threads of the parallel path, as him experiment's --n-jobs (default: every core)",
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

    jobs = n_workers(args.n_jobs)
    print(f"\npaper workload ({args.dataset}), serial and on {jobs} threads (n_jobs={args.n_jobs}):")
    t = paper_workload(_dataset(args.dataset, args.quick), 1 if args.quick else None, args.n_jobs)
    same = all(t[k] == 1.0 for k in ("segmentation_same", "emg_same", "kinect_same"))
    print(
        f"  {int(t['trials'])} trials, {int(t['crops'])} colour + depth crops; threaded results identical "
        f"to the serial ones: {'yes' if same else 'NO'}"
    )
    print(f"  {'stage':<16} {'serial':>9}  {f'{jobs} threads':>9}  {'speed-up':>7}")
    seg_floor, f32, f16 = t["segmentation_floor"], t["emg_floor32"], t["emg_floor16"]
    _row(
        "segmentation",
        t["segmentation"],
        t["segmentation_par"],
        f"   floor {seg_floor:.3f} s (np.abs(emg).sum() of the int16 recordings): "
        f"{t['segmentation'] / seg_floor:.2f} x / {t['segmentation_par'] / seg_floor:.2f} x (target <= 3 x)",
    )
    _row(
        "sEMG features",
        t["emg"],
        t["emg_par"],
        f"   floor {f32:.3f} s (float32 trials as stored): {t['emg'] / f32:.2f} x / "
        f"{t['emg_par'] / f32:.2f} x (target <= 3 x); the int16 samples they were cut from "
        f"{f16:.3f} s: {t['emg'] / f16:.2f} x / {t['emg_par'] / f16:.2f} x",
    )
    per = 1e3 / max(t["crops"], 1)
    _row(
        "Kinect features",
        t["kinect"],
        t["kinect_par"],
        f"   {per * t['kinect']:.2f} / {per * t['kinect_par']:.2f} ms per crop (target <= 1 ms serial)",
    )
    print(f"  {'ADAG prediction':<16} {t['prediction']:7.3f} s")
    print(
        f"  him experiment's reading (read, segment, cut every recording): {t['load']:.2f} s serial, "
        f"{t['load_par']:.2f} s on {jobs} threads (segmentation overlapped with the next read); "
        f"segmentation wall-clock {t['load_seg']:.3f} s / {t['load_par_seg']:.3f} s"
    )
    total = t["segmentation"] + t["emg"] + t["kinect"] + t["prediction"]
    total_par = t["load_par_seg"] + t["emg_par"] + t["kinect_par"] + t["prediction"]
    print(
        f"  {'total':<16} {total:7.3f} s  {total_par:7.3f} s  {total / total_par:5.2f} x   (threads: as him "
        "experiment times it, its segmentation overlapped with reading; target <= 4 s; paper: 19.6 s for "
        "1000 trials, MATLAB 2018b on an i7-4790, another machine)"
    )


if __name__ == "__main__":
    main()
