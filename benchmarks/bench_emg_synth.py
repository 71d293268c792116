"""Realism, separability and speed of the synthetic sEMG generator (:mod:`him.emg.synth`).

Run ``python benchmarks/bench_emg_synth.py [--quick]``. It prints, for the default preset:

* rest RMS and active RMS range per channel (µV) and the median frequency per channel during activity
  (Welch PSD);
* generation speed in multiples of real time (16 channels at 4 kHz, one process);
* the accuracy of an RBF-SVC on per-trial per-channel RMS: within subject (5-fold CV) and across
  subjects (leave one subject out), with chance at 10 %.

It also defines the stand-in demonstrator used by the tests (:func:`motion_trajectory`): ten distinct
but partly similar canonical joint trajectories, one per motion of :data:`him.motions.MOTIONS`, built
from smooth bumps and oscillations on the joint groups each motion involves, with per-repetition
jitter of amplitude (±15 %), speed (±15 %) and timing.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from him.emg.subject import SubjectModel
from him.emg.synth import synthesize_emg
from him.joints import CANONICAL_JOINTS

FS_JOINTS = 100.0
_J = {n: i for i, n in enumerate(CANONICAL_JOINTS)}
_F4 = ("index", "middle", "ring", "little")

REST_POSTURE_DEG: dict[str, float] = {
    "thumb_cmc_abd": 15.0,
    "thumb_cmc_flex": 5.0,
    "thumb_mcp": 10.0,
    "thumb_ip": 10.0,
    **{f"{f}_mcp": 15.0 for f in _F4},
    **{f"{f}_pip": 15.0 for f in _F4},
    **{f"{f}_dip": 8.0 for f in _F4},
    **{f"{f}_mcp_abd": 0.0 for f in _F4},
}
"""Rest posture of the stand-in demonstrator, degrees: small flexion."""


def _bump(s: np.ndarray, a: float, b: float) -> np.ndarray:
    """Smooth 0→1→0 bump (sin²) on the normalised time ``s`` between ``a`` and ``b``, 0 elsewhere."""
    x = np.clip((s - a) / (b - a), 0.0, 1.0)
    return np.sin(np.pi * x) ** 2


def _plateau(s: np.ndarray, a: float, b: float, ramp: float = 0.15) -> np.ndarray:
    """Smooth rise at ``a``, hold, smooth fall ending at ``b`` (ramps of ``ramp``)."""
    up = np.sin(0.5 * np.pi * np.clip((s - a) / ramp, 0.0, 1.0)) ** 2
    down = np.sin(0.5 * np.pi * np.clip((b - s) / ramp, 0.0, 1.0)) ** 2
    return up * down


def _thumb(flex: np.ndarray, opp: np.ndarray | float = 0.0) -> dict[str, np.ndarray]:
    return {
        "thumb_mcp": 20 * flex,
        "thumb_ip": 25 * flex,
        "thumb_cmc_flex": 25 * opp + 5 * flex,
        "thumb_cmc_abd": 15 * opp + 0 * flex,
    }


def _finger(f: str, flex: np.ndarray, dip: float = 0.6, mcp: float = 1.0) -> dict[str, np.ndarray]:
    return {f"{f}_mcp": 35 * mcp * flex, f"{f}_pip": 35 * flex, f"{f}_dip": 35 * dip * flex}


def _pattern(motion: int, s: np.ndarray, env: np.ndarray, osc: float) -> dict[str, np.ndarray]:
    """Joint offsets in degrees from rest for motion ``motion`` on normalised time ``s`` ∈ [0, 1]."""
    out: dict[str, np.ndarray] = {}

    def add(d: dict[str, np.ndarray]) -> None:
        for k, v in d.items():
            out[k] = out.get(k, 0.0) + v

    w = 2 * np.pi * osc * s
    if motion == 0:  # pinch: thumb and index close and release
        add(_thumb(env, 0.8 * env))
        add(_finger("index", env))
    elif motion == 1:  # dynamic_tripod: hold a pen, small loops with T, I, M
        add(_thumb(0.5 * env + 0.25 * env * np.sin(w), 0.6 * env))
        add(_finger("index", 0.5 * env + 0.3 * env * np.sin(w + 2.1)))
        add(_finger("middle", 0.5 * env + 0.3 * env * np.sin(w + 4.2)))
    elif motion == 2:  # squeeze: all fingers, two compressions
        sq = _bump(s, 0.05, 0.5) + _bump(s, 0.5, 0.95)
        add(_thumb(0.8 * sq, env))
        for f in _F4:
            add(_finger(f, 1.1 * sq))
    elif motion == 3:  # twiddle: alternating thumb and index
        add(_thumb(0.4 * env + 0.4 * env * np.sin(w), 0.6 * env))
        add(_finger("index", 0.4 * env - 0.4 * env * np.sin(w), dip=1.0, mcp=0.4))
    elif motion == 4:  # rock: thumb against index+middle, back and forth
        r = np.sin(0.6 * w)
        add(_thumb(0.5 * env + 0.4 * env * r, 0.7 * env))
        add(_finger("index", 0.5 * env - 0.4 * env * r, mcp=1.4, dip=0.2))
        add(_finger("middle", 0.5 * env - 0.4 * env * r, mcp=1.4, dip=0.2))
    elif motion == 5:  # radial_roll: thread between thumb pad and radial side of the index
        add(_thumb(0.6 * env + 0.3 * env * np.sin(w), 0.4 * env))
        add(_finger("index", 0.6 * env, dip=0.3))
        out["index_mcp_abd"] = -12 * env * np.cos(w)
    elif motion == 6:  # index_roll: thumb rolls along the index
        add(_thumb(0.3 * env + 0.2 * env * np.sin(w), env * (0.3 + 0.7 * s)))
        add(_finger("index", 0.8 * env, dip=0.5))
    elif motion == 7:  # full_roll: index to little in sequence, thumb follows
        for i, f in enumerate(_F4):
            add(_finger(f, 0.9 * _bump(s, 0.05 + 0.2 * i, 0.35 + 0.2 * i)))
        add(_thumb(0.4 * env, env * (0.3 + 1.0 * s)))
    elif motion == 8:  # rotary_step: three steps, thumb and index+middle alternate
        th = sum(_bump(s, 0.05 + 0.3 * i, 0.2 + 0.3 * i) for i in range(3))
        fi = sum(_bump(s, 0.18 + 0.3 * i, 0.33 + 0.3 * i) for i in range(3))
        add(_thumb(0.9 * th, 0.5 * env))
        add(_finger("index", 0.8 * fi + 0.2 * env))
        add(_finger("middle", 0.8 * fi + 0.2 * env))
    elif motion == 9:  # linear_step: index and middle walk, tips first then towards the palm
        for i, f in enumerate(("index", "middle")):
            steps = sum(_bump(s, 0.05 + 0.22 * j + 0.11 * i, 0.2 + 0.22 * j + 0.11 * i) for j in range(4))
            add({f"{f}_dip": 30 * steps * (1 - s), f"{f}_pip": 35 * steps, f"{f}_mcp": 40 * steps * s})
        add(_thumb(0.3 * env, 0.5 * env))
    else:
        raise ValueError(f"motion id must be 0–9, got {motion}")
    return out


def motion_trajectory(motion: int, rng: np.random.Generator, fs: float = FS_JOINTS) -> np.ndarray:
    """One repetition of ``motion`` (0–9): (k, 20) canonical joint angles in radians at ``fs`` Hz.

    A trial lasts 2–3 s; the movement starts 0.15–0.35 s in, lasts 1.4–2.2 s scaled by a ±15 % speed
    jitter, with ±15 % amplitude jitter, then the hand returns to :data:`REST_POSTURE_DEG`.
    """
    duration = rng.uniform(2.0, 3.0)
    k = round(duration * fs)
    t = np.arange(k) / fs
    onset = rng.uniform(0.15, 0.35)
    length = min(1.8 * rng.uniform(0.85, 1.15), duration - onset - 0.1)
    s = np.clip((t - onset) / length, 0.0, 1.0)
    env = _plateau(s, 0.0, 1.0)
    osc = rng.uniform(3.5, 4.5) * length / 1.8
    offsets = _pattern(motion, s, env, osc)
    gain = rng.uniform(0.85, 1.15)
    q = np.tile(np.deg2rad([REST_POSTURE_DEG[j] for j in CANONICAL_JOINTS]), (k, 1))
    for name, v in offsets.items():
        q[:, _J[name]] += np.deg2rad(gain * rng.uniform(0.9, 1.1) * v)
    q += np.deg2rad(0.3) * rng.standard_normal(20)  # posture differs a little between repetitions
    return q


def trial_rms(
    subjects: list[SubjectModel], n_reps: int, rng: np.random.Generator, fs: float = 4000.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-trial per-channel RMS (µV) for every subject × motion × repetition.

    Returns:
        ``(X, y, groups)``: (n_trials, n_channels) RMS, motion ids, subject ids.
    """
    xs, ys, gs = [], [], []
    for subj in subjects:
        for motion in range(10):
            for _ in range(n_reps):
                q = motion_trajectory(motion, rng)
                emg = synthesize_emg(q, CANONICAL_JOINTS, FS_JOINTS, subj, rng=rng, fs=fs).uV
                xs.append(np.sqrt(np.mean(emg.astype(np.float64) ** 2, axis=0)))
                ys.append(motion)
                gs.append(subj.subject_id)
    return np.array(xs), np.array(ys), np.array(gs)


