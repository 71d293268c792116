"""Small shared checks that turn bad input into an :class:`InvalidInputError` naming what is wrong."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError

__all__ = ["check_finite", "check_positive", "format_choices"]


def format_choices(choices: Iterable[object]) -> str:
    """``"a, b, c"`` for an error message listing the valid choices."""
    return ", ".join(str(c) for c in choices)


def check_positive(value: float, name: str) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a number > 0, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise InvalidInputError(f"{name} must be finite and > 0, got {value!r}")
    return v


def check_finite(x: npt.ArrayLike, name: str, columns: Iterable[str] | None = None) -> np.ndarray:
    """Return ``x`` as an array; raise naming the first non-finite sample (and column) if any.

    ``x`` is (n_samples,) or (n_samples, n_columns); ``columns`` names the columns in the message
    (channel or joint names); without it the column index is given.
    """
    a = np.asarray(x)
    if a.dtype.kind not in "fiu":
        raise InvalidInputError(f"{name} must be numeric, got dtype {a.dtype}")
    if a.dtype.kind == "f":
        bad = ~np.isfinite(a)
        if bad.any():
            idx = np.argwhere(bad)[0]
            sample = int(idx[0])
            value = a[tuple(idx)]
            if a.ndim >= 2:
                col = int(idx[1])
                names = list(columns) if columns is not None else None
                where = f"column {names[col]!r}" if names and col < len(names) else f"column {col}"
                raise InvalidInputError(
                    f"{name} contains {value} at sample {sample}, {where}; all values must be finite"
                )
            raise InvalidInputError(f"{name} contains {value} at sample {sample}; all values must be finite")
    return a
