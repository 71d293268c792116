"""Time hand segmentation + distance/curvature features (Eq. 16–25) per Kinect crop.

Measures the median wall-clock time per frame of :func:`him.depth.features.kinect_features` on
synthetic 200 × 200 RGB-D crops (the paper's crop size), on the same crops without colour, and on the
real Kinect v1 depth crops of ``../shared/data/real/asl_kinect_depth`` when present (depth only, focal
length 580 px assumed), and the time this implies for the paper's 2000 colour + depth images. The
compiled path (numba) and the numpy path (``HIM_DEPTH_BACKEND=numpy``) run side by side, frame after
frame, with a floor: one OpenCV pass over the crop (a 5 × 5 median filter of its 8-bit mask), and the
ratios between them; the vectors of both paths are checked equal. Beside the wall-clock medians, the
medians of the calling thread's CPU time (``cpu``), steadier on a machine that other processes share.

    python benchmarks/bench_depth_features.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import cv2
import numpy as np

from him.depth.camera import CameraIntrinsics
from him.depth.features import KinectFeatureParams, kinect_features

ASL_DIR = Path(__file__).resolve().parents[2] / "shared" / "data" / "real" / "asl_kinect_depth" / "A"
PAPER_FRAMES = 2000


def synthetic_crop(rng: np.random.Generator, desk_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """A 200 × 200 hand (palm ellipse + five fingers at random angles) at 0.7 m over a desk, with noise."""
    hand = np.zeros((200, 200), np.uint8)
    cx, cy = 100 + rng.integers(-8, 9), 115 + rng.integers(-8, 9)
    cv2.ellipse(hand, (int(cx), int(cy)), (34, 40), float(rng.uniform(-20, 20)), 0, 360, 1, -1)
    for k, base in enumerate(np.linspace(-40, 40, 4)):
        ang = np.radians(90 + base * 0.6 + rng.uniform(-8, 8))
        length = rng.uniform(45, 75)
        x0, y0 = cx + 28 * np.cos(ang) + (k - 1.5) * 4, cy - 35 * np.sin(ang)
        x1, y1 = x0 + length * np.cos(ang), y0 - length * np.sin(ang)
        cv2.line(hand, (int(x0), int(y0)), (int(x1), int(y1)), 1, 10)
    cv2.line(hand, (int(cx + 30), int(cy + 5)), (int(cx + 70), int(cy - 15)), 1, 12)
    cv2.rectangle(hand, (int(cx - 12), int(cy + 30)), (int(cx + 12), 199), 1, -1)
    z = np.where(hand > 0, 700.0, desk_mm) + rng.normal(0, 2, hand.shape)
    z[rng.random(hand.shape) < 0.02] = 0
    rgb = np.empty((200, 200, 3), np.uint8)
    rgb[:] = (110, 120, 140)
    rgb[hand > 0] = (224, 172, 150)
    rgb = np.clip(rgb + rng.normal(0, 4, rgb.shape), 0, 255).astype(np.uint8)
    return z.astype(np.uint16), rgb


def time_frames(
    frames: list[tuple[np.ndarray, np.ndarray | None]], repeats: int
) -> tuple[dict[str, float], float]:
    """Median seconds per frame of each path and of the floor over ``repeats`` passes; valid fraction."""
    params = KinectFeatureParams()
    times: dict[str, list[float]] = {"numba": [], "numpy": [], "floor": [], "numba_cpu": [], "numpy_cpu": []}
    valid = 0
    for rep in range(repeats):
        for depth, rgb in frames:
            k = CameraIntrinsics(depth.shape[1], depth.shape[0], 580.0, 580.0, 0.0, 0.0)
            vectors = []
            for backend in ("numba", "numpy"):
                os.environ["HIM_DEPTH_BACKEND"] = backend
                t0, c0 = time.perf_counter(), time.thread_time()
                r = kinect_features(depth, rgb, k, params)
                times[backend].append(time.perf_counter() - t0)
                times[f"{backend}_cpu"].append(time.thread_time() - c0)
                vectors.append(r.vector)
            mask = (depth > 0).astype(np.uint8)
            t0 = time.perf_counter()
            cv2.medianBlur(mask, 5)
            times["floor"].append(time.perf_counter() - t0)
            if not np.array_equal(*vectors):
                raise SystemExit("the compiled and numpy paths gave different feature vectors")
            valid += r.valid if rep == 0 else 0
    os.environ.pop("HIM_DEPTH_BACKEND", None)
    return {name: float(np.median(t)) for name, t in times.items()}, valid / len(frames)


def report(name: str, frames: list[tuple[np.ndarray, np.ndarray | None]], repeats: int) -> None:
    """Print one benchmark line."""
    t, ok = time_frames(frames, repeats)
    shape = "x".join(str(s) for s in frames[0][0].shape)
    fast, ref, floor = t["numba"], t["numpy"], t["floor"]
    print(
        f"{name:<28} {len(frames):>4} frames ({shape} first)  numba {1e3 * fast:6.2f} ms "
        f"(cpu {1e3 * t['numba_cpu']:5.2f})  numpy {1e3 * ref:6.2f} ms (cpu {1e3 * t['numpy_cpu']:5.2f}; "
        f"{ref / fast:4.1f}x)  floor {1e3 * floor:5.3f} ms "
        f"(numba {fast / floor:5.1f}x)  {PAPER_FRAMES} frames: {PAPER_FRAMES * fast:5.2f} s  "
        f"valid {100 * ok:5.1f} %"
    )


def main() -> None:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames and one pass (seconds)")
    args = parser.parse_args()
    n_synth, repeats = (20, 1) if args.quick else (100, 3)
    rng = np.random.default_rng(0)
    print(
        f"kinect_features, default KinectFeatureParams (D = {KinectFeatureParams().n_features}); medians, "
        "numba and numpy paths and the floor (one cv2.medianBlur of the crop) side by side"
    )
    warm = synthetic_crop(np.random.default_rng(1), 750.0)
    kinect_features(*warm, CameraIntrinsics(200, 200, 580.0, 580.0, 0.0, 0.0))  # compile / load the kernels
    rgbd = [synthetic_crop(rng, 750.0) for _ in range(n_synth)]  # desk 5 cm behind: colour separates
    report("synthetic 200x200 RGB-D", [(d, c) for d, c in rgbd], repeats)
    depth_only = [synthetic_crop(rng, 950.0)[0] for _ in range(n_synth)]  # desk 25 cm behind
    report("synthetic 200x200 depth", [(d, None) for d in depth_only], repeats)
    files = sorted(ASL_DIR.glob("*/depth_*.png"))
    if files:
        if args.quick:
            files = files[::8]
        real = [(cv2.imread(str(f), cv2.IMREAD_UNCHANGED), None) for f in files]
        report("real ASL Kinect depth", real, 1)
        padded = [
            (np.pad(d, ((0, 200 - d.shape[0]), (0, 200 - d.shape[1]))), None)
            for d, _ in real
            if d.shape[0] <= 200 and d.shape[1] <= 200
        ]
        report("real ASL padded to 200x200", padded, 1)
    else:
        print(f"real ASL frames not found at {ASL_DIR}; skipped")


if __name__ == "__main__":
    main()
