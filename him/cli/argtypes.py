"""Argument types of the command-line verbs: integers and numbers checked against a range while parsing.

``integer(...)`` and ``number(...)`` return the ``type=`` callables of :mod:`argparse`; a bad value stops
the verb before any work with a message that names the value and what is allowed, for example
``argument --seed: expected an integer seed ≥ 0, got '-1'``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["BROKEN_PIPE", "INTERRUPTED", "integer", "number"]

INTERRUPTED = 130
"""Exit code after Ctrl-C (128 + SIGINT), as a shell reports it."""
BROKEN_PIPE = 141
"""Exit code when the reader of the output went away (128 + SIGPIPE), as ``him motions | head`` gives."""


def _fmt(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:g}"


def _range(lo: float | None, hi: float | None, unit: str, lo_open: bool) -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f"in {_fmt(lo)}–{_fmt(hi)}{u}" if not lo_open else f"in ({_fmt(lo)}, {_fmt(hi)}]{u}"
    if lo is not None:
        return f"{'>' if lo_open else '≥'} {_fmt(lo)}{u}"
    if hi is not None:
        return f"≤ {_fmt(hi)}{u}"
    return unit


def integer(what: str = "an integer", lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """The type of an integer option in ``[lo, hi]`` (either end open when None).

    Args:
        what: the value as the message names it, with its article ("an integer seed").
        lo, hi: the smallest and largest value allowed.
    """
    allowed = f"{what} {_range(lo, hi, '', False)}".rstrip()

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {allowed}, got {text!r}") from None
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"expected {allowed}, got {text!r}")
        return v

    parse.__name__ = "integer"  # argparse names the type in its fallback message
    return parse


def number(
    what: str = "a number",
    lo: float | None = None,
    hi: float | None = None,
    *,
    unit: str = "",
    lo_open: bool = False,
) -> Callable[[str], float]:
    """The type of a finite number option in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``).

    Args:
        what: the value as the message names it ("a number of seconds").
        lo, hi: the range allowed (either end open when None); NaN and infinities are refused.
        unit: appended to the range in the message ("Hz", "ms").
        lo_open: ``lo`` itself is not allowed (a rate or a duration > 0).
    """
    allowed = f"{what} {_range(lo, hi, unit, lo_open)}".rstrip()

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {allowed}, got {text!r}") from None
        low_ok = lo is None or (v > lo if lo_open else v >= lo)
        if not (math.isfinite(v) and low_ok and (hi is None or v <= hi)):
            raise argparse.ArgumentTypeError(f"expected {allowed}, got {text!r}")
        return v

    parse.__name__ = "number"
    return parse
