"""Reference policies of the environments and their evaluation over seeded episodes.

A policy is any object with ``reset(seed)`` (called at the start of every episode with the episode's
seed) and ``__call__(obs, info) -> action`` (``info`` is the one :meth:`reset` or the last
:meth:`step` returned); :class:`Policy` is that protocol.

* :class:`RandomPolicy`: samples the action space (seeded by ``reset``).
* :class:`ExpertPolicy`: the environment's own reference, ``env.unwrapped.expert_action()``: the
  grip-aware expert's normalised action for ``him/HandPrimitive-v0``, the subject's true label (the
  oracle) for ``him/HIMTeleop-v0``.
* :class:`RecognizerPolicy`: a fitted window-mode :class:`him.Recognizer` run online
  (:class:`him.stream.online.OnlineRecognizer`) on ``him/HIMTeleop-v0``'s sEMG. Each call feeds it the
  samples that are new in the observed window (``info["emg_new_samples"]``: the whole window after
  reset, then the step's hop) at their stream indices (``info["emg_stop_index"]``); its decisions
  become actions: a motion decision → that motion, an offset → 10 (rest), a rejected vote → the
  current action held. Several decisions in one step: the last one that is not rejected.

:func:`evaluate_policy` runs a policy for ``n`` episodes seeded ``seed, seed + 1, …`` and returns the
mean return and success (``info["success_rate"]`` of the last step when the env reports it, else
``info["is_success"]``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from him.errors import InvalidInputError
from him.motions import MOTIONS, REST_LABEL
from him.recognition.recognizer import Recognizer
from him.stream.online import OnlineRecognizer
from him.stream.source import Chunk

__all__ = [
    "EvaluationResult",
    "ExpertPolicy",
    "Policy",
    "RandomPolicy",
    "RecognizerPolicy",
    "evaluate_policy",
]

_REST_ACTION = len(MOTIONS)


@runtime_checkable
class Policy(Protocol):
    """What :func:`evaluate_policy` runs."""

    def reset(self, seed: int | None = None) -> None:
        """Start an episode."""

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The action for ``obs``."""


class RandomPolicy:
    """Uniform samples of ``action_space`` (seeded by :meth:`reset`)."""

    def __init__(self, action_space: gym.Space) -> None:
        if not isinstance(action_space, gym.Space):
            raise InvalidInputError(
                f"action_space must be a gymnasium Space, got {type(action_space).__name__}"
            )
        self.action_space = action_space

    def reset(self, seed: int | None = None) -> None:
        """Seed the action space."""
        self.action_space.seed(seed)

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """A random action."""
        return self.action_space.sample()


class ExpertPolicy:
    """The environment's reference action, ``env.unwrapped.expert_action()``.

    Raises:
        InvalidInputError: an environment without ``expert_action``.
    """

    def __init__(self, env: gym.Env) -> None:
        if not callable(getattr(getattr(env, "unwrapped", None), "expert_action", None)):
            raise InvalidInputError(
                f"ExpertPolicy needs an environment with an expert_action() method (him/HandPrimitive-v0, "
                f"him/HIMTeleop-v0), got {type(env).__name__}"
            )
        self.env = env

    def reset(self, seed: int | None = None) -> None:
        """Nothing to reset: the expert follows the environment's state."""

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The expert's action now."""
        return self.env.unwrapped.expert_action()


