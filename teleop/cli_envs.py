"""The ``him evaluate-env`` verb: mean return and success of reference policies on the gymnasium envs.

``him evaluate-env [--env ID|all] [--episodes N] [--seed S] [--hand robot] [--model FILE] [--quick]
[--out FILE.md] [--overwrite]``

For each environment id the random policy and the expert (:mod:`teleop.envs.policies`) run for N
episodes seeded S, S + 1, …; on ``him/HIMTeleop-v0`` also the recogniser policy: a window-mode
sEMG model from ``--model``, or, without it, a small ADAG model trained here on a tiny generated data
set (:func:`train_small_recognizer`: two simulated subjects of data-set seed S). The HIMTeleop
sessions are then new sessions of those two subjects, and its motions are the model's classes. The
result is a markdown table, printed and optionally written to ``--out``.

Everything is checked before any episode runs (the model file, the output path, the hand). Ctrl-C
(or SIGTERM) stops cleanly with exit code 130 (143), without a traceback and without writing ``--out``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from him._validation import format_choices
from him.cli.argtypes import integer
from him.errors import InvalidInputError
from him.motions import get_motion
from teleop.cli_signals import exit_code, how_stopped, sigterm_as_interrupt

if TYPE_CHECKING:  # the recogniser loads scikit-learn: imported where a verb uses it
    from him.recognition.recognizer import Recognizer

__all__ = [
    "ENV_CHOICES",
    "QUICK_MOTIONS",
    "EvaluationRow",
    "format_table",
    "register_evaluate_env",
    "run_evaluation",
    "train_small_recognizer",
]

_COUNT = integer("an integer", 1)
_SEED = integer("an integer seed", 0, 2**31 - 1)

ENV_CHOICES = ("all", "him/HandPrimitive-v0", "him/HIMTeleop-v0")
"""Values of ``--env``."""
QUICK_MOTIONS = (0, 2, 8)
"""The motions of ``--quick`` (pinch, squeeze, rotary_step): its model and its HIMTeleop sessions."""
TRAIN_SUBJECTS = (0, 1)
"""Subjects of the small model's data set (and of the HIMTeleop sessions it is evaluated on)."""


class EvaluationRow(NamedTuple):
    """One line of the table: a policy on an environment."""

    env_id: str
    policy: str
    episodes: int
    mean_return: float
    sd_return: float
    success: float
    mean_steps: float
    wall_s: float


def train_small_recognizer(
    motions: Sequence[int] = tuple(range(10)),
    *,
    repetitions: int = 2,
    seed: int = 0,
    difficulty: str = "default",
) -> Recognizer:
    """A window-mode ADAG sEMG recogniser of ``motions``, fitted on :data:`TRAIN_SUBJECTS` × ``repetitions``.

    The data set is generated in memory (:func:`teleop.generate.demonstrator.simulate_session`, the
    ``mini`` protocol with one key frame per trial), about 0.3 s per trial on one core.
    """
    from him.recognition import trials_from_recording
    from him.recognition.recognizer import Recognizer
    from teleop.generate.demonstrator import simulate_session
    from teleop.generate.protocol import get_preset

    protocol = get_preset("mini").replace(
        n_subjects=len(TRAIN_SUBJECTS),
        repetitions=repetitions,
        motions=tuple(motions),
        difficulty=difficulty,
        key_frames=1,
        store_rgb=False,
    )
    trials, labels = [], []
    for s in TRAIN_SUBJECTS:
        ts = trials_from_recording(simulate_session(protocol, s, seed))
        trials += ts.trials
        labels.append(ts.labels)
    return Recognizer(modality="semg", classifier="adag", mode="window").fit(trials, np.concatenate(labels))


def _row(env_id: str, name: str, result: Any, wall: float) -> EvaluationRow:
    return EvaluationRow(
        env_id,
        name,
        len(result.returns),
        result.mean_return,
        float(np.std(result.returns)),
        result.success,
        float(np.mean(result.lengths)),
        wall,
    )


