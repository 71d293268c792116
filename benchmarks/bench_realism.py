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

* ``depth`` (:func:`depth_section`): the real Kinect v1 hand crops of ``../shared/data/real/
  asl_kinect_depth`` (Pugeault & Bowden 2011, user A, mirrored as OpenNI delivers them) against
  synthetic crops rendered now by :class:`teleop.sim.kinect.KinectCamera` on the desk scene, the
  demonstrator performing each motion on the reference hand (frames spread over each trial). Per
  frame, on a tight square crop of the same size (:data:`DEPTH_CROP_PX`) centred on the hand:

  - hand mask from depth: readings within :data:`HAND_DEPTH_MM` of the nearest (2nd percentile)
    reading, its largest connected component; the silhouette is the mask with its holes filled;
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


# ------------------------------------------------------------------------------------------ depth
DEPTH_CROP_PX = 72
"""Side of the tight square crop around the hand, for real and synthetic frames alike (px)."""
HAND_DEPTH_MM = 120.0
"""The hand mask: readings within this distance of the nearest reading (mm)."""
KINECT_FB_PX_M = 580.0 * 0.075
"""f·b of the Kinect v1 (px·m): the parallax of the projector shadow is f·b (1/z_near − 1/z_far)."""


def _hand_mask(d: np.ndarray) -> np.ndarray | None:
    from scipy import ndimage

    valid = d > 0
    if valid.sum() < 200:
        return None
    near = np.percentile(d[valid], 2)
    mask = valid & (d < near + HAND_DEPTH_MM)
    lab, n = ndimage.label(mask)
    if n == 0:
        return None
    sizes = ndimage.sum(mask, lab, range(1, n + 1))
    return lab == 1 + int(np.argmax(sizes))


def _tight(d: np.ndarray) -> np.ndarray | None:
    """The :data:`DEPTH_CROP_PX` square around the hand mask's centroid (None if it does not fit)."""
    mask = _hand_mask(d)
    if mask is None:
        return None
    rows, cols = np.nonzero(mask)
    s = DEPTH_CROP_PX
    if min(d.shape) < s:
        return None
    r0 = int(np.clip(round(rows.mean()) - s // 2, 0, d.shape[0] - s))
    c0 = int(np.clip(round(cols.mean()) - s // 2, 0, d.shape[1] - s))
    return d[r0 : r0 + s, c0 : c0 + s]


def depth_stats(d: np.ndarray) -> dict[str, float] | None:
    """The statistics of one (H, W) uint16 mm frame (see the module docstring), or None without a hand."""
    from scipy import ndimage

    crop = _tight(d)
    mask = None if crop is None else _hand_mask(crop)
    whole = _hand_mask(d)
    if mask is None or whole is None or mask.sum() < 100:
        return None
    z = crop.astype(np.float64)
    k3 = np.ones((3, 3))
    full = ndimage.correlate(mask.astype(float), k3, mode="constant") == 9
    xs = np.array([[-1, 0, 1]] * 3, float)
    s0 = ndimage.correlate(z, k3, mode="constant")
    s2 = ndimage.correlate(z * z, k3, mode="constant")
    sx = ndimage.correlate(z, xs, mode="constant")
    sy = ndimage.correlate(z, xs.T, mode="constant")
    ssr = s2 - s0 * s0 / 9 - sx * sx / 6 - sy * sy / 6
    resid = np.sqrt(np.maximum(ssr[full], 0) / 6)
    nb = ndimage.correlate(mask.astype(float), np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]]), mode="constant")
    interior = mask & (nb == 4)
    eq = np.ones_like(mask)
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        eq &= z == np.roll(z, (dr, dc), axis=(0, 1))
    majority = ndimage.correlate(mask.astype(float), k3, mode="constant") >= 5
    boundary = mask & ~ndimage.binary_erosion(mask)
    sil = ndimage.binary_fill_holes(mask)
    holes = sil & (crop == 0)
    shadow = {"left": [], "right": []}
    pred, behind = [], []
    # The shadow on the whole frame: a tight crop cuts it off.
    z_hand = float(np.median(d[whole]))
    for r in np.flatnonzero(whole.any(axis=1)):
        cols = np.flatnonzero(whole[r])
        for side, start, step in (("left", cols[0] - 1, -1), ("right", cols[-1] + 1, 1)):
            c, n = start, 0
            while 0 <= c < d.shape[1] and d[r, c] == 0:
                c, n = c + step, n + 1
            if 0 <= c < d.shape[1] and d[r, c] > z_hand + HAND_DEPTH_MM:
                shadow[side].append(n)
                zb = float(d[r, c])
                behind.append(zb - z_hand)
                if n > 0:
                    pred.append((side, KINECT_FB_PX_M * (1e3 / z_hand - 1e3 / zb)))
    mean = {k: float(np.mean(v)) if v else 0.0 for k, v in shadow.items()}
    side = "right" if mean["right"] > mean["left"] else "left"
    runs = [n for n in shadow[side] if n > 0]
    return {
        "resid_mm": float(np.median(resid)) if resid.size else float("nan"),
        "equal4": float(np.mean(eq[interior])) if interior.any() else float("nan"),
        "ragged": float(np.sum(majority != mask) / max(boundary.sum(), 1)),
        "holes": float(holes.sum() / sil.sum()),
        "shadow_right": 1.0 if side == "right" else 0.0,
        "shadow_px": float(np.median(runs)) if runs else 0.0,
        "shadow_pred_px": float(np.median([p for k, p in pred if k == side])) if runs else float("nan"),
        "behind_m": float(np.median(behind)) / 1e3 if behind else float("nan"),
        "z_hand_m": z_hand / 1e3,
    }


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
