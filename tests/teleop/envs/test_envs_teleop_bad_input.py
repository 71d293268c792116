"""him/HIMTeleop-v0 refuses bad actions, reset options and arguments, saying what is allowed."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import teleop  # noqa: F401  (MUJOCO_GL)
from him.errors import InvalidInputError
from teleop.envs.him_teleop_v0 import HIMTeleopEnv

SHORT = {"n_motions": 1, "motions": ["pinch"], "rest_s": (1.0, 1.0)}


@pytest.fixture(scope="module")
def env():
    e = HIMTeleopEnv(**SHORT)
    e.reset(seed=0)
    yield e
    e.close()


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (
            11,
            r"action 11 is outside Discrete\(11\): 0–9 are the motions "
            r"\(0=pinch, .*9=linear_step\), 10 is rest",
        ),
        (-1, r"action -1 is outside Discrete\(11\)"),
        (np.int64(12), r"action 12 is outside Discrete\(11\)"),
        (2.0, r"action must be an integer 0–10 \(Discrete\(11\)\), got float 2.0"),
        ("3", r"action must be an integer 0–10 \(Discrete\(11\)\), got str '3'"),
        (True, r"action must be an integer 0–10 \(Discrete\(11\)\), got bool True"),
        (None, r"action must be an integer 0–10 \(Discrete\(11\)\), got NoneType None"),
        (np.array([1]), r"action must be one integer 0–10 \(Discrete\(11\)\), got an array of shape \(1,\)"),
        (np.zeros((2, 2), int), r"got an array of shape \(2, 2\)"),
        (np.float32(1.0), r"action must be an integer 0–10 \(Discrete\(11\)\), got dtype float32"),
        (np.array(3.0), r"got dtype float64"),
    ],
)
def test_an_action_outside_the_space_or_of_the_wrong_type_is_refused(env, action, message):
    t = env.unwrapped._position
    with pytest.raises(InvalidInputError, match=message):
        env.step(action)
    assert env.unwrapped._position == t  # nothing was executed


def test_integer_actions_of_any_integer_type_are_accepted(env):
    for a in (0, np.int32(10), np.array(10, dtype=np.int8), np.uint8(10)):
        env.step(a)


def test_stepping_before_reset_or_after_the_end_is_refused():
    e = HIMTeleopEnv(**SHORT)
    with pytest.raises(
        gym.error.ResetNeeded,
        match=r"step\(\) called on an ended episode \(or before the first reset\); call reset\(\)",
    ):
        e.step(10)
    e.reset(seed=0)
    done = False
    while not done:
        done = e.step(e.expert_action())[2]
    with pytest.raises(gym.error.ResetNeeded, match=r"ended episode .*call reset\(\) first"):
        e.step(10)
    e.reset(seed=1)
    e.step(10)  # a new episode steps again
    e.close()


@pytest.mark.parametrize(
    ("options", "error", "message"),
    [
        (
            {"motions": ["twirl"]},
            InvalidInputError,
            r"unknown motion 'twirl'; expected one of: pinch, dynamic_tripod, .*linear_step$",
        ),
        ({"motions": [12]}, InvalidInputError, r"unknown motion id 12; expected 0–9 \(0=pinch, "),
        (
            {"motions": "pinch"},
            InvalidInputError,
            r"options\['motions'\] must be a non-empty sequence of motion ids 0–9 or names \(pinch, ",
        ),
        ({"motions": []}, InvalidInputError, r"options\['motions'\] must be a non-empty sequence"),
        (
            {"hand": "octopus"},
            InvalidInputError,
            r"unknown hand 'octopus'; expected one of: .*human.*robot.*\.toml",
        ),
        ({"subject": -2}, InvalidInputError, r"options\['subject'\] must be an integer in 0–1000000, got -2"),
        (
            {"seed": 3},
            InvalidInputError,
            r"unknown reset option\(s\) 'seed'; expected any of: motions, subject, hand",
        ),
        ([("motions", [0])], InvalidInputError, r"options must be a dict, got list"),
    ],
)
def test_reset_options_naming_an_unknown_motion_hand_or_key_are_refused(options, error, message):
    e = HIMTeleopEnv(**SHORT)
    with pytest.raises(error, match=message):
        e.reset(seed=0, options=options)
    e.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_motions": 0}, r"n_motions must be an integer in 1–50, got 0"),
        (
            {"render_mode": "human"},
            r"unknown render_mode 'human'; expected None or one of: rgb_array, depth_array",
        ),
        (
            {"initial_rest_s": 1.0},
            r"initial_rest_s must be 3–600 s \(the online segmenter calibrates on the first 3 s",
        ),
        ({"switch_penalty": -1.0}, r"switch_penalty"),
        ({"success_bonus": float("nan")}, r"success_bonus"),
        ({"motions": ["twirl"]}, r"unknown motion 'twirl'; expected one of: pinch, "),
        ({"include_kinect": 1}, r"include_kinect must be True or False, got 1"),
        ({"subject_ids": []}, r"subject_ids must be a non-empty sequence of ids ≥ 0"),
        ({"rest_s": (0.1, 0.2)}, r"rest"),
        ({"difficulty": "brutal"}, r"brutal"),
        (
            {"control_hz": 30.0},
            r"control_hz 30.0 Hz does not divide the step of 50 ms into whole control ticks; "
            r"use a multiple of 20 Hz",
        ),
        ({"hand": "octopus"}, r"unknown hand 'octopus'; expected one of: "),
        ({"blend_s": -0.1}, r"blend_s must be a number of seconds in 0–10, got -0.1"),
    ],
)
def test_bad_constructor_arguments_are_refused_before_any_episode(kwargs, message):
    with pytest.raises(InvalidInputError, match=message):
        HIMTeleopEnv(**{**SHORT, **kwargs})
