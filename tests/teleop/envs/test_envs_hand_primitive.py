"""him/HandPrimitive-v0: spaces, the action mapping, bad input, rendering, the expert against random."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import teleop  # noqa: F401  (registers the ids)
from him.errors import InvalidInputError
from teleop.envs.hand_primitive_v0 import HandPrimitiveEnv

# A fixed size keeps each test to one compiled model per motion.
NOMINAL = {"hand_scale_range": (1.0, 1.0)}


@pytest.fixture(scope="module")
def dial_env():
    env = HandPrimitiveEnv("robot", "rotary_step", **NOMINAL)
    yield env
    env.close()


def run_episode(env: HandPrimitiveEnv, policy, seed: int) -> tuple[float, dict, int]:
    obs, info = env.reset(seed=seed)
    total, n = 0.0, 0
    while True:
        obs, r, term, trunc, info = env.step(policy(obs))
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        assert 0.0 <= r <= env.tip_weight + env.object_weight
        total, n = total + r, n + 1
        if term or trunc:
            return total, info, n


@pytest.mark.parametrize("render_mode", [None, "rgb_array", "depth_array"])
def test_check_env_passes(render_mode):
    env = gym.make("him/HandPrimitive-v0", motion="pinch", render_mode=render_mode, **NOMINAL).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # the observation is unbounded by design (velocities): documented in the class docstring
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum) value is")
        check_env(env, skip_render_check=False)
    env.close()


def test_observation_parts_name_the_state(dial_env):
    env = dial_env
    obs, _ = env.reset(seed=3)
    t = env.task
    sl = env.obs_slices
    assert sl["phase"].stop == env.observation_space.shape[0]
    np.testing.assert_allclose(obs[sl["joint_pos"]], t.joint_pos(), atol=1e-6)
    np.testing.assert_allclose(obs[sl["tips"]].reshape(-1, 3), t.tips_palm(), atol=1e-6)
    np.testing.assert_allclose(obs[sl["object_pose"]], t.object_pose(), atol=1e-6)
    assert obs[sl["motion"]].tolist() == [float(i == 8) for i in range(10)]
    ahead = obs[sl["target_tips"]].reshape(len(env.lookahead), -1, 3)
    np.testing.assert_allclose(ahead, t.target_tips(np.array(env.lookahead) * t.control_dt), atol=1e-6)


def test_actions_map_linearly_onto_the_control_ranges_and_are_clipped(dial_env):
    env = dial_env
    env.reset(seed=0)
    t = env.task
    lo, hi = t.ctrl_low, t.ctrl_high
    np.testing.assert_allclose(env._ctrl(-np.ones(env.n_act, np.float32)), lo)
    np.testing.assert_allclose(env._ctrl(np.ones(env.n_act, np.float32)), hi)
    np.testing.assert_allclose(env._ctrl(np.zeros(env.n_act, np.float32)), 0.5 * (lo + hi))
    np.testing.assert_allclose(env._ctrl(np.full(env.n_act, 7.0, np.float32)), hi)  # clipped to the box
    # the expert's control survives the normalisation (float32: within 1e-6 of the range)
    ctrl = env.expert.act()
    np.testing.assert_allclose(
        env._ctrl(env._normalise(ctrl)), np.clip(ctrl, lo, hi), atol=1e-5 * (hi - lo).max()
    )


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (np.zeros(3, np.float32), r"shape \(16,\).*got \(3,\)"),
        (np.zeros((16, 1), np.float32), r"shape \(16,\)"),
        (np.zeros(16, np.int64), "floating point.*int64"),
        (np.array([np.nan] + [0.0] * 15, np.float32), r"action\[0\] is nan"),
        (np.array([0.0] * 15 + [np.inf], np.float32), r"action\[15\] is inf"),
        ("left", "shape"),
    ],
)
def test_bad_actions_are_refused_before_anything_moves(dial_env, action, match):
    env = dial_env
    env.reset(seed=0)
    before = env.task.data.qpos.copy(), env.task.t
    with pytest.raises(InvalidInputError, match=match):
        env.step(action)
    assert env.task.t == before[1] and np.array_equal(env.task.data.qpos, before[0])


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"motion": "juggle"}, "unknown motion 'juggle'.*pinch"),
        ({"motion": 12}, "12"),
        ({"hand": "shadow"}, "unknown hand 'shadow'.*human.*robot"),
        ({"hand": "human"}, "differs from this env's hand 'robot'.*make a new env"),
        ({"speed": 2}, "unknown reset option.*speed.*motion, hand"),
    ],
)
def test_bad_reset_options_name_the_valid_ones(dial_env, options, match):
    with pytest.raises(InvalidInputError, match=match):
        dial_env.reset(seed=0, options=options)


def test_reset_options_choose_the_motion():
    env = HandPrimitiveEnv("human", **NOMINAL)
    env.reset(seed=0, options={"motion": "squeeze"})
    assert env.task.motion.name == "squeeze"
    env.reset(seed=0, options={"motion": 3, "hand": "human"})
    assert env.task.motion.name == "twiddle"
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"motion": "juggle"}, "unknown motion"),
        ({"hand": "shadow"}, "unknown hand 'shadow'"),
        ({"render_mode": "human"}, "unknown render_mode 'human'.*rgb_array.*depth_array"),
        ({"tip_weight": -1.0}, "tip_weight must be a finite number >= 0"),
        ({"object_scale_m": 0.0}, "object_scale_m must be a finite number > 0"),
        ({"lookahead": (1, 0)}, "lookahead must hold positive integers"),
        ({"hand_scale_range": (0.5, 1.0)}, r"0.85 <= lo <= hi <= 1.15"),
        ({"randomize": "yes"}, "randomize must be True or False"),
    ],
)
def test_bad_constructor_arguments(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        HandPrimitiveEnv(**kwargs)


def test_stepping_after_the_end_needs_a_reset(dial_env):
    env = dial_env
    env.reset(seed=0)
    n = 0
    while True:
        n += 1
        *_, term, _, _ = env.step(env.expert_action())
        if term:
            break
    assert n == pytest.approx(env.task.episode_s / env.task.control_dt, abs=1) or env.task.failed()
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        env.step(env.action_space.sample())
    env.reset(seed=1)
    env.step(env.action_space.sample())  # a reset starts a new episode


def test_the_same_seed_gives_the_same_episode():
    env = HandPrimitiveEnv("human")  # motion and hand size drawn from the seed
    runs = []
    for _ in range(2):
        obs, info = env.reset(seed=11)
        env.action_space.seed(5)
        seq = [obs]
        for _ in range(20):
            seq.append(env.step(env.action_space.sample())[0])
        runs.append((np.array(seq), info["motion"], info["hand_scale"]))
    assert runs[0][1:] == runs[1][1:]
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    obs2, info2 = env.reset(seed=12)
    assert not np.array_equal(obs2, runs[0][0][0]) or info2["motion"] != runs[0][1]
    env.close()


def test_rendering_gives_colour_and_kinect_depth():
    rgb_env = HandPrimitiveEnv("robot", "rotary_step", render_mode="rgb_array", **NOMINAL)
    rgb_env.reset(seed=0)
    img = rgb_env.render()
    assert img.dtype == np.uint8 and img.shape == (240, 320, 3) and img.std() > 5
    rgb_env.close()
    d_env = HandPrimitiveEnv("robot", "rotary_step", render_mode="depth_array", **NOMINAL)
    d_env.reset(seed=0)
    depth = d_env.render()
    assert depth.dtype == np.uint16 and depth.shape == (240, 320)
    valid = depth[depth > 0]
    assert valid.size > 1000 and 400 <= np.median(valid) <= 4000  # millimetres, within the Kinect range
    d_env.close()


@pytest.mark.parametrize(("hand", "motion"), [("human", "twiddle"), ("robot", "pinch")])
def test_the_expert_solves_what_a_random_policy_does_not(hand, motion):
    env = HandPrimitiveEnv(hand, motion, **NOMINAL)
    ret_e, info_e, _ = run_episode(env, lambda obs: env.expert_action(), seed=0)
    rng = np.random.default_rng(0)
    ret_r, info_r, _ = run_episode(env, lambda obs: rng.uniform(-1, 1, env.n_act).astype(np.float32), seed=0)
    assert info_e["is_success"] and not info_r["is_success"]
    assert ret_e > 1.2 * ret_r
    assert info_e["progress"] > info_r["progress"]
    env.close()
