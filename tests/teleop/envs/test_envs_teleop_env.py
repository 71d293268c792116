"""him/HIMTeleop-v0: the env checker, spaces, determinism, rewards, episode semantics and rendering."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import teleop  # noqa: F401  (MUJOCO_GL)
from teleop.envs import register_envs
from teleop.envs.him_teleop_v0 import HIMTeleopEnv

SHORT = {"n_motions": 1, "motions": ["pinch"], "rest_s": (1.0, 1.0)}
"""One pinch after the 3 s calibration rest: about 125 steps."""
INFO_KEYS = {
    "true_label", "executed", "phase", "failure", "completed", "object", "reward_terms", "transferred",
    "n_motions", "success_rate", "is_success", "t", "fs", "emg_new_samples", "emg_stop_index",
}  # fmt: skip


def _run(env: gym.Env, seed: int, policy: str = "expert", actions_seed: int = 0):
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(actions_seed)
    steps = []
    done = False
    while not done:
        a = env.unwrapped.expert_action() if policy == "expert" else int(rng.integers(11))
        obs, r, term, trunc, info = env.step(a)
        steps.append((a, obs, r, info))
        done = term or trunc
    return steps, term


@pytest.mark.parametrize("render_mode", [None, "rgb_array", "depth_array"])
def test_the_env_checker_passes_in_every_render_mode(render_mode):
    register_envs()
    env = gym.make("him/HIMTeleop-v0", render_mode=render_mode, **SHORT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker warns about what it does not fail on
        check_env(env.unwrapped)
    env.close()


def test_spaces_metadata_and_registration():
    register_envs()
    env = gym.make("him/HIMTeleop-v0", **SHORT)
    assert env.spec.max_episode_steps == 1200
    assert env.observation_space == gym.spaces.Box(-1e6, 1e6, (16, 800), np.float32)
    assert env.action_space == gym.spaces.Discrete(11)
    assert env.metadata["render_fps"] == 20
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space and set(info) == INFO_KEYS
    assert info["emg_new_samples"] == 800 and info["emg_stop_index"] == 800 and info["true_label"] == 10
    env.close()


def test_an_oracle_episode_ends_after_the_closing_rest_with_rewards_in_their_range():
    env = HIMTeleopEnv(**SHORT, switch_penalty=0.5, success_bonus=4.0)
    steps, terminated = _run(env, seed=1)
    assert terminated
    assert set(steps[-1][3]) == INFO_KEYS
    rewards = np.array([r for _, _, r, _ in steps])
    assert env.reward_bounds == (-0.5, 5.0)
    assert np.all(np.isfinite(rewards)) and rewards.min() >= -0.5 and rewards.max() <= 5.0
    for _, obs, r, info in steps:
        assert np.all(np.isfinite(obs)) and obs.dtype == np.float32
        assert r == pytest.approx(sum(info["reward_terms"].values()))
    labels = [info["true_label"] for _, _, _, info in steps]
    assert set(labels) == {0, 10} and labels[0] == 10 and labels[-1] == 10
    # The oracle starts the pinch at the step its label appears; rest does not abort it.
    first = labels.index(0)
    assert steps[first][3]["executed"] == 0 and steps[first][3]["reward_terms"]["switch"] == -0.5
    completed = [info["completed"] for _, _, _, info in steps if info["completed"]]
    assert len(completed) == 1 and completed[0]["motion"] == 0 and not completed[0]["aborted"]
    assert completed[0]["start_s"] == pytest.approx(steps[first - 1][3]["t"])
    # The 3 s of calibration rest and the pinch with its rest: 2 + 3 + 2 s at 20 steps/s, roughly.
    assert 100 < len(steps) < 200
    # Two commands (pinch, rest); the matches are all steps but the overrun of the primitive.
    assert sum(info["reward_terms"]["switch"] for _, _, _, info in steps) == -1.0
    assert sum(info["reward_terms"]["match"] for _, _, _, info in steps) > 0.8 * len(steps)
    env.close()


def test_the_oracle_earns_more_than_random_actions():
    env = HIMTeleopEnv(**SHORT)
    expert = sum(r for _, _, r, _ in _run(env, seed=2)[0])
    random = sum(r for _, _, r, _ in _run(env, seed=2, policy="random")[0])
    assert expert > random + 50
    env.close()


def test_episodes_are_reproducible_under_a_seed():
    a, b = HIMTeleopEnv(**SHORT), HIMTeleopEnv(**SHORT)
    ra, _ = _run(a, seed=5, policy="random", actions_seed=3)
    rb, _ = _run(b, seed=5, policy="random", actions_seed=3)
    assert len(ra) == len(rb)
    for (_, oa, xa, ia), (_, ob, xb, ib) in zip(ra, rb, strict=True):
        assert np.array_equal(oa, ob) and xa == xb
        assert ia["executed"] == ib["executed"] and ia["completed"] == ib["completed"]
    # The same env, reset again with the seed, repeats it (the cached tasks keep no state).
    again, _ = _run(a, seed=5, policy="random", actions_seed=3)
    assert [x for _, _, x, _ in again] == [x for _, _, x, _ in ra]
    other = a.reset(seed=6)[0]
    assert not np.array_equal(other, ra[0][1])
    a.close()
    b.close()


def test_a_new_motion_aborts_the_running_one_but_rest_lets_it_finish():
    env = HIMTeleopEnv(**SHORT)
    env.reset(seed=0, options={"motions": ["pinch"]})
    info = env.step(0)[4]
    assert info["executed"] == 0 and info["phase"] > 0
    for _ in range(5):
        info = env.step(10)[4]
    assert info["executed"] == 0  # rest is no command: the pinch runs on
    info = env.step(8)[4]
    assert info["executed"] == 8
    assert info["completed"]["motion"] == 0 and info["completed"]["aborted"]
    assert not info["completed"]["success"]
    for _ in range(200):  # rotary_step lasts 4 s + 0.25 s of settle: done after 85 steps
        _, _, term, _, info = env.step(8)
        if info["completed"] or term:
            break
    assert info["completed"]["motion"] == 8 and not info["completed"]["aborted"]
    info = env.step(8)[4]
    # Held after its end: not repeated.
    assert info["executed"] == 10 and info["phase"] == 0.0 and info["completed"] == {}
    env.close()


def test_the_kinect_crop_joins_the_observation():
    env = HIMTeleopEnv(**SHORT, include_kinect=True)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"emg", "kinect"} and obs["kinect"].shape == (200, 200)
    assert obs in env.observation_space
    for _ in range(10):
        obs = env.step(10)[0]
    assert obs in env.observation_space and obs["kinect"].dtype == np.uint16
    assert (obs["kinect"] > 0).mean() > 0.2  # the subject's hand and the scene, mm
    env.close()


@pytest.mark.parametrize(
    ("mode", "shape", "dtype"), [("rgb_array", (60, 80, 3), np.uint8), ("depth_array", (60, 80), np.uint16)]
)
def test_render_returns_the_documented_frames(mode, shape, dtype):
    env = HIMTeleopEnv(**SHORT, render_mode=mode, width=80, height=60)
    env.reset(seed=0)
    env.step(0)
    frame = env.render()
    assert frame.shape == shape and frame.dtype == dtype and frame.any()
    env.close()
    assert HIMTeleopEnv(**SHORT).render() is None


def test_a_hand_given_at_reset_rebuilds_the_tasks():
    env = HIMTeleopEnv(**SHORT)
    env.reset(seed=0)
    robot = env.unwrapped.executor.task(0).hand_name
    env.reset(seed=0, options={"hand": "human"})
    assert env.unwrapped.executor.task(0).hand_name != robot
    env.close()
