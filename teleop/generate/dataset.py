"""Data-set generation: the protocol for every subject, in parallel, into a directory of recordings.

Subjects run in parallel with joblib — local processes by default, or the workers of a Dask cluster
when a scheduler address is given (joblib's ``dask`` backend; install the ``cluster`` extra). Each
subject's file is written atomically; the whole data set is assembled in a staging directory beside
the output and moved into place only once every subject has succeeded, so an interrupted or failed
run leaves no half data set and never destroys a previous one.

With ``export``, every subject's frames and ground truth are also written for ML
(:mod:`teleop.generate.export`) into the staging directory and moved to ``out/export`` with the rest.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
import shutil
import signal
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import FrameType
from typing import NamedTuple

import joblib
from tqdm.auto import tqdm

from him import __version__
from him.data import (
    ManifestEntry,
    check_output_dir,
    manifest_entry,
    prepare_output_dir,
    recording_filename,
    write_manifest,
    write_recording,
)
from him.errors import InvalidInputError
from teleop.generate.protocol import Protocol

__all__ = ["DatasetResult", "generate_dataset", "generate_subject"]

log = logging.getLogger(__name__)


class DatasetResult(NamedTuple):
    """What :func:`generate_dataset` wrote."""

    path: Path
    files: tuple[ManifestEntry, ...]
    wall_s: float
    size_bytes: int


def generate_subject(
    protocol: Protocol,
    subject_id: int,
    seed: int,
    directory: str | os.PathLike[str],
    export: str | None = None,
) -> ManifestEntry:
    """Simulate one subject's session and write it to ``directory``; returns its manifest entry.

    With ``export`` (one of :data:`teleop.generate.export.EXPORT_FORMATS`), the frames and their
    ground truth are also written under ``directory/export``.
    """
    from teleop.generate.demonstrator import simulate_session  # imported in the worker process

    sink = None
    if export is not None:
        from teleop.generate.export import EXPORT_DIR, SubjectExporter

        sink = SubjectExporter(Path(directory) / EXPORT_DIR, export, subject_id)
    rec = simulate_session(protocol, subject_id, seed, frame_sink=sink)
    if sink is not None:
        sink.close()
    path = write_recording(Path(directory) / recording_filename(subject_id), rec)
    return manifest_entry(path, rec)


@contextlib.contextmanager
def _backend(scheduler: str | None, n_jobs: int) -> Iterator[int]:
    if scheduler is None:
        yield n_jobs
        return
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InvalidInputError(
            "--scheduler needs dask.distributed: pip install 'him-skill-transfer[cluster]'"
        ) from exc
    try:
        client = Client(scheduler, timeout=10)
    except OSError as exc:
        raise InvalidInputError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from None
    with client, joblib.parallel_config(backend="dask"):
        yield -1


def _check_arguments(seed: object, n_jobs: object) -> None:
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidInputError(f"seed must be an integer ≥ 0, got {seed!r}")
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or not (n_jobs >= 1 or n_jobs == -1):
        raise InvalidInputError(
            f"n_jobs must be a number of worker processes ≥ 1, or -1 for one per core, got {n_jobs!r}"
        )


def _make_staging(out: Path) -> Path:
    staging = out.parent / f".{out.name}.partial-{secrets.token_hex(4)}"
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        staging.mkdir()
    except OSError as e:
        raise InvalidInputError(
            f"cannot write the output {out}: creating {staging} failed ({e.strerror or e})"
        ) from None
    return staging


def _remove_staging(staging: Path) -> None:
    """Remove the staging directory, again if a worker that was still stopping wrote into it."""
    for _ in range(3):
        shutil.rmtree(staging, ignore_errors=True)
        if not staging.exists():
            return
        time.sleep(0.2)
    log.warning("could not remove the staging directory %s; delete it by hand", staging)


class _Interrupts:
    """Remember the Python-level handlers of SIGINT / SIGTERM that fired, to fire them again.

    Python raises ``KeyboardInterrupt`` wherever the main thread is; when that is inside a finaliser
    or a weak-reference callback (MuJoCo and joblib run many), the exception is printed and
    swallowed, and generation would go on. While this context is active, a handler that fired is
    called again after each subject, so the interruption takes effect at the latest then. Only
    handlers that are Python functions are wrapped (the default SIGINT handler raising
    ``KeyboardInterrupt``, or a command's SIGTERM handler), and only in the main thread.
    """

    def __init__(self) -> None:
        self._previous: dict[int, Callable[[int, FrameType | None], object]] = {}
        self._fired: list[tuple[int, Callable[[int, FrameType | None], object]]] = []

    def __enter__(self) -> _Interrupts:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                prev = signal.getsignal(sig)
                if callable(prev):
                    self._previous[sig] = prev
                    signal.signal(sig, self._handler)
        return self

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        prev = self._previous[signum]
        self._fired.append((signum, prev))
        prev(signum, frame)

    def check(self) -> None:
        """Call again the first handler that fired (it raises), if any fired."""
        if self._fired:
            signum, prev = self._fired[0]
            prev(signum, None)

    def __exit__(self, *exc: object) -> None:
        for sig, prev in self._previous.items():
            signal.signal(sig, prev)


@contextlib.contextmanager
def _spawning_without_ctrl_c(n_jobs: int) -> Iterator[None]:
    """Let local worker processes start with SIGINT ignored, so that Ctrl-C reaches only this process.

    A terminal sends Ctrl-C to every process of its foreground group; a worker still importing would
    print its own traceback. An ignored signal stays ignored across ``exec``, and joblib starts its
    workers when the tasks are submitted, so SIGINT is ignored here for that moment only (a few tens
    of milliseconds; a Ctrl-C inside it is lost). This process then stops them (joblib terminates its
    workers when interrupted).
    """
    if n_jobs == 1 or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def generate_dataset(
    protocol: Protocol,
    out: str | os.PathLike[str],
    *,
    seed: int = 0,
    n_jobs: int = 1,
    scheduler: str | None = None,
    overwrite: bool = False,
    progress: bool = True,
    export: str | None = None,
) -> DatasetResult:
    """Generate the data set of ``protocol`` into directory ``out``.

    Every refusal happens before any subject is simulated: arguments, the output directory (see
    :func:`him.data.check_output_dir`) and the staging directory beside it. The subjects are written
    into the staging directory; only when all succeeded are the output's old recordings removed (only
    files of ours: see :func:`him.data.prepare_output_dir`) and the new ones moved in. On any failure
    or interruption (``KeyboardInterrupt``) the staging directory is removed and ``out`` is left as
    it was.

    Args:
        protocol: subjects, motions, repetitions, rest and frame settings.
        out: output directory. It may be absent or empty; an existing data set or any other non-empty
            directory is replaced only with ``overwrite``.
        seed: the data set's seed (an integer ≥ 0); subject ``i`` depends only on ``(seed, i)``.
        n_jobs: local worker processes (joblib), ≥ 1, or -1 for one per core; ignored with
            ``scheduler``.
        scheduler: address of a Dask scheduler (``tcp://host:8786``) to run the subjects on its workers.
        overwrite: allow replacing the content described above.
        progress: show a progress bar over subjects.
        export: also export frames and ground truth for ML in this format (``png`` or ``npz``, see
            :mod:`teleop.generate.export`) to ``out/export``; needs ``frames="all"`` or ``"key"``
            alike (the recording's frames are exported).

    Raises:
        InvalidInputError: a bad ``seed``, ``n_jobs`` or ``export`` format (the message lists the
            formats); the output directory is refused, lies under a file or cannot be written; an
            export already in ``out/export`` without ``overwrite``; or the scheduler cannot be
            reached.
    """
    _check_arguments(seed, n_jobs)
    out = Path(out)
    if export is not None:
        from teleop.generate.export import check_export_dir, check_export_format

        check_export_format(export)
        check_export_dir(out, overwrite=overwrite)
    check_output_dir(out, overwrite=overwrite)  # refuse early, before any work
    staging = _make_staging(out)
    t0 = time.perf_counter()
    results = None
    entries: list[ManifestEntry] = []
    try:
        with _Interrupts() as interrupts, _backend(scheduler, n_jobs) as jobs:
            tasks = (
                joblib.delayed(generate_subject)(protocol, sid, seed, str(staging), export)
                if export is not None
                else joblib.delayed(generate_subject)(protocol, sid, seed, str(staging))
                for sid in range(protocol.n_subjects)
            )
            with _spawning_without_ctrl_c(jobs if scheduler is None else 1):
                results = joblib.Parallel(n_jobs=jobs, return_as="generator_unordered")(tasks)
            bar = tqdm(
                results,
                total=protocol.n_subjects,
                desc=f"generate {protocol.name}",
                unit="subject",
                disable=not progress,
            )
            for entry in bar:
                interrupts.check()
                entries.append(entry)
            interrupts.check()
        entries.sort(key=lambda e: e.subject_id)
        prepare_output_dir(out, overwrite=overwrite)
        for e in entries:
            os.replace(staging / e.file, out / e.file)
        if export is not None:
            from teleop.generate.export import EXPORT_DIR, install_export

            install_export(
                staging / EXPORT_DIR,
                out,
                export,
                sum(e.n_frames for e in entries),
                protocol.crop_size,
                seed,
            )
        write_manifest(
            out,
            entries,
            preset=protocol.name,
            seed=seed,
            generator_version=__version__,
            protocol=protocol.to_dict(),
        )
    finally:
        if results is not None:
            results.close()  # stop the workers still running before removing their directory
        _remove_staging(staging)
    wall = time.perf_counter() - t0
    size = sum(e.size_bytes for e in entries)
    log.info("wrote %d recordings (%.1f MB) to %s in %.1f s", len(entries), size / 1e6, out, wall)
    return DatasetResult(out, tuple(entries), wall, size)
