"""The cost of reading a data set's files in bounded time: the metadata probes, one child per file
beside one child for the data set, each in a fresh process (the verdicts are cached per process).

    python benchmarks/bench_probe.py [--quick] [--dataset DIR] [--repeats N]

Without ``--dataset``, ten small recordings are written to a temporary data set and rewritten in
place, so that no process has written them itself (files a process wrote are trusted unprobed). Each
run times, in a new Python process, the probes of every file of the data set: with ``probe`` per file
(one child process each, as before data sets judged their files together) and with ``probe_all`` (one
child for up to :data:`him.data.dataset.PROBE_AHEAD` files), alternated; best of ``--repeats`` runs
(``--quick``: four recordings, one run each).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without install

CHILD = """
import sys, time
from him.data import open_dataset
from him.data import hdf5_probe as hp
paths = list(open_dataset(sys.argv[1]).paths)
t = time.perf_counter()
if sys.argv[2] == "all":
    hp.probe_all(paths)
for p in paths:
    hp.probe(p)
print(time.perf_counter() - t)
"""


def _small_dataset(root: Path, n: int) -> Path:
    """``n`` short recordings in a data set at ``root``, rewritten so that no process trusts them."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from data_fixtures import make_recording

    from him.data import manifest_entry, recording_filename, write_manifest, write_recording

    root.mkdir()
    entries = []
    for s in range(n):
        rec = make_recording(subject_id=s)
        path = write_recording(root / recording_filename(s), rec)
        entries.append(manifest_entry(path, rec))
        path.write_bytes(path.read_bytes())
    write_manifest(root, entries, preset="tiny", seed=0, generator_version="bench")
    return root


def _run(dataset: Path, mode: str) -> float:
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(dataset), mode], capture_output=True, text=True, check=True
    )
    return float(out.stdout.strip())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dataset", type=Path, help="a data set (default: ten small recordings made here)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="four recordings, one run each")
    args = ap.parse_args()
    if args.quick:
        args.repeats = 1
    with tempfile.TemporaryDirectory() as tmp:
        ds = args.dataset or _small_dataset(Path(tmp) / "ds", 4 if args.quick else 10)
        each, together = [], []
        for _ in range(args.repeats):
            each.append(_run(ds, "each"))
            together.append(_run(ds, "all"))
        from him.data import open_dataset

        n = len(open_dataset(ds))
        print(f"metadata probes of the {n} files of {ds if args.dataset else 'a small data set'}:")
        print(f"  one child a file:      {min(each):.2f} s ({min(each) / n * 1000:.0f} ms a file)")
        print(f"  one child for the set: {min(together):.2f} s -> {min(each) / min(together):.1f}x faster")


if __name__ == "__main__":
    main()
