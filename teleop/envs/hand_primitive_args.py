"""Argument checks of :class:`teleop.envs.hand_primitive_v0.HandPrimitiveEnv`.

The reward weights and scales, the observation's lookahead and the range of hand sizes given to its
constructor, and the options given to its ``reset``; each check returns the value as the env stores
it, or raises :class:`~him.errors.InvalidInputError` saying what was received and what is allowed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from him._validation import format_choices
from him.errors import HimError, InvalidInputError
from him.motions import get_motion
from teleop.hands.description import HandDescription, resolve_hand

__all__ = [
    "OPTION_KEYS",
    "check_hand_scale_range",
    "check_lookahead",
    "check_reset_options",
    "check_scale",
    "check_weight",
]

OPTION_KEYS = ("motion", "hand")
"""Keys that ``reset(options=...)`` accepts."""


def check_weight(value: object, name: str) -> float:
    """``value`` as a float, if it is a finite number ≥ 0 (a reward weight)."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInputError(f"{name} must be a finite number >= 0, got {value!r}")
    v = float(value)
    if not np.isfinite(v) or v < 0:
        raise InvalidInputError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def check_scale(value: object, name: str) -> float:
    """``value`` as a float, if it is a finite number > 0 (a reward term's scale)."""
    v = check_weight(value, name)
    if v <= 0:
        raise InvalidInputError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def check_lookahead(lookahead: object) -> tuple[int, ...]:
    """``lookahead`` as a tuple of ints, if it is a non-empty sequence of positive integers (steps)."""
    if isinstance(lookahead, str | bytes) or not isinstance(lookahead, Sequence) or not lookahead:
        raise InvalidInputError(
            f"lookahead must be a non-empty sequence of positive integers, got {lookahead!r}"
        )
    out = []
    for k in lookahead:
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
            raise InvalidInputError(f"lookahead must hold positive integers (steps ahead), got {lookahead!r}")
        out.append(int(k))
    return tuple(out)


def check_hand_scale_range(rng: object) -> tuple[float, float]:
    """``rng`` as ``(lo, hi)`` floats, if ``0.85 <= lo <= hi <= 1.15`` (hand sizes, 1 = nominal)."""
    try:
        lo, hi = (float(x) for x in rng)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InvalidInputError(f"hand_scale_range must be (lo, hi), got {rng!r}") from None
    if not (0.85 <= lo <= hi <= 1.15):
        raise InvalidInputError(f"hand_scale_range must satisfy 0.85 <= lo <= hi <= 1.15, got {rng!r}")
    return lo, hi


def check_reset_options(options: dict[str, Any] | None, hand: HandDescription) -> int | None:
    """The motion id that ``options`` asks for (None: none asked), once its keys are checked.

    Args:
        options: ``reset``'s options: None, or a dict of some of :data:`OPTION_KEYS`.
        hand: the env's hand; an ``options["hand"]`` must name the same model and fingers.
    """
    if options is None:
        return None
    if not isinstance(options, dict):
        raise InvalidInputError(f"options must be a dict or None, got {type(options).__name__}")
    unknown = [k for k in options if k not in OPTION_KEYS]
    if unknown:
        raise InvalidInputError(
            f"unknown reset option(s) {format_choices(unknown)}; expected some of: "
            f"{format_choices(OPTION_KEYS)}"
        )
    if "hand" in options:
        name = options["hand"]
        try:
            asked = resolve_hand(name)
        except HimError as e:
            raise InvalidInputError(f"reset option hand: {e}") from None
        if asked.mjcf != hand.mjcf or asked.fingers != hand.fingers:
            raise InvalidInputError(
                f"reset option hand={name!r} differs from this env's hand {hand.name!r}; the hand "
                "is fixed when the env is made (its spaces depend on it): make a new env with hand=..."
            )
    if "motion" in options and options["motion"] is not None:
        return get_motion(options["motion"]).id
    return None
