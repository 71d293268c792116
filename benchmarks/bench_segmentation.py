"""Segmentation (Eq. 12–15) against ground truth, on the synthetic ``paper`` preset and the real Myo data.

Run ``python benchmarks/bench_segmentation.py [--dataset /tmp/paper] [--myo-root DIR] [--quick]
[--only real|defaults]``.

(c) The library defaults before and after (``--only real``: the Myo part of it alone; ``--only
defaults``: (c) alone). *Before* is the default path of the earlier releases: the recording's channels
high-passed at 20 Hz one by one, then :func:`him.emg.segmentation.segment` with Eq. 12 on the first 3 s
clipped to the paper's 30–100 µV per channel (·√C). *After* is :func:`him.recognition.trials.
segment_recording` with its defaults: the channel sum high-passed, Eq. 12 on the rest-labelled samples
(the median over 3 s windows), the µV clip for sEMG in µV and the rest clip for counts
(:mod:`him.emg.calibration`); Eq. 12 from the rest unclipped is shown between them. On every shared Myo
recording (``right_hand/*.npz`` and ``left_hand/*.npz``, all 51; raw counts, cue-based labels) the
figures are those of :func:`him.emg.segmentation_eval.evaluate_cued_segmentation`: detection of the
gesture blocks (matched one to one, overlap ≥ 0.5 s, blocks extended 0.5 s past their cue for the
reaction time) and the share of rest under false segments (targets ≥ 90 % and ≤ 3 %), pooled over the
recordings, with the share of rest outside the blocks under any segment beside them. On the synthetic
data set (µV) the two paths must give the same segments: the figures of (a) unchanged.

Data: (a) needs a synthetic data set (``--dataset``; by default ``/tmp/paper``, made by ``him generate
--preset paper --out /tmp/paper``) and (b) the real Myo recordings (``--myo-root``; by default
``$HIM_REAL_DATA/myo_readings_wrist``). A part whose default data are absent is skipped with a note
(with ``--quick``, (a) generates the two-subject ``mini`` preset in a temporary folder instead); a
path given explicitly that holds no data is an error (exit code 2). The run never ends in a traceback
for missing data.

(a) Synthetic data set: each subject's sEMG goes through :func:`him.emg.filters.filter_emg` (the causal
20–450 Hz band-pass + notch used online), then :func:`him.emg.segmentation.segment` (threshold of Eq. 12 on
the first 3 s, which are rest in the protocol), scored by :func:`him.emg.segmentation_eval.
evaluate_segmentation` against ``rec.trials`` with rest taken from ``rec.emg_label``. Targets:
detection ≥ 98 %, median |onset error| ≤ 50 ms, false segments in rest ≤ 1 % (fraction of rest samples
covered by segments that overlap no trial). The library defaults are scored first; then a small grid
of documented settings: ``threshold_uV`` (the Eq. 12 value clipped to 30–100 µV per channel, i.e.
``[30, 100]·√C`` for the sum of C channels, as by default, or the same rule unclipped), ``window_s``,
``hold_s``, ``min_duration_s`` and ``wave_ratio``. The best setting is chosen on the first half of the
subjects and reported on the other half too, so its figures are not only those it was picked for.
Ranking: targets met, then ``detection − false_rest − split share``, then the smaller median onset
error. The settings, their scores pooled over recordings and their ranking are in
:mod:`_segmentation_scores`.

(b) Real Myo recordings (right hand, session 1; four participants with ``--quick``): each gesture file
(``gesture_file`` 1–7, about 60 s, rest and the gesture alternating every 5 s, rest first) is
high-passed by ``filter_emg`` at the file's rate estimated from its 5 s blocks (only the 20 Hz high-pass
and the 50 Hz notch remain below Nyquist) and segmented on its own; the ground truth is the non-rest
label blocks (:func:`him.emg.segmentation_eval.ground_truth_from_labels`). File 0 (all rest, with small
movements) gives the false segments per minute of pure rest. The data are raw signed 8-bit counts
(no stated unit), so the Eq. 12 clip of 30–100 "µV" per channel (85–283 for the 8-channel sum) acts
in counts.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _segmentation_scores import (
    DEFAULT,
    Config,
    best_setting,
    pool,
    rank,
    report,
    row,
    segment_all,
    settings_grid,
)
from tqdm import tqdm

from him.data import MYO_ROOT, is_dataset, list_myo_recordings, load_myo_recording, open_dataset
from him.emg.filters import filter_emg
from him.emg.segmentation import segment
from him.emg.segmentation_eval import (
    SegmentationScore,
    evaluate_cued_segmentation,
    evaluate_segmentation,
    ground_truth_from_labels,
)
from him.errors import HimError
from him.recognition.trials import segment_recording

DEFAULT_DATASET = Path("/tmp/paper")


def synthetic(dataset: Path, quick: bool) -> None:
    ds = open_dataset(dataset)
    n = min(len(ds), 2) if quick else len(ds)
    configs = settings_grid(quick, myo=False)
    per_subject: dict[str, dict[Config, SegmentationScore]] = {}
    t0 = time.perf_counter()
    for i in tqdm(range(n), desc="subjects", leave=False):
        rec = ds.read(i, load_frames=False)
        x = filter_emg(rec.emg_uV(), rec.fs)
        scores, thr = segment_all(x, rec.fs, configs, rec.emg_label, rec.trials)
        per_subject[f"subject {rec.subject_id}"] = scores
        tqdm.write(
            f"subject {rec.subject_id}: Eq. 12 threshold {thr['eq12_unclipped']:.1f} µV unclipped, "
            f"{thr['eq12']:.1f} µV after the clip (30–100 µV per channel × √C)"
        )
        del x
    print(
        f"\n(a) synthetic data set {dataset}: {n} subjects, {len(configs)} settings, "
        f"{time.perf_counter() - t0:.0f} s"
    )
    report("library defaults", per_subject, DEFAULT)
    units = list(per_subject)
    tune, held = units[: max(1, len(units) // 2)], units[max(1, len(units) // 2) :]
    best = best_setting(per_subject, tune, configs)
    report(f"best setting, chosen on {', '.join(tune)}", per_subject, best)
    if held:
        print(row("held-out", pool([per_subject[u][best] for u in held])) + f"  ({', '.join(held)})")
    print("\n  all settings (pooled over subjects):")
    for c in sorted(configs, key=lambda c: rank(pool([s[c] for s in per_subject.values()])), reverse=True):
        print("  " + c.label() + " |" + row("", pool([s[c] for s in per_subject.values()]))[10:])


Scores = dict[Config, SegmentationScore]


def _myo_file(path: Path, configs: list[Config]) -> tuple[str, float, list[Scores], list[Scores]]:
    rec = load_myo_recording(path)
    with np.load(path, allow_pickle=False) as z:
        gfile = z["gesture_file"]
    fs = float(rec.attrs["fs_estimated_hz"] or rec.fs)
    gestures: list[Scores] = []
    rest_only: list[Scores] = []
    for g in np.unique(gfile):
        rows = np.flatnonzero(gfile == g)
        lab = rec.emg_label[rows].astype(np.int64)
        if lab[: int(3.0 * fs)].max() != -1:
            tqdm.write(f"{path.name} file {g}: does not start with 3 s of rest, skipped")
            continue
        x = filter_emg(rec.emg[rows].astype(np.float64), fs)
        scores, _ = segment_all(x, fs, configs, lab, ground_truth_from_labels(lab))
        (gestures if scores[DEFAULT].n_trials else rest_only).append(scores)
    return rec.attrs["participant"], fs, gestures, rest_only


def _mean_std(values: list[float], scale: float, unit: str, digits: int = 1) -> str:
    v = scale * np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return f"{v.mean():.{digits}f} ± {v.std(ddof=1) if v.size > 1 else 0.0:.{digits}f} {unit}"


def myo(root: Path | None, quick: bool) -> None:
    files = [f for f in list_myo_recordings(root) if f.hand == "right" and f.session == 1]
    files = files[:4] if quick else files
    configs = settings_grid(quick, myo=True)
    per_part: dict[str, dict[Config, list[SegmentationScore]]] = {}
    rest_files: dict[str, dict[Config, list[SegmentationScore]]] = {}
    fs_all = []
    for f in tqdm(files, desc="Myo files", leave=False):
        part, fs, gestures, rest_only = _myo_file(f.path, configs)
        fs_all.append(fs)
        per_part[part] = {c: [s[c] for s in gestures] for c in configs}
        rest_files[part] = {c: [s[c] for s in rest_only] for c in configs}
    print(
        f"\n(b) real Myo recordings, right hand session 1: {len(files)} participants, gesture files 1–7 "
        f"each; estimated rate {min(fs_all):.0f}–{max(fs_all):.0f} Hz"
    )
    units = list(per_part)
    # no targets here: rank by detection − false share of rest − split share only
    best = max(configs, key=lambda c: rank(pool([s for u in units for s in per_part[u][c]]))[1])
    for name, c in (("library defaults", DEFAULT), ("best setting (chosen on all participants)", best)):
        pooled = {u: pool(per_part[u][c]) for u in units}
        overall = pool([s for u in units for s in per_part[u][c]])
        rest = pool([s for u in units for s in rest_files[u][c]])
        print(f"\n{name}\n  {c.label()}")
        for u in units:
            print(row(u, pooled[u]))
        print(row("overall", overall))
        pct = ", ".join(f"{1000 * v:.0f}" for v in overall["onset_pct"])
        print(f"  signed onset error, percentiles 5/25/50/75/95: {pct} ms")
        print(
            "  per participant (mean ± std): detection "
            + _mean_std([p["detection"] for p in pooled.values()], 100, "%")
            + ", median |onset| "
            + _mean_std([p["onset"] for p in pooled.values()], 1000, "ms", 0)
            + ", false in rest "
            + _mean_std([p["false_rest"] for p in pooled.values()], 100, "%", 2)
            + ", split trials "
            + _mean_std([p["split_share"] for p in pooled.values()], 100, "%")
        )
        print(
            f"  rest-only file 0: {rest['n_false']} false segments, {rest['false_per_min']:.2f}/min, "
            f"{100 * rest['false_rest']:.2f} % of its samples"
        )


TARGET_CUED_DETECTION = 0.90
TARGET_CUED_FALSE_REST = 0.03


def _old_default(rec) -> list:
    """The earlier default path: every channel high-passed, Eq. 12 on the first 3 s, the µV clip."""
    return segment(filter_emg(rec.emg_uV(), rec.fs, (20.0, None), notch_hz=None), rec.fs)


_PATHS = {
    "before (per-channel high-pass, first 3 s, µV clip)": _old_default,
    "Eq. 12 from the rest labels, unclipped": lambda rec: segment_recording(rec, clip_uV=None),
    "after (library defaults: segment_recording)": segment_recording,
}


def real_defaults(root: Path | None, quick: bool) -> None:
    try:
        files = list_myo_recordings(root)
    except HimError as exc:
        if root is not None:  # a folder given explicitly that is not one
            raise
        print(f"\n(c) library defaults on real data skipped: no real Myo data ({exc}); pass --myo-root DIR")
        return
    files = files[:6] if quick else files
    pooled = {name: np.zeros(6) for name in _PATHS}
    print(f"\n(c) library defaults on the shared Myo recordings: {len(files)} files (right and left hand)")
    print(f"  {'recording':<16}" + "".join(f" | det / false-in-rest  {i}" for i in range(len(_PATHS))))
    for f in tqdm(files, desc="Myo recordings", leave=False):
        rec = load_myo_recording(f.path)
        cells = []
        for name, path in _PATHS.items():
            c = evaluate_cued_segmentation(path(rec), rec.emg_label, rec.fs)
            busy = c.busy_rest_fraction * c.rest_samples
            pooled[name] += (c.n_detected, c.n_blocks, c.false_rest_samples, c.rest_samples, busy, c.n_merged)
            cells.append(f"{c.n_detected:3d}/{c.n_blocks} {100 * c.false_rest_fraction:5.2f} %")
        tqdm.write(f"  {f.hand[0]} {f.path.stem:<14}" + "".join(f" | {cell:>18}     " for cell in cells))
    for i, (name, p) in enumerate(pooled.items()):
        det, false = p[0] / p[1], p[2] / p[3]
        ok = det >= TARGET_CUED_DETECTION and false <= TARGET_CUED_FALSE_REST
        print(
            f"  [{i}] {name:<52} detection {100 * det:5.1f} %  false in rest {100 * false:5.2f} %  "
            f"rest under any segment {100 * p[4] / p[3]:5.2f} %  merged {int(p[5])}"
            + ("   → PASS ≥ 90 % / ≤ 3 %" if ok else "   → MISS ≥ 90 % / ≤ 3 %")
        )


def synthetic_defaults(dataset: Path, quick: bool) -> None:
    ds = open_dataset(dataset)
    n = min(len(ds), 2) if quick else len(ds)
    same, scores = 0, {"before": [], "after": []}
    for i in tqdm(range(n), desc="subjects", leave=False):
        rec = ds.read(i, load_frames=False)
        before, after = _old_default(rec), segment_recording(rec)
        same += before == after
        for key, segs in (("before", before), ("after", after)):
            scores[key].append(
                evaluate_segmentation(segs, rec.trials, rec.n_samples, rec.fs, labels=rec.emg_label)
            )
    print(f"\n(c) library defaults on the synthetic data set {dataset}: {n} subjects")
    for key in scores:
        print(row(key, pool(scores[key])))
    print(f"  identical segments (start, stop, peak) before and after: {same} of {n} subjects")


def _quick_dataset(tmp: Path) -> Path:
    """The ``mini`` preset (2 subjects × 10 motions × 2 repetitions), sEMG and depth only."""
    from teleop.generate.dataset import generate_dataset
    from teleop.generate.protocol import get_preset

    out = tmp / "mini"
    generate_dataset(get_preset("mini").replace(store_rgb=False), out, n_jobs=1, progress=False)
    return out


def _run_synthetic(dataset: Path | None, quick: bool) -> None:
    if dataset is not None:
        synthetic(dataset, quick)  # a path given explicitly: its errors are reported by main
        return
    if is_dataset(DEFAULT_DATASET):
        synthetic(DEFAULT_DATASET, quick)
        return
    if not quick:
        print(
            f"\n(a) skipped: no data set at {DEFAULT_DATASET}; make it with "
            f"'him generate --preset paper --out {DEFAULT_DATASET}' or pass --dataset DIR "
            "(with --quick a small one is generated)"
        )
        return
    print(f"\n(a) no data set at {DEFAULT_DATASET}: generating the mini preset (2 subjects) in a temp folder")
    try:
        with tempfile.TemporaryDirectory(prefix="bench_segmentation.") as tmp:
            synthetic(_quick_dataset(Path(tmp)), quick)
    except ImportError as exc:  # the simulator (teleop) is not installed
        print(f"(a) skipped: cannot generate a data set without the simulator ({exc})")


def _run_myo(root: Path | None, quick: bool) -> None:
    if root is None:
        try:
            list_myo_recordings(None)
        except HimError as exc:
            print(f"\n(b) skipped: no real Myo data ({exc}); pass --myo-root DIR")
            return
    myo(root, quick)


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Segmentation (Eq. 12-15) against ground truth, on a synthetic data set (the paper "
        "preset, or with --quick a generated mini one) and on the real Myo recordings. A part whose "
        "default data are absent is skipped with a note."
    )
    parser.add_argument(
        "--dataset",
        type=Path,
        default=None,
        help=f"synthetic data set (default {DEFAULT_DATASET} if present)",
    )
    parser.add_argument(
        "--myo-root", type=Path, default=None, help=f"the myo_readings_wrist folder (default {MYO_ROOT})"
    )
    parser.add_argument("--quick", action="store_true", help="2 subjects, 4 Myo participants, small grid")
    parser.add_argument("--skip-synthetic", action="store_true", help="only the Myo part")
    parser.add_argument(
        "--only",
        choices=("real", "defaults"),
        default=None,
        help="real: the library defaults before/after on every Myo recording; defaults: that and the "
        "synthetic data set's before/after",
    )
    args = parser.parse_args()
    try:
        if args.only is None:
            if not args.skip_synthetic:
                _run_synthetic(args.dataset, args.quick)
            _run_myo(args.myo_root, args.quick)
        if args.only == "defaults" or (args.only is None and not args.skip_synthetic):
            path = args.dataset or DEFAULT_DATASET
            if is_dataset(path):
                synthetic_defaults(path, args.quick)
            else:
                print(f"\n(c) synthetic before/after skipped: no data set at {path} (pass --dataset DIR)")
        real_defaults(args.myo_root, args.quick)
    except HimError as exc:  # a data set or Myo folder given explicitly that is not one
        print(f"bench_segmentation: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bench_segmentation: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
