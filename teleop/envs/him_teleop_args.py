"""Argument checks of :class:`teleop.envs.him_teleop_v0.HIMTeleopEnv`.

Its constructor's counts, flags, motions and the subjects' session (ids, rests, difficulty), checked
before any episode starts, the options given to its ``reset`` and the action given to its ``step``;
each check returns the value as the env uses it, or raises :class:`~him.errors.InvalidInputError`
saying what was received and what is allowed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from him._validation import format_choices
from him.emg.envelope import CALIBRATION_S
from him.emg.subject import SubjectModel
from him.errors import InvalidInputError
from him.motions import MOTIONS, get_motion
from teleop.envs.primitive_executor import REST_ACTION
from teleop.generate.live_args import check_live_args
from teleop.generate.protocol import Protocol

__all__ = [
    "OPTION_KEYS",
    "check_action",
    "check_count",
    "check_flag",
    "check_initial_rest_s",
    "check_motion_ids",
    "check_reset_options",
    "check_session",
    "check_subject_ids",
]

OPTION_KEYS = ("motions", "subject", "hand")
"""Keys that ``reset(options=...)`` accepts."""


def check_flag(value: object, name: str) -> bool:
    """``value`` as a bool, if it is True or False."""
    if not isinstance(value, bool | np.bool_):
        raise InvalidInputError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_count(value: object, name: str, lo: int, hi: int) -> int:
    """``value`` as an int, if it is an integer in ``lo``–``hi``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not lo <= value <= hi:
        raise InvalidInputError(f"{name} must be an integer in {lo}–{hi}, got {value!r}")
    return int(value)


def check_motion_ids(motions: object, name: str) -> tuple[int, ...]:
    """The motion ids of ``motions``, a non-empty sequence of motion ids 0–9 or names."""
    if isinstance(motions, str | bytes) or not isinstance(motions, Sequence) or len(motions) == 0:
        raise InvalidInputError(
            f"{name} must be a non-empty sequence of motion ids 0–9 or names "
            f"({format_choices(m.name for m in MOTIONS)}), got {motions!r}"
        )
    return tuple(get_motion(m).id for m in motions)


def check_initial_rest_s(initial_rest_s: float) -> float:
    """``initial_rest_s`` as a float, if it is :data:`~him.emg.envelope.CALIBRATION_S`–600 s."""
    if initial_rest_s != initial_rest_s or not CALIBRATION_S <= initial_rest_s <= 600:
        raise InvalidInputError(
            f"initial_rest_s must be {CALIBRATION_S:g}–600 s (the online segmenter calibrates on the "
            f"first {CALIBRATION_S:g} s, which must be rest), got {initial_rest_s!r}"
        )
    return float(initial_rest_s)


def check_subject_ids(subject_ids: object) -> tuple[int, ...]:
    """``subject_ids`` as a tuple of ints, if it is a non-empty sequence of ids ≥ 0."""
    if isinstance(subject_ids, str) or not isinstance(subject_ids, Sequence) or not subject_ids:
        raise InvalidInputError(f"subject_ids must be a non-empty sequence of ids ≥ 0, got {subject_ids!r}")
    return tuple(check_count(s, "a subject id", 0, 10**6) for s in subject_ids)


def check_reset_options(options: dict[str, Any] | None) -> tuple[tuple[int, ...] | None, int | None]:
    """The motions and the subject id that ``options`` asks for (None: not asked), once its keys are checked.

    Args:
        options: ``reset``'s options: None, or a dict of some of :data:`OPTION_KEYS`. Its ``"hand"``
            is left to the env, which rebuilds its tasks for that hand.
    """
    if options is None:
        return None, None
    if not isinstance(options, dict):
        raise InvalidInputError(f"options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(options) - set(OPTION_KEYS))
    if unknown:
        raise InvalidInputError(
            f"unknown reset option(s) {format_choices(map(repr, unknown))}; expected any of: "
            f"{format_choices(OPTION_KEYS)}"
        )
    motions = None if "motions" not in options else check_motion_ids(options["motions"], "options['motions']")
    subject = (
        None if "subject" not in options else check_count(options["subject"], "options['subject']", 0, 10**6)
    )
    return motions, subject


def check_session(
    subject_id: int,
    population_seed: int,
    difficulty: str,
    rest_s: tuple[float, float],
    initial_rest_s: float,
    *,
    chunk_s: float,
    protocol: Protocol,
) -> None:
    """Check the subjects' sessions: draw one subject's sEMG model and check its session's arguments.

    Args:
        subject_id: a subject id, as ``SubjectModel.sample`` takes it.
        population_seed: the seed of the subjects' population, as ``SubjectModel.sample`` takes it.
        difficulty: a preset of :data:`him.emg.subject.DIFFICULTY_PRESETS`.
        rest_s: the range of the rests after each motion, (lo, hi) s.
        initial_rest_s: the rest that opens the session, s.
        chunk_s: the stream time of one env step, s.
        protocol: the sessions' protocol.

    Raises:
        InvalidInputError: from ``SubjectModel.sample`` or
            :func:`teleop.generate.live_args.check_live_args`, the first argument found wrong.
    """
    SubjectModel.sample(subject_id, population_seed, difficulty)
    check_live_args(
        subject=0,
        motions=None,
        n_motions=1,
        rest_s=rest_s,
        initial_rest_s=initial_rest_s,
        chunk_s=chunk_s,
        realtime=False,
        frames=False,
        seed=0,
        difficulty=None,
        protocol=protocol,
        prefetch=False,
        t0=0.0,
        history_s=60.0,
    )


def check_action(action: object) -> int:
    """``action`` as an int, if it is one integer 0–10 of ``Discrete(11)`` (a Python or NumPy integer)."""
    a = action
    if isinstance(a, np.ndarray | np.generic):
        if a.shape != ():
            raise InvalidInputError(
                f"action must be one integer 0–10 (Discrete(11)), got an array of shape {a.shape}"
            )
        if not np.issubdtype(a.dtype, np.integer):
            raise InvalidInputError(f"action must be an integer 0–10 (Discrete(11)), got dtype {a.dtype}")
        a = a.item()
    if isinstance(a, bool) or not isinstance(a, int):
        raise InvalidInputError(
            f"action must be an integer 0–10 (Discrete(11)), got {type(action).__name__} {action!r}"
        )
    if not 0 <= a <= REST_ACTION:
        raise InvalidInputError(
            f"action {a} is outside Discrete(11): 0–9 are the motions "
            f"({format_choices(f'{m.id}={m.name}' for m in MOTIONS)}), 10 is rest"
        )
    return a
