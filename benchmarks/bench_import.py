"""Import speed of each format (MB/s of source file) beside a plain read of the same bytes.

    python benchmarks/bench_import.py [--quick]

Each format's file is generated here, sized like one real session: 16 channels at 2 kHz for
5 minutes (--quick: 8 channels, 60 s), sEMG-like noise with 10 labelled trials, in the format's
natural sample type (XDF float32 µV, EDF 16-bit, BDF 24-bit, NinaPro double in V, a folder of 60
integer CSV trials, NPZ int16). "plain read" is ``np.fromfile`` of the file's bytes (``np.load`` of
every array for NPZ), from the page cache: the ratio is what parsing, label building and int16
quantisation cost on top of reading. Best of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy.io

from him.data.importers import import_recordings

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "him" / "data" / "importers"))
from import_fixtures import XdfStream, write_edf, write_mat_v73, write_xdf

FS = 2000.0


def _signal(n: int, c: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(n, c) float64 µV (about 50 µV RMS, 1 µV floor) and (n,) labels 0 = rest, 1–5 in 10 trials."""
    rng = np.random.default_rng(seed)
    emg = rng.normal(0, 1.0, (n, c))
    label = np.zeros(n, np.int64)
    trial = n // 20
    for k in range(10):
        a = (2 * k + 1) * trial
        label[a : a + trial] = k % 5 + 1
        emg[a : a + trial] *= 50.0
    return emg, label


def _best(fn: Callable[[], object], repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _make(kind: str, d: Path, n: int, c: int) -> tuple[Path, dict]:
    emg, label = _signal(n, c)
    t = np.arange(n) / FS
    if kind == "xdf":
        starts = np.flatnonzero(np.diff(label) != 0) + 1
        texts = [("rest" if label[i] == 0 else f"m{label[i]}") for i in starts]
        s = XdfStream(
            "amp",
            "EMG",
            FS,
            "float32",
            emg.astype(np.float32),
            t,
            labels=[f"e{i}" for i in range(c)],
            units=["uV"] * c,
        )
        m = XdfStream("cues", "Markers", 0, "string", texts, t[starts])
        return write_xdf(d / "s.xdf", [s, m]), {}
    if kind in ("edf", "bdf"):
        ann = [
            (float(t[i]), -1.0, "rest" if label[i] == 0 else f"m{label[i]}")
            for i in np.flatnonzero(np.diff(label) != 0) + 1
        ]
        if kind == "edf":
            return write_edf(d / "s.edf", emg, FS, physical=3276.7, annotations=ann), {}
        return write_edf(
            d / "s.bdf", emg, FS, physical=83886.0, digital=(-8388607, 8388607), annotations=ann, bdf=True
        ), {}
    if kind.startswith("ninapro"):
        rep = np.zeros(n)
        rep[label > 0] = 1 + np.cumsum(np.diff(label, prepend=0) > 0)[label > 0] // 5
        v = {
            "emg": emg * 1e-6,
            "restimulus": label[:, None] * 1.0,
            "rerepetition": rep[:, None],
            "frequency": np.array([[FS]]),
        }
        if kind == "ninapro-v5":
            scipy.io.savemat(d / "s.mat", v)
            return d / "s.mat", {"unit": "V"}
        return write_mat_v73(d / "s.mat", v), {"unit": "V"}
    if kind == "csv":
        folder = d / "trials"
        folder.mkdir()
        counts = np.rint(emg).astype(np.int64)
        per = n // 60
        for k in range(60):
            np.savetxt(
                folder / f"S1_G{k % 6}_R{k // 6 + 1}.csv",
                counts[k * per : (k + 1) * per],
                fmt="%d",
                delimiter=",",
            )
        return folder, {"pattern": "S{subject}_G{gesture}_R{repetition}.csv", "fs": FS}
    if kind == "npz":
        np.savez(
            d / "s.npz", emg=np.rint(emg).astype(np.int16), label=label, fs=np.float64(FS), unit=np.str_("uV")
        )
        return d / "s.npz", {}
    raise ValueError(kind)


def _plain(path: Path) -> Callable[[], object]:
    if path.is_dir():
        files = sorted(path.iterdir())
        return lambda: [np.fromfile(f, np.uint8) for f in files]
    if path.suffix == ".npz":

        def load() -> object:
            with np.load(path) as z:
                return [z[k] for k in z.files]

        return load
    return lambda: np.fromfile(path, np.uint8)


def _size(path: Path) -> int:
    return sum(f.stat().st_size for f in path.iterdir()) if path.is_dir() else path.stat().st_size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="8 channels, 60 s instead of 16 channels, 5 min")
    parser.add_argument("--repeats", type=int, default=None, help="runs per measurement (default 3, quick 2)")
    args = parser.parse_args()
    c, seconds = (8, 60) if args.quick else (16, 300)
    repeats = args.repeats or (2 if args.quick else 3)
    n = int(seconds * FS)
    print(f"one session: {c} ch x {FS:g} Hz x {seconds} s = {n} samples; best of {repeats}")
    print(f"{'format':<12} {'file MB':>8} {'import s':>9} {'MB/s':>8} {'plain read s':>13} {'ratio':>8}")
    kinds = ("xdf", "edf", "bdf", "ninapro-v5", "ninapro-v7.3", "csv", "npz")
    with tempfile.TemporaryDirectory() as tmp:
        for kind in kinds:
            d = Path(tmp) / kind
            d.mkdir()
            path, opts = _make(kind, d, n, c)
            mb = _size(path) / 1e6
            t_imp = _best(lambda p=path, o=opts: import_recordings(p, **o), repeats)
            t_raw = _best(_plain(path), repeats)
            print(f"{kind:<12} {mb:8.1f} {t_imp:9.3f} {mb / t_imp:8.1f} {t_raw:13.4f} {t_imp / t_raw:7.0f}x")
            shutil.rmtree(d)


if __name__ == "__main__":
    main()
