"""A bound on reading a recording file: probe its metadata in a child process before opening it.

Some corrupted HDF5 files make the HDF5 library loop forever (at 100 % CPU) or crash the process while
it decodes attributes; a zeroed block inside a global heap collection is enough. No Python-level
timeout can interrupt a C loop, so before a reader opens a file in-process, :func:`probe` runs
:func:`him.data.hdf5_scan.touch_metadata` on it in a child Python (which imports only h5py) and waits
at most :data:`PROBE_TIMEOUT_S`. A child that does not finish in time, or that is killed by a signal,
makes the file a :class:`~him.errors.DataFormatError`; a child that finishes means every metadata read
the reader performs ends (with a value or an error), and the reader proceeds in-process.

Cost: one child process per distinct file and process, about 0.3 s (starting Python and importing
h5py) plus the file's metadata read, which is small; bulk data are not read twice. A data set's reads
judge the next files too, in the same child (:func:`probe_all`), so a data set of N files costs one
start-up, not N. Verdicts are cached
per file identity (device, inode, size, modification and change times), so reading a file again costs
nothing, and files this process wrote itself with :func:`~him.data.write_recording` are trusted
without a probe (:func:`trust`). A corrupted file costs the full timeout once. Without a Python
executable to start (``sys.executable`` empty, as in some embedded interpreters, or a frozen
application), or when the child cannot run (h5py missing for ``sys.executable``), no bound is
applied and a warning says so.
"""

from __future__ import annotations

import logging
import os
import queue
import signal
import subprocess
import sys
import tempfile
import threading
from collections import OrderedDict
from collections.abc import Iterable
from pathlib import Path
from typing import IO

from him.data import hdf5_scan
from him.errors import DataFormatError

__all__ = ["PROBE_TIMEOUT_S", "judged", "probe", "probe_all", "trust"]

log = logging.getLogger(__name__)

PROBE_TIMEOUT_S = 20.0
"""Longest wait, in seconds, for the child that reads a file's metadata (valid files take < 1 s)."""

_CACHE_SIZE = 1024
_verdicts: OrderedDict[tuple[int, ...], str | None] = OrderedDict()
_batch_lock = threading.Lock()
# The child runs hdf5_scan.py as a script, without the current directory on sys.path, and leaves
# Ctrl-C to the parent (which kills it).
_CHILD = (
    "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.SIG_IGN); del sys.path[0]; "
    "sys.argv = sys.argv[1:]; "
    "runpy.run_path(sys.argv[0], run_name='__main__')"
)


def _identity(path: Path) -> tuple[int, ...]:
    st = path.stat()
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)


def _remember(key: tuple[int, ...], verdict: str | None) -> None:
    _verdicts[key] = verdict
    _verdicts.move_to_end(key)
    while len(_verdicts) > _CACHE_SIZE:
        _verdicts.popitem(last=False)


def trust(path: str | os.PathLike[str]) -> None:
    """Record that ``path``, as it is now on disk, was written by this process (no probe needed)."""
    try:
        _remember(_identity(Path(path)), None)
    except OSError:
        pass


def _run_child(path: Path, timeout_s: float) -> str | None:
    """Probe ``path`` in a child; None if it finished (or could not run at all), else why to refuse.

    The child catches every error the file causes, so an exit status other than 0 means the child
    itself could not run (no h5py for ``sys.executable``, say): that is logged and the file is read
    without a bound rather than refused.
    """
    return _run_batch([path], timeout_s)[0]


