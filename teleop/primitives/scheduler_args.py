"""Argument checks of :class:`teleop.primitives.scheduler.PrimitiveScheduler`.

The primitives it schedules, its rest pose, its non-negative durations and its ``repeat`` flag; each
check returns the value as the scheduler stores it, or raises :class:`~him.errors.InvalidInputError`
saying what was received and what is allowed.
"""

from __future__ import annotations

import numbers
import operator
from collections.abc import Iterable, Mapping

import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError
from teleop.primitives.base import Primitive

__all__ = ["check_nonneg_seconds", "check_primitives", "check_repeat", "check_rest"]


def check_primitives(primitives: Mapping[int, Primitive] | Iterable[Primitive]) -> dict[int, Primitive]:
    """The primitives keyed by motion id, sorted by it.

    Args:
        primitives: a mapping motion id → :class:`Primitive`, or an iterable of primitives.

    Raises:
        InvalidInputError: no primitives, an entry that is not a :class:`Primitive`, a key that is not
            an int or is not its primitive's motion id, or two primitives for one motion.
    """
    items = primitives.items() if isinstance(primitives, Mapping) else None
    if items is None:
        if isinstance(primitives, (str, bytes, Primitive)) or not isinstance(primitives, Iterable):
            raise InvalidInputError(
                "primitives must be a mapping motion id → Primitive or an iterable of Primitive, "
                f"got {type(primitives).__name__}"
            )
        items = [(p.motion.id if isinstance(p, Primitive) else i, p) for i, p in enumerate(primitives)]
    out: dict[int, Primitive] = {}
    for key, p in items:
        if not isinstance(p, Primitive):
            raise InvalidInputError(f"primitives[{key!r}] must be a Primitive, got {type(p).__name__}")
        if isinstance(key, (bool, np.bool_)) or not isinstance(key, (numbers.Integral, np.integer)):
            raise InvalidInputError(f"primitive keys must be motion ids (int), got {key!r}")
        k = operator.index(key)
        if k != p.motion.id:
            raise InvalidInputError(
                f"primitives[{k}] performs motion {p.motion.id} ({p.name}); "
                "key each primitive by its motion id"
            )
        if k in out:
            raise InvalidInputError(f"two primitives for motion {k} ({p.name}); give one per motion")
        out[k] = p
    if not out:
        raise InvalidInputError("primitives is empty; give at least one, e.g. make_primitives(hand)")
    return dict(sorted(out.items()))


def check_rest(rest: npt.ArrayLike) -> np.ndarray:
    """The rest pose as (5, 3) float64, palm-frame metres, thumb first.

    Raises:
        InvalidInputError: not numbers, another shape than (5, 3), or non-finite values.
    """
    try:
        r = np.array(rest, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"rest must be (5, 3) numbers (metres), got {rest!r}") from None
    if r.shape != (5, 3) or not np.all(np.isfinite(r)):
        got = f"shape {r.shape}" if r.shape != (5, 3) else "non-finite values"
        raise InvalidInputError(
            f"rest must be (5, 3) finite palm-frame positions in metres (thumb first), got {got}"
        )
    return r


def check_nonneg_seconds(value: object, name: str) -> float:
    """``value`` as float seconds if it is finite and ≥ 0, else raise naming ``name``."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a number ≥ 0 (seconds), got {value!r}") from None
    if not np.isfinite(v) or v < 0:
        raise InvalidInputError(f"{name} must be finite and ≥ 0 (seconds), got {value!r}")
    return v


def check_repeat(repeat: object) -> bool:
    """``repeat`` as bool if it is True or False (Python's or numpy's), else raise."""
    if not isinstance(repeat, (bool, np.bool_)):
        raise InvalidInputError(f"repeat must be True or False, got {repeat!r}")
    return bool(repeat)
