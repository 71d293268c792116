"""SIGTERM handled like Ctrl-C by the simulator's verbs, and the exit code and wording of each.

A verb runs its work inside :func:`sigterm_as_interrupt`; a SIGTERM then raises :class:`Terminated`, a
``KeyboardInterrupt``, so the one ``except KeyboardInterrupt`` clean-up serves both. The exit code is
130 after Ctrl-C and 143 after SIGTERM (128 + the signal number, as shells report them).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["Terminated", "exit_code", "how_stopped", "sigterm_as_interrupt"]


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as an interrupt so that the clean-up of Ctrl-C runs."""


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` (only in the main thread; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: object) -> None:
        raise Terminated

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def exit_code(exc: BaseException | None) -> int:
    """143 for a :class:`Terminated`, else 130 (Ctrl-C)."""
    return 143 if isinstance(exc, Terminated) else 130


def how_stopped(exc: BaseException | None) -> str:
    """``"terminated (SIGTERM)"`` or ``"interrupted"``, for the one-line message of a stopped verb."""
    return "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