def _run_batch(paths: list[Path], timeout_s: float) -> list[str | None]:
    """Probe ``paths`` in order in one child: the verdicts (as :func:`_run_child`'s) of the files it
    judged, which are all of them unless a file hangs or crashes it (that file's verdict is then the
    last one returned, and the child is gone)."""
    cmd = [sys.executable, "-c", _CHILD, hdf5_scan.__file__, *map(str, paths)]
    verdicts: list[str | None] = []
    with tempfile.TemporaryFile() as err:  # HDF5's error stacks can be long: never a pipe that fills
        try:
            proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=err)
        except OSError as e:
            log.warning(
                "cannot start %s to probe %s (%s); reading it without a time bound", cmd[0], paths[0], e
            )
            return [None] * len(paths)
        lines: queue.Queue[bytes | None] = queue.Queue()
        reader = threading.Thread(target=_pump, args=(proc.stdout, lines), daemon=True)
        reader.start()
        try:
            while len(verdicts) < len(paths):
                try:
                    line = lines.get(timeout=timeout_s)
                except queue.Empty:
                    verdicts.append(
                        f"reading its metadata did not finish within {timeout_s:g} s (the HDF5 library "
                        "loops on it); the file is corrupt"
                    )
                    break
                if line is not None:
                    verdicts.append(None)
                    continue
                code = proc.wait()
                if code < 0:
                    why = f"reading its metadata crashes the HDF5 library ({_signal_name(-code)})"
                    verdicts.append(f"{why}; the file is corrupt")
                    break
                err.seek(0)
                tail = err.read().decode("utf-8", "replace").strip().splitlines()[-1:] or ["no message"]
                log.warning(
                    "the probe of %s failed to run (exit status %d: %s); reading it without a time bound",
                    paths[len(verdicts)],
                    code,
                    tail[0],
                )
                verdicts.extend([None] * (len(paths) - len(verdicts)))
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
            reader.join()
            proc.stdout.close()
    return verdicts


def _pump(stream: IO[bytes], lines: queue.Queue[bytes | None]) -> None:
    """Put each line of ``stream`` into ``lines``, then None at its end."""
    for line in stream:
        lines.put(line)
    lines.put(None)


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def judged(path: str | os.PathLike[str]) -> bool:
    """Whether ``path``, as it is now on disk, has a cached verdict (or was written by this process)."""
    try:
        return _identity(Path(path)) in _verdicts
    except OSError:
        return False


def probe_all(paths: Iterable[str | os.PathLike[str]], *, timeout_s: float | None = None) -> None:
    """Judge, ahead of their reads, the files of ``paths`` that are not judged yet: in one child for
    all of them (started again after a file that hangs or crashes it), so that a data set costs one
    Python start-up rather than one a file. The verdicts are cached for :func:`probe`, which raises
    them; nothing is raised here, and paths that cannot be stat'ed are left to :func:`probe`.
    """
    if not sys.executable or getattr(sys, "frozen", False):
        return
    wait = PROBE_TIMEOUT_S if timeout_s is None else float(timeout_s)
    with _batch_lock:  # threads reading one data set share one child
        todo: dict[tuple[int, ...], Path] = {}
        for p in map(Path, paths):
            try:
                key = _identity(p)
            except OSError:
                continue
            if key not in _verdicts:
                todo.setdefault(key, p)
        keys = list(todo)
        while len(keys) > 1:  # one file alone: probe() runs it as before
            verdicts = _run_batch([todo[k] for k in keys], wait)
            for k, v in zip(keys, verdicts, strict=False):
                _remember(k, v)
            keys = keys[len(verdicts) :]


def probe(path: str | os.PathLike[str], *, timeout_s: float | None = None) -> None:
    """Check, in a child process, that reading the metadata of ``path`` ends; see the module docstring.

    Args:
        path: an existing file.
        timeout_s: the wait; default :data:`PROBE_TIMEOUT_S` (read when called).

    Raises:
        DataFormatError: the child did not finish in time or crashed; the message names the file.
        OSError: ``path`` cannot be stat'ed.
    """
    p = Path(path)
    key = _identity(p)
    if key in _verdicts:
        verdict = _verdicts[key]
    elif not sys.executable or getattr(sys, "frozen", False):
        log.debug("no Python executable to probe %s in a child process; reading it unprobed", p)
        return
    else:
        verdict = _run_child(p, PROBE_TIMEOUT_S if timeout_s is None else float(timeout_s))
        _remember(key, verdict)
    if verdict is not None:
        raise DataFormatError(f"{p}: {verdict}")
