"""Every registered id: registration paths, spaces, determinism under a seed, finiteness, reward range."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import teleop
from teleop.envs import ENV_IDS, register_envs

STEPS = 25


def test_importing_teleop_registers_every_id_with_its_step_limit():
    for env_id in ENV_IDS:
        spec = gym.spec(env_id)
        assert spec.namespace == "him" and spec.version == 0 and spec.max_episode_steps > 0
    register_envs()  # idempotent
    assert set(ENV_IDS) <= set(gym.registry) and teleop.ENV_IDS == ENV_IDS


def test_the_gymnasium_entry_point_registers_the_ids():
    (ep,) = [e for e in importlib.metadata.entry_points(group="gymnasium.envs") if e.name == "him"]
    assert ep.value == "teleop.envs:register_envs" and ep.load() is register_envs


def test_a_fresh_interpreter_makes_the_envs_by_module_prefixed_id():
    code = (
        "import gymnasium as gym\n"
        "env = gym.make('teleop:him/HandPrimitive-v0', motion='pinch', hand_scale_range=(1.0, 1.0))\n"
        "obs, _ = env.reset(seed=0)\n"
        "print(type(env.unwrapped).__name__, obs.shape, 'him/HIMTeleop-v0' in gym.registry)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[0] == "HandPrimitiveEnv" and out.stdout.split()[-1] == "True"


def _rollout(env: gym.Env, seed: int) -> tuple[list[np.ndarray], list[float]]:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards = [obs], []
    for _ in range(STEPS):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(float(r))
        if term or trunc:
            break
    return observations, rewards


def _leaves(obs: object) -> list[np.ndarray]:
    return [np.asarray(v) for v in obs.values()] if isinstance(obs, dict) else [np.asarray(obs)]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_registered_env_is_sound(env_id):
    env = gym.make(env_id)
    lo, hi = env.unwrapped.reward_bounds
    first, rewards = _rollout(env, seed=7)
    for obs in first:
        assert env.observation_space.contains(obs)
        assert all(np.all(np.isfinite(x)) for x in _leaves(obs) if x.dtype.kind == "f")
    assert rewards and all(np.isfinite(r) and lo - 1e-9 <= r <= hi + 1e-9 for r in rewards)
    again, rewards2 = _rollout(env, seed=7)
    assert rewards2 == rewards
    for a, b in zip(first, again, strict=True):
        for x, y in zip(_leaves(a), _leaves(b), strict=True):
            np.testing.assert_array_equal(x, y)
    env.close()
