"""Threads over independent pieces of work: recordings, blocks of trials.

The compiled kernels of :mod:`him.depth` and :mod:`him.emg` are numba ``nogil``; cv2, h5py's reads and
numpy's loops over large arrays release the GIL too. Python threads therefore run them side by side on
several cores, while the Python between them (the per-frame glue) takes turns.

:func:`thread_map` maps a function over items on a pool of threads and returns the results in the
items' order. Each item is computed by the same code whichever thread runs it, so the results are those
of the serial loop, bit for bit. The first exception in item order is raised in the caller, as the serial
loop would raise it; the items not yet started are cancelled and the running ones finish. Ctrl-C
(KeyboardInterrupt) in the caller does the same: the threads finish the item in hand, the rest is
dropped, and the interrupt propagates. ``n_jobs=1`` is the plain loop in the calling thread.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TypeVar

from tqdm.auto import tqdm

from him.errors import InvalidInputError

__all__ = ["BLOCK_TRIALS", "available_cores", "block_slices", "busy_seconds", "n_workers", "thread_map"]

T = TypeVar("T")
R = TypeVar("R")

BLOCK_TRIALS = 50
"""Trials per block of work (and per step of a progress bar) in the feature functions."""


def available_cores() -> int:
    """Cores this process may run on: its CPU affinity mask where the platform has one, else
    ``os.cpu_count()`` (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # no affinity mask on this platform (macOS, Windows)
        return max(1, os.cpu_count() or 1)


def n_workers(n_jobs: int | None) -> int:
    """Threads for ``n_jobs``: None or -1 every available core (:func:`available_cores`), else ``n_jobs``.

    Raises:
        InvalidInputError: ``n_jobs`` is not None, -1 or an integer >= 1.
    """
    if n_jobs is None or (isinstance(n_jobs, int) and not isinstance(n_jobs, bool) and n_jobs == -1):
        return available_cores()
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1:
        raise InvalidInputError(
            f"n_jobs must be None or -1 (every core) or an integer >= 1 (1: this thread), got {n_jobs!r}"
        )
    return n_jobs


def block_slices(n_items: int, size: int | None = None) -> list[slice]:
    """``[slice(0, size), slice(size, 2 size), …]`` covering ``range(n_items)`` (``size`` None:
    :data:`BLOCK_TRIALS`)."""
    size = BLOCK_TRIALS if size is None else size
    return [slice(a, min(a + size, n_items)) for a in range(0, n_items, size)]


def busy_seconds(intervals: Iterable[tuple[float, float]]) -> float:
    """Length of the union of ``(start, stop)`` intervals, s: the wall-clock time during which at least
    one of them was running (their sum when none overlap)."""
    total, end = 0.0, -float("inf")
    for a, b in sorted(intervals):
        if b > end:
            total += b - max(a, end)
            end = b
    return total


def thread_map(
    fn: Callable[[T], R],
    items: Sequence[T],
    n_jobs: int | None = 1,
    *,
    progress: str | None = None,
    unit: str = "it",
) -> list[R]:
    """``[fn(x) for x in items]`` on ``n_jobs`` threads (:func:`n_workers`), in the order of ``items``.

    At most twice as many items as threads are handed out ahead of the one the caller waits for, so
    work that holds large inputs (a recording being segmented) keeps a bounded number of them in memory.

    Args:
        fn: the work of one item; it runs in a worker thread (with ``n_jobs=1``, in this one).
        items: the items.
        n_jobs: threads; 1 runs the loop here, without a pool.
        progress: description of a progress bar over the items (None: no bar), advanced in order.
        unit: the bar's unit.

    Returns:
        The results, one per item, in order.

    Raises:
        The first exception of ``fn`` in item order (items after it are not run); KeyboardInterrupt
        once the running items finished. InvalidInputError for a bad ``n_jobs``.
    """
    items = list(items)
    workers = min(n_workers(n_jobs), max(len(items), 1))
    out: list[R] = []
    with tqdm(total=len(items), desc=progress, unit=unit, leave=False, disable=progress is None) as bar:
        if workers == 1:
            for x in items:
                out.append(fn(x))
                bar.update()
            return out
        pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="him-worker")
        try:
            ahead = 2 * workers
            queued: deque[Future[R]] = deque(pool.submit(fn, x) for x in items[:ahead])
            for x in items[ahead:]:
                out.append(queued.popleft().result())
                queued.append(pool.submit(fn, x))
                bar.update()
            while queued:
                out.append(queued.popleft().result())
                bar.update()
        finally:  # on an error or Ctrl-C: drop the items not started, let the running ones finish
            pool.shutdown(wait=True, cancel_futures=True)
    return out