class RecognizerPolicy:
    """A fitted window-mode sEMG :class:`him.Recognizer` as a policy of ``him/HIMTeleop-v0``.

    Args:
        recognizer: a :class:`him.Recognizer` fitted with ``mode="window"`` and ``modality="semg"`` on
            16 channels at the env's 4 kHz (its classes are motion ids 0–9).
        online: keywords of :class:`him.stream.online.OnlineRecognizer` (``vote_n``,
            ``min_confidence``, …).

    Raises:
        NotFittedYetError: an unfitted recognizer.
        InvalidInputError: not a Recognizer, a trial-mode or Kinect model, classes that are not motion
            ids, or a bad online keyword.
    """

    def __init__(self, recognizer: Recognizer, **online: Any) -> None:
        if isinstance(recognizer, Recognizer) and hasattr(recognizer, "pipeline_"):
            if recognizer.modality != "semg":
                raise InvalidInputError(
                    f"RecognizerPolicy feeds the env's sEMG only; the model has modality="
                    f"{recognizer.modality!r}: fit Recognizer(modality='semg', mode='window')"
                )
            bad = [c for c in recognizer.classes_ if not (isinstance(c, int | np.integer) and 0 <= c < 10)]
            if bad:
                raise InvalidInputError(
                    f"the model's classes must be motion ids 0–9 (the env's actions), got {bad[:5]!r}"
                )
        self.online = OnlineRecognizer(recognizer, **online)  # checks the rest
        self.action = _REST_ACTION
        self.decisions: list[Any] = []

    def reset(self, seed: int | None = None) -> None:
        """Forget the stream: the next observation starts a new one (calibrating on its first 3 s)."""
        self.online.reset()
        self.action = _REST_ACTION
        self.decisions = []

    def __call__(self, obs: Any, info: dict[str, Any]) -> int:
        """Feed the new samples of ``obs`` (see the module docstring); return the current action.

        Raises:
            InvalidInputError: an ``info`` without ``emg_new_samples`` and ``emg_stop_index`` (not
                ``him/HIMTeleop-v0``), or a sampling rate other than the model's.
        """
        emg = obs["emg"] if isinstance(obs, dict) else obs
        try:
            n, stop, fs = int(info["emg_new_samples"]), int(info["emg_stop_index"]), float(info["fs"])
        except (KeyError, TypeError):
            raise InvalidInputError(
                "RecognizerPolicy needs the info of him/HIMTeleop-v0 (emg_new_samples, emg_stop_index, fs)"
            ) from None
        if abs(fs - self.online.fs) > 1e-9 * fs:
            raise InvalidInputError(
                f"the env streams at {fs:g} Hz but the model was fitted at {self.online.fs:g} Hz"
            )
        if n <= 0:
            return self.action
        samples = np.ascontiguousarray(np.asarray(emg, dtype=np.float32)[:, -n:].T)
        ts = np.arange(stop - n, stop, dtype=np.float64) / fs
        start = stop - n
        if start < self.online.position:  # overlap with what was fed already: only the new part
            samples, ts, start = (
                samples[self.online.position - start :],
                ts[self.online.position - start :],
                self.online.position,
            )
        for d in self.online.update(Chunk(samples, ts, None, start)):
            self.decisions.append(d)
            if d.kind == "motion":
                self.action = int(d.label)
            elif d.kind == "offset" or d.label == REST_LABEL:
                self.action = _REST_ACTION
        return self.action


class EvaluationResult(NamedTuple):
    """Mean return and success of a policy over episodes.

    Attributes:
        returns: (n,) float64 return of each episode.
        successes: (n,) float64 success of each episode in [0, 1].
        lengths: (n,) int64 steps of each episode.
    """

    returns: np.ndarray
    successes: np.ndarray
    lengths: np.ndarray

    @property
    def mean_return(self) -> float:
        """Mean return."""
        return float(np.mean(self.returns))

    @property
    def success(self) -> float:
        """Mean success."""
        return float(np.mean(self.successes))


def _success(info: dict[str, Any]) -> float:
    if "success_rate" in info:
        return float(info["success_rate"])
    return float(bool(info.get("is_success", False)))


def evaluate_policy(
    env: gym.Env,
    policy: Policy,
    n_episodes: int,
    seed: int = 0,
    *,
    max_steps: int | None = None,
    on_step: Callable[[], object] | None = None,
) -> EvaluationResult:
    """Run ``policy`` on ``env`` for ``n_episodes`` episodes seeded ``seed + k``.

    Args:
        env: the environment (its own truncation applies).
        policy: see :class:`Policy`.
        n_episodes: episodes, ≥ 1.
        seed: seed of the first episode (≥ 0).
        max_steps: stop an episode after this many steps (None: run to its end).
        on_step: called after every step (a progress bar).

    Raises:
        InvalidInputError: a bad count or seed, a policy without ``reset`` and ``__call__``.
    """
    for name, v, lo in (("n_episodes", n_episodes, 1), ("seed", seed, 0)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
            raise InvalidInputError(f"{name} must be an integer ≥ {lo}, got {v!r}")
    if not isinstance(policy, Policy):
        raise InvalidInputError(
            f"policy must have reset(seed) and __call__(obs, info), got {type(policy).__name__}"
        )
    returns, successes, lengths = [], [], []
    for k in range(int(n_episodes)):
        obs, info = env.reset(seed=int(seed) + k)
        policy.reset(int(seed) + k)
        total, steps, done = 0.0, 0, False
        while not done and (max_steps is None or steps < max_steps):
            obs, reward, terminated, truncated, info = env.step(policy(obs, info))
            total += float(reward)
            steps += 1
            done = terminated or truncated
            if on_step is not None:
                on_step()
        returns.append(total)
        successes.append(_success(info))
        lengths.append(steps)
    return EvaluationResult(np.array(returns), np.array(successes), np.array(lengths, dtype=np.int64))
