"""Protocols benchmark: real Myo recordings across sessions, window mode, default against tuned (C, γ).

    python benchmarks/bench_protocols.py [--quick] [--full-search] [--n-jobs N] [--fcm-dataset DIR]

Data: the Myo armband recordings of ``shared/data/real/myo_readings_wrist`` (8 channels, 200 Hz,
seven gestures, six 5 s blocks of each per session), the five participants recorded in three sessions
(12345, 21547, 45612, 54321, 78945; right hand). Protocol ``cross-session``: each participant's model
is trained on session 1 and tested on sessions 2 and 3. Window mode: 0.2 s windows every 0.05 s inside
each gesture block, one decision per window; the paper's six features (MAV, WL, RMS, AAC, ZC, SSC) per
channel; ADAG, OvO, LDA and KNN.

Side by side, on the same folds: (C, γ) = (1, 1/n_features) against the grid search of
:func:`him.classify.grid_search` inside each training session, its inner folds grouped by gesture block
(the windows of one block never on both sides of an inner split), which sees every 4th window of each
block (non-overlapping windows, the default ``search_stride``); and the causal vote over 5 windows.
``--full-search`` adds the search on every window (``search_stride=1``, about 14 min per participant)
beside it: run times and chosen (C, γ) side by side.
Each accuracy has its 95 % interval, the bootstrap over gesture blocks (the windows of a block are
correlated), and its decisions (windows / blocks). ``--quick``: one participant, windows every 0.2 s
(no overlap), for CI-sized runs.

``--fcm-dataset DIR`` also runs the paper's within-subject protocol (trial mode, hybrid features) on a
data set made by ``him generate --preset paper``, for the paper's FCM beside the class-seeded FCM.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

from him.data import list_myo_recordings, load_myo_recording
from him.errors import HimError
from him.evaluation import ExperimentConfig, ExperimentResult, format_accuracy, paper_accuracy, run_experiment

PARTICIPANTS = ("12345", "21547", "45612", "54321", "78945")
CLASSIFIERS = ("adag", "ovo", "lda", "knn")


def _run(recordings, cfg: ExperimentConfig) -> tuple[ExperimentResult, float]:
    t0 = time.perf_counter()
    result = run_experiment(recordings, cfg)
    return result, time.perf_counter() - t0


def _myo(args: argparse.Namespace) -> None:
    chosen = PARTICIPANTS[:1] if args.quick else PARTICIPANTS
    try:
        files = [f for f in list_myo_recordings() if f.hand == "right" and f.participant in chosen]
    except HimError as err:
        print(f"skipped: {err}")
        return
    recordings = [load_myo_recording(f.path) for f in files]
    base = ExperimentConfig(
        protocols=("cross-session",),
        modalities=("semg",),
        classifiers=CLASSIFIERS,
        mode="window",
        window_s=0.2,
        step_s=0.2 if args.quick else 0.05,
        n_orders=0,
        n_jobs=args.n_jobs,
    )
    runs = {
        "default (C, γ)": base,
        "default, vote 5": dataclasses.replace(base, vote=5),
        "grid search": dataclasses.replace(base, grid_search=True),
    }
    if args.full_search:
        runs["search, all windows"] = dataclasses.replace(base, grid_search=True, search_stride=1)
    print(
        f"Myo cross-session (session 1 -> 2, 3), {len(chosen)} participant(s), {len(recordings)} recordings; "
        f"window mode {base.window_s:g} s every {base.step_s:g} s; semg, the paper's six features"
    )
    results = {}
    for name, cfg in runs.items():
        results[name], seconds = _run(recordings, cfg)
        print(f"  {name}: {seconds:.1f} s")
    r0 = results["default (C, γ)"]
    print(f"classes: {', '.join(r0.label_names)}")
    print("accuracy [95 % CI, bootstrap over blocks] (n windows / blocks), and grid / default ratio:")
    for k in CLASSIFIERS:
        print(f"  {k}")
        for name, r in results.items():
            ratio = r.accuracy("cross-session", "semg", k) / r0.accuracy("cross-session", "semg", k)
            print(f"    {name:16s} {format_accuracy(r, 'cross-session', 'semg', k)}  ratio {ratio:.3f}")
        for name, r in results.items():
            pairs = r.by_session_pair("cross-session", "semg", k)
            cells = ", ".join(f"{a}->{b} {100 * acc:.1f} %" for a, b, acc, _ in pairs)
            print(f"    {name:16s} per session: {cells}")
    print(f"default γ = 1/{r0.records[0].gamma ** -1:.0f}; (C, γ) chosen per participant:")
    for name in (n for n in results if n.startswith(("grid", "search"))):
        adag = (rec for rec in results[name].records if rec.classifier == "adag")
        chosen = {rec.test_subject: (rec.C, rec.gamma) for rec in adag}
        cells = ", ".join(f"{s}: ({c:.3g}, {g:.3g})" for s, (c, g) in sorted(chosen.items()))
        print(f"  {name:20s} {cells}")


def _fcm(args: argparse.Namespace) -> None:
    cfg = ExperimentConfig(
        protocols=("within",),
        modalities=("hybrid",),
        classifiers=("adag", "fcm", "fcm_seeded", "lda"),
        n_orders=0,
        n_jobs=args.n_jobs,
    )
    result, seconds = _run(args.fcm_dataset, cfg)
    print(
        f"paper preset, within-subject {result.config.n_splits}-fold CV, hybrid features ({seconds:.1f} s):"
    )
    for k in cfg.classifiers:
        paper = paper_accuracy("hybrid", k)
        shown = "—" if paper is None else f"{100 * paper:.2f} %"
        print(f"  {k:10s} paper {shown:>8}  ours {format_accuracy(result, 'within', 'hybrid', k)}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one participant, non-overlapping windows")
    parser.add_argument(
        "--full-search", action="store_true", help="also the search on every window (search_stride=1; slow)"
    )
    parser.add_argument("--n-jobs", type=int, default=None, help="joblib workers over folds")
    parser.add_argument("--fcm-dataset", default=None, help="a 'him generate --preset paper' data set")
    args = parser.parse_args()
    _myo(args)
    if args.fcm_dataset:
        _fcm(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