def svc_accuracies(x: np.ndarray, y: np.ndarray, groups: np.ndarray) -> tuple[float, float]:
    """Mean within-subject 5-fold CV accuracy and leave-one-subject-out accuracy of an RBF-SVC."""
    from sklearn.model_selection import LeaveOneGroupOut, StratifiedKFold, cross_val_score
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    model = make_pipeline(StandardScaler(), SVC(kernel="rbf"))
    within = [
        cross_val_score(
            model, x[groups == g], y[groups == g], cv=StratifiedKFold(5, shuffle=True, random_state=0)
        ).mean()
        for g in np.unique(groups)
    ]
    cross = cross_val_score(model, x, y, groups=groups, cv=LeaveOneGroupOut()).mean()
    return float(np.mean(within)), float(cross)


def _realism(subject: SubjectModel, rng: np.random.Generator) -> None:
    from scipy.signal import welch

    fs = 4000.0
    rest = np.tile(np.deg2rad([REST_POSTURE_DEG[j] for j in CANONICAL_JOINTS]), (500, 1))
    rest_uv = synthesize_emg(rest, CANONICAL_JOINTS, FS_JOINTS, subject, rng=rng).uV
    rest_rms = np.sqrt(np.mean(rest_uv.astype(np.float64) ** 2, axis=0))
    active = np.array(
        [
            np.sqrt(
                np.mean(
                    synthesize_emg(
                        motion_trajectory(m, rng), CANONICAL_JOINTS, FS_JOINTS, subject, rng=rng
                    ).uV
                    ** 2.0,
                    axis=0,
                )
            )
            for m in range(10)
        ]
    )
    sq = motion_trajectory(2, rng)
    f, p = welch(
        synthesize_emg(sq, CANONICAL_JOINTS, FS_JOINTS, subject, rng=rng).uV, fs=fs, nperseg=1024, axis=0
    )
    c = np.cumsum(p, axis=0)
    mdf = f[np.argmax(c >= c[-1] / 2, axis=0)]
    print(f"{'ch':>3} {'rest RMS µV':>12} {'active RMS µV (min–max over motions)':>38} {'MDF Hz':>7}")
    for ch in range(subject.n_channels):
        print(
            f"{ch:>3} {rest_rms[ch]:>12.2f} {active[:, ch].min():>18.1f} – {active[:, ch].max():<17.1f}"
            f" {mdf[ch]:>7.1f}"
        )


