"""Realism of the synthetic sensors, side by side with real recordings measured in the same run.

Run ``python benchmarks/bench_realism.py [--quick] [--only emg] [--dataset DIR]``.

One function per section, each printing its own table (the statistics are computed by
:mod:`_realism_measures`):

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

* ``depth`` (:func:`depth_section`): the real Kinect v1 hand crops of ``../shared/data/real/
  asl_kinect_depth`` (Pugeault & Bowden 2011, user A, mirrored as OpenNI delivers them) against
  synthetic crops rendered now by :class:`teleop.sim.kinect.KinectCamera` on the desk scene, the
  demonstrator performing each motion on the reference hand (frames spread over each trial). Per
  frame, on a tight square crop of the same size (:data:`_realism_measures.DEPTH_CROP_PX`) centred on
  the hand:

  - hand mask from depth: readings within :data:`_realism_measures.HAND_DEPTH_MM` of the nearest (2nd
    percentile) reading, its largest connected component; the silhouette is the mask with its holes filled;
  - plane-residual SD in 3×3 windows whose 9 pixels all lie on the hand (least-squares plane, 6 dof),
    mm; interior pixels (all 4 neighbours on the hand) equal to all 4 neighbours; mask raggedness
    (pixels a 3×3 majority filter changes, per boundary pixel); no-reading pixels inside the silhouette;
  - projector shadow: per row, the run of no-reading pixels right beside the hand on each side, up to
    a reading behind the hand; the side of the longer mean run, and the median of its non-empty runs
    against the parallax ``f·b (1/z_hand − 1/z_behind)`` (z_behind: the first reading past the run);
    what lies behind the hand: z_behind − z_hand. Measured on the whole frame (the real crop, the
    synthetic 200 × 200 crop), which a tight crop would cut.

  The medians over frames are printed; bounds: each synthetic statistic within ×1.5 of the real one,
  holes ≤ 2 × real + 0.5 points, the shadow on the real frames' side.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
from _realism_measures import (
    DEPTH_CROP_PX,
    DEVICE_FS,
    depth_stats,
    emg_stats,
    mask_to,
    median_frequency,
    to_device,
    true_runs,
)

from him.data.real import list_myo_recordings, load_myo_recording
from him.data.recording import Recording
from him.errors import DataFormatError
from him.motions import REST_LABEL

CORRELATION_BOUND = 0.15
"""Largest allowed difference between synthetic and real median correlations."""
MDF_BOUNDS_HZ = (60.0, 130.0)
"""Allowed median frequency of the synthetic signal at its own rate, Hz."""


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
            float(np.median(median_frequency(uv[a:b], rec.fs)))
            for a, b in true_runs(active)
            if b - a >= rec.fs / 2
        ]
        y = to_device(uv, rec.fs)
        yield y, mask_to(active, rec.fs, y.shape[0], DEVICE_FS), DEVICE_FS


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


# ------------------------------------------------------------------------------------------ depth


def real_depth_frames(quick: bool) -> Iterable[np.ndarray]:
    """The real ASL Kinect v1 hand crops (uint16 mm); every 4th frame with ``quick``."""
    from PIL import Image

    root = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "real" / "asl_kinect_depth"
    paths = sorted(root.glob("A/*/depth_*.png"))
    if not paths:
        raise SystemExit(f"real Kinect crops unavailable: no PNG under {root.resolve()}")
    for p in paths[:: 4 if quick else 1]:
        yield np.asarray(Image.open(p)).astype(np.uint16)


def synthetic_depth_frames(args: argparse.Namespace) -> Iterable[np.ndarray]:
    """Palm-centred 200 × 200 crops of the demonstrator performing each motion (uint16 mm)."""
    from him.motions import MOTIONS
    from teleop.generate.demonstrator import perform, pose_scene
    from teleop.sim.hand import HandModel
    from teleop.sim.ik import FingertipIK
    from teleop.sim.kinect import KinectCamera

    hand = HandModel()
    ik = FingertipIK(hand.model, dt=0.01)
    phases = (0.3, 0.7) if args.quick else (0.1, 0.3, 0.5, 0.7, 0.9)
    with KinectCamera(hand.model, rng=args.seed) as camera:
        for m in MOTIONS:
            trial = perform(hand, ik, m.id)
            for ph in phases:
                i = min(int(ph * (len(trial.t) - 1)), len(trial.t) - 1)
                pose = trial.primitive.object_pose(trial.t[i : i + 1])
                pose_scene(hand, trial.q[i], m.object, None if pose is None else pose[0])
                mujoco_forward(hand)
                yield camera.render_crop(hand.data, rgb=False).depth_mm


def mujoco_forward(hand: object) -> None:
    import mujoco

    mujoco.mj_forward(hand.model, hand.data)  # type: ignore[attr-defined]


def _median_stats(frames: Iterable[np.ndarray]) -> tuple[dict[str, float], int]:
    rows = [s for s in map(depth_stats, frames) if s is not None]
    return {k: float(np.nanmedian([r[k] for r in rows])) for k in rows[0]}, len(rows)


def depth_section(args: argparse.Namespace) -> None:
    """Print the depth table: real Kinect v1 hand crops against synthetic ones, same statistics."""
    t0 = time.perf_counter()
    real, n_real = _median_stats(real_depth_frames(args.quick))
    t1 = time.perf_counter()
    synth, n_synth = _median_stats(synthetic_depth_frames(args))
    t2 = time.perf_counter()
    print(
        f"Kinect depth: real Kinect v1 ASL crops ({n_real} frames, {t1 - t0:.1f} s) vs synthetic "
        f"(demonstrator, {n_synth} frames, seed {args.seed}, {t2 - t1:.1f} s); medians over frames of "
        f"{DEPTH_CROP_PX}×{DEPTH_CROP_PX} px crops around the hand"
    )

    def ratio(key: str) -> str:
        r, s = real[key], synth[key]
        return "ok" if r > 0 and 1 / 1.5 <= s / r <= 1.5 else "OUT"

    hole_ok = "ok" if synth["holes"] <= 2 * real["holes"] + 0.005 else "OUT"
    side = {1.0: "right", 0.0: "left"}
    rows = [
        (
            "plane-residual SD, 3×3 on the hand, mm",
            real["resid_mm"],
            synth["resid_mm"],
            "×1.5",
            ratio("resid_mm"),
        ),
        ("interior px equal to all 4 neighbours", real["equal4"], synth["equal4"], "×1.5", ratio("equal4")),
        ("mask raggedness (per boundary px)", real["ragged"], synth["ragged"], "×1.5", ratio("ragged")),
        ("no-reading px inside silhouette, %", 100 * real["holes"], 100 * synth["holes"], "2r+0.5", hole_ok),
        (
            "projector shadow side",
            side[round(real["shadow_right"])],
            side[round(synth["shadow_right"])],
            "same",
            "ok" if round(real["shadow_right"]) == round(synth["shadow_right"]) else "OUT",
        ),
        ("shadow width, px", real["shadow_px"], synth["shadow_px"], "", ""),
        (
            "  parallax f·b(1/z_hand − 1/z_behind), px",
            real["shadow_pred_px"],
            synth["shadow_pred_px"],
            "",
            "",
        ),
        ("hand depth, m", real["z_hand_m"], synth["z_hand_m"], "", ""),
        ("behind the hand (z_behind − z_hand), m", real["behind_m"], synth["behind_m"], "", "scene"),
    ]
    print(f"| {'statistic':<44} | {'real Kinect':>11} | {'synthetic':>11} | {'bound':>6} | {'':>5} |")
    print(f"|{'-' * 46}|{'-' * 13}|{'-' * 13}|{'-' * 8}|{'-' * 7}|")
    for name, r, s, bound, verdict in rows:
        fr = r if isinstance(r, str) else f"{r:.3f}"
        fs = s if isinstance(s, str) else f"{s:.3f}"
        print(f"| {name:<44} | {fr:>11} | {fs:>11} | {bound:>6} | {verdict:>5} |")


SECTIONS: dict[str, Callable[[argparse.Namespace], None]] = {"emg": emg_section, "depth": depth_section}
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
