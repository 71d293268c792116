"""him/HIMTeleop-v0 runs in gymnasium's SyncVectorEnv and AsyncVectorEnv (2 workers)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import teleop  # noqa: F401  (MUJOCO_GL)
from teleop.envs import register_envs

SHORT = {"n_motions": 1, "motions": ["pinch"], "rest_s": (1.0, 1.0)}


def _make():
    register_envs()
    return gym.make("him/HIMTeleop-v0", **SHORT)


@pytest.mark.parametrize("vector", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
def test_both_vector_envs_step_two_workers(vector):
    venv = vector([_make, _make])
    try:
        obs, info = venv.reset(seed=[3, 4])
        assert obs.shape == (2, 16, 800) and obs.dtype == np.float32
        assert not np.array_equal(obs[0], obs[1])  # different seeds, different sessions
        venv.action_space.seed(0)
        for _ in range(20):
            obs, reward, _, _, info = venv.step(venv.action_space.sample())
        assert obs.shape == (2, 16, 800) and np.all(np.isfinite(obs))
        assert reward.shape == (2,) and np.all(np.isfinite(reward))
        assert info["executed"].shape == (2,)
    finally:
        venv.close()


def test_reset_and_step_infos_have_the_same_keys_and_types():
    env = _make()
    _, first = env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(30):
        _, _, _, _, info = env.step(env.action_space.sample())
        assert info.keys() == first.keys()
        for key in ("completed", "object", "reward_terms"):
            assert isinstance(first[key], dict) and isinstance(info[key], dict)
        assert isinstance(info["phase"], float) and isinstance(first["phase"], float)
    env.close()