def run_evaluation(
    env_ids: Sequence[str] = ("him/HandPrimitive-v0", "him/HIMTeleop-v0"),
    *,
    episodes: int = 5,
    seed: int = 0,
    hand: str = "robot",
    model: Recognizer | None = None,
    quick: bool = False,
    log: Callable[[str], object] = lambda s: None,
) -> list[EvaluationRow]:
    """Evaluate the random policy, the expert and (HIMTeleop) the recogniser policy; see the module docstring.

    Args:
        env_ids: the registered ids to evaluate.
        episodes: episodes per policy, ≥ 1, seeded ``seed + k``.
        seed: the first episode's seed, and the small model's data-set seed.
        hand: the hand of both envs.
        model: a fitted window-mode sEMG recogniser; None trains :func:`train_small_recognizer`.
        quick: one-motion HIMTeleop sessions of :data:`QUICK_MOTIONS` and a model of two repetitions.
        log: receives one line per policy.

    Raises:
        InvalidInputError: an unknown id, a bad count or seed, a model that cannot drive HIMTeleop.
    """
    import gymnasium as gym

    from teleop.envs import register_envs
    from teleop.envs.policies import ExpertPolicy, RandomPolicy, RecognizerPolicy, evaluate_policy

    register_envs()
    for env_id in env_ids:
        if env_id not in ENV_CHOICES[1:]:
            raise InvalidInputError(
                f"unknown environment {env_id!r}; expected one of: {format_choices(ENV_CHOICES[1:])}"
            )
    rows: list[EvaluationRow] = []
    for env_id in env_ids:
        kwargs: dict[str, Any] = {"hand": hand}
        policies: list[tuple[str, Callable[[gym.Env], Any]]] = [
            ("random", lambda e: RandomPolicy(e.action_space)),
            ("expert", ExpertPolicy),
        ]
        if env_id == "him/HIMTeleop-v0":
            if model is None:
                t0 = time.perf_counter()
                motions = QUICK_MOTIONS if quick else tuple(range(10))
                model = train_small_recognizer(motions, repetitions=2 if quick else 3, seed=seed)
                log(
                    f"trained a small ADAG model of {len(motions)} motions ({time.perf_counter() - t0:.1f} s)"
                )
                kwargs.update(subject_ids=TRAIN_SUBJECTS, population_seed=seed)
            kwargs.update(motions=tuple(int(c) for c in model.classes_), n_motions=1 if quick else 3)
            policies.append(("recognizer", lambda e, rec=model: RecognizerPolicy(rec)))
        env = gym.make(env_id, **kwargs)
        try:
            for name, make in policies:
                t0 = time.perf_counter()
                result = evaluate_policy(env, make(env), episodes, seed)
                rows.append(_row(env_id, name, result, time.perf_counter() - t0))
                r = rows[-1]
                log(
                    f"{env_id} {name}: return {r.mean_return:.1f}, "
                    f"success {100 * r.success:.0f} %, {r.wall_s:.1f} s"
                )
        finally:
            env.close()
    return rows


def format_table(rows: Sequence[EvaluationRow], *, title: str | None = None) -> str:
    """The rows as a markdown table (mean ± sd return, success in %, mean episode length)."""
    lines = [f"## {title}", ""] if title else []
    lines += [
        "| environment | policy | episodes | return (mean ± sd) | success | steps/episode |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r.env_id} | {r.policy} | {r.episodes} | {r.mean_return:.2f} ± {r.sd_return:.2f} | "
            f"{100 * r.success:.0f} % | {r.mean_steps:.0f} |"
        )
    return "\n".join(lines) + "\n"


# -- the verb --------------------------------------------------------------------------------------


def check_arguments(args: argparse.Namespace) -> tuple[list[str], Recognizer | None, Path | None]:
    """Check the verb's arguments before any work: the env ids, the output, the hand, the model."""
    from teleop.cli_teleop import check_output, load_window_model
    from teleop.hands.description import resolve_hand

    env_ids = list(ENV_CHOICES[1:]) if args.env == "all" else [args.env]
    out = None if args.out is None else Path(args.out)
    if out is not None:
        check_output(out, "--out", ".md", args.overwrite)
    resolve_hand(args.hand)
    model = None
    if args.model is not None:
        model = load_window_model(args.model)
        if model.modality != "semg":
            raise InvalidInputError(
                f"--model {args.model} has modality {model.modality!r}; the recogniser policy reads "
                "sEMG only (him train ... --mode window --modality semg)"
            )
        for c in model.classes_:
            get_motion(int(c))
    return env_ids, model, out


def _cmd_evaluate_env(args: argparse.Namespace) -> int:
    env_ids, model, out = check_arguments(args)
    log = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr))
    try:
        with sigterm_as_interrupt():
            rows = run_evaluation(
                env_ids,
                episodes=args.episodes,
                seed=args.seed,
                hand=args.hand,
                model=model,
                quick=args.quick,
                log=log,
            )
    except KeyboardInterrupt as exc:
        how, code = how_stopped(exc), exit_code(exc)
        print(f"him evaluate-env: {how}; nothing was written", file=sys.stderr)
        return code
    table = format_table(
        rows,
        title=f"Policies on the him environments (hand {args.hand}, first seed {args.seed})",
    )
    print(table, end="")
    if out is not None:
        out.write_text(table, encoding="utf-8")
        print(f"wrote {out}")
    return 0


def register_evaluate_env(sub: argparse._SubParsersAction) -> None:
    """Add ``him evaluate-env``."""
    p = sub.add_parser(
        "evaluate-env",
        help="mean return and success of the random, expert and recogniser policies on the him envs",
        description="Run the random policy, the expert and (him/HIMTeleop-v0) a window-mode sEMG recogniser "
        "for N seeded episodes on him/HandPrimitive-v0 and him/HIMTeleop-v0 and print a markdown table of "
        "their mean return and success. Without --model a small ADAG model is trained first on a tiny "
        "generated data set (two subjects).",
    )
    p.add_argument("--env", default="all", choices=ENV_CHOICES, help="environment id, or all (default all)")
    p.add_argument("--episodes", type=_COUNT, default=5, help="episodes per policy (default 5)")
    p.add_argument(
        "--seed", type=_SEED, default=0, help="seed of the first episode and of the small model (default 0)"
    )
    p.add_argument(
        "--hand", default="robot", help="human, robot, or the path of a hand .toml (default robot)"
    )
    p.add_argument("--model", default=None, help="window-mode sEMG model file (default: train a small one)")
    p.add_argument(
        "--quick", action="store_true", help="one-motion sessions of three motions, a smaller model"
    )
    p.add_argument("--out", default=None, help="markdown file to write the table to")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_evaluate_env)