def _speed(subject: SubjectModel, rng: np.random.Generator, seconds: float) -> float:
    parts = [motion_trajectory(m % 10, rng) for m in range(int(seconds / 2.5) + 1)]
    q = np.concatenate(parts)
    synthesize_emg(q[:200], CANONICAL_JOINTS, FS_JOINTS, subject, rng=rng)  # warm the filter caches
    t0 = time.perf_counter()
    synthesize_emg(q, CANONICAL_JOINTS, FS_JOINTS, subject, rng=rng)
    return q.shape[0] / FS_JOINTS / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer subjects, repetitions and seconds")
    parser.add_argument("--difficulty", default="default", help="easy, default or hard")
    args = parser.parse_args()
    n_subjects, n_reps, seconds = (3, 6, 60.0) if args.quick else (4, 10, 300.0)
    rng = np.random.default_rng(2022)
    subjects = [SubjectModel.sample(i, 7, args.difficulty) for i in range(n_subjects)]
    print(f"difficulty {args.difficulty!r}, subject 0")
    _realism(subjects[0], rng)
    print(
        f"speed: {_speed(subjects[0], rng, seconds):.0f}× real time "
        f"({subjects[0].n_channels} ch at 4 kHz, {seconds:.0f} s of signal, one process)"
    )
    t0 = time.perf_counter()
    x, y, g = trial_rms(subjects, n_reps, rng)
    within, cross = svc_accuracies(x, y, g)
    print(
        f"RBF-SVC on per-trial RMS, {n_subjects} subjects × 10 motions × {n_reps} reps "
        f"({time.perf_counter() - t0:.1f} s): within-subject {100 * within:.1f} %, "
        f"cross-subject (LOSO) {100 * cross:.1f} %, chance 10 %"
    )


if __name__ == "__main__":
    from threadpoolctl import threadpool_limits  # installed with scikit-learn

    with threadpool_limits(1):  # one core: the figure a worker of a parallel data generation sees
        main()
