"""The reference policies (random, expert, a fitted recogniser run online) and their evaluation."""

from __future__ import annotations

import numpy as np
import pytest

import teleop  # noqa: F401  (MUJOCO_GL)
from him.errors import InvalidInputError, NotFittedYetError
from him.recognition.recognizer import Recognizer
from teleop.cli_envs import train_small_recognizer
from teleop.envs.him_teleop_v0 import HIMTeleopEnv
from teleop.envs.policies import (
    ExpertPolicy,
    Policy,
    RandomPolicy,
    RecognizerPolicy,
    evaluate_policy,
)

MOTIONS = (0, 8)
SHORT = {"n_motions": 2, "motions": MOTIONS, "rest_s": (1.5, 1.5), "subject_ids": (0, 1)}


@pytest.fixture(scope="module")
def model() -> Recognizer:
    return train_small_recognizer(MOTIONS, repetitions=2, seed=0)


@pytest.fixture(scope="module")
def env():
    e = HIMTeleopEnv(**SHORT)
    yield e
    e.close()


def test_the_policies_follow_the_protocol(env, model):
    for p in (RandomPolicy(env.action_space), ExpertPolicy(env), RecognizerPolicy(model)):
        assert isinstance(p, Policy)


def test_the_random_policy_is_reproducible_under_its_seed(env):
    p = RandomPolicy(env.action_space)
    p.reset(3)
    a = [p(None, {}) for _ in range(20)]
    p.reset(3)
    assert [p(None, {}) for _ in range(20)] == a and len(set(a)) > 3


def test_the_recognizer_policy_decides_the_performed_motions_and_rests_after_them(env, model):
    policy = RecognizerPolicy(model)
    obs, info = env.reset(seed=0)
    policy.reset(0)
    actions, labels, done = [], [], False
    while not done:
        a = policy(obs, info)
        actions.append(a)
        labels.append(info["true_label"])
        obs, _, done, _, info = env.step(a)
    fed = policy.online.position
    assert fed == info["emg_stop_index"] - info["emg_new_samples"]  # every sample once, in order
    assert actions[: 3 * 20] == [10] * 60  # no decision while calibrating
    kinds = [d.kind for d in policy.decisions]
    assert "motion" in kinds and "offset" in kinds
    assert actions[-1] == 10
    moving = [a for a, y in zip(actions, labels, strict=True) if y != 10]
    assert np.mean([a != 10 for a in moving]) > 0.3  # it acts during the motions


def test_evaluation_reports_mean_return_and_success_per_policy(env, model):
    expert = evaluate_policy(env, ExpertPolicy(env), 1, seed=4)
    random = evaluate_policy(env, RandomPolicy(env.action_space), 1, seed=4)
    rec = evaluate_policy(env, RecognizerPolicy(model), 1, seed=4)
    assert expert.returns.shape == (1,) and expert.lengths[0] > 100
    assert expert.mean_return > rec.mean_return > random.mean_return
    for r in (expert, random, rec):
        assert 0.0 <= r.success <= 1.0


def test_bad_policies_and_models_are_refused(env, model):
    with pytest.raises(InvalidInputError, match="action_space must be a gymnasium Space, got str"):
        RandomPolicy("Discrete")  # type: ignore[arg-type]
    with pytest.raises(
        InvalidInputError, match=r"ExpertPolicy needs an environment with an expert_action\(\)"
    ):
        ExpertPolicy(object())  # type: ignore[arg-type]
    with pytest.raises(NotFittedYetError, match="not fitted"):
        RecognizerPolicy(Recognizer(mode="window"))
    with pytest.raises(InvalidInputError, match="needs a Recognizer fitted with mode='window'"):
        trial = Recognizer(modality="semg", classifier="adag", mode="trial")
        trial.fit(*_trials())
        RecognizerPolicy(trial)
    with pytest.raises(InvalidInputError, match="vote_n must be an integer ≥ 1, got 0"):
        RecognizerPolicy(model, vote_n=0)
    with pytest.raises(InvalidInputError, match=r"needs the info of him/HIMTeleop-v0 \(emg_new_samples"):
        RecognizerPolicy(model)(np.zeros((16, 800), np.float32), {})
    with pytest.raises(InvalidInputError, match=r"policy must have reset\(seed\) and __call__\(obs, info\)"):
        evaluate_policy(env, object(), 1)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="n_episodes must be an integer ≥ 1, got 0"):
        evaluate_policy(env, ExpertPolicy(env), 0)


def _trials():
    from him.recognition import trials_from_recording
    from teleop.generate.demonstrator import simulate_session
    from teleop.generate.protocol import get_preset

    p = get_preset("mini").replace(
        n_subjects=1, repetitions=2, motions=MOTIONS, key_frames=1, store_rgb=False
    )
    ts = trials_from_recording(simulate_session(p, 0, 0))
    return ts.trials, ts.labels
