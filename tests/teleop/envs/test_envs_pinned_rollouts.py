"""Both envs replay short seeded rollouts exactly as recorded: observations, rewards, ends and infos.

The recordings in ``data/pinned_rollouts.npz`` pin what a step computes (the physics, its checks, the
failure and success verdicts, the observation and reward) so that making the step faster cannot
change what it returns. Rewrite them only for an intended change of behaviour:
``python tests/teleop/envs/test_envs_pinned_rollouts.py --write``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import teleop  # noqa: F401  (MUJOCO_GL)
from teleop.envs.hand_primitive_v0 import HandPrimitiveEnv
from teleop.envs.him_teleop_v0 import HIMTeleopEnv

DATA = Path(__file__).parent / "data" / "pinned_rollouts.npz"
NOMINAL = {"hand_scale_range": (1.0, 1.0)}


def _jsonable(x: object) -> object:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def _primitive(env: HandPrimitiveEnv, seed: int, policy: str, max_steps: int, every: int = 1) -> dict:
    """A rollout of ``env`` from ``reset(seed)``: random (seeded) or expert actions, resets at the end."""
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out: dict[str, list] = {"obs": [obs], "reward": [], "end": [], "info": [info]}
    for i in range(max_steps):
        a = env.expert_action() if policy == "expert" else env.action_space.sample()
        obs, r, term, trunc, info = env.step(a)
        if i % every == 0 or term:
            out["obs"].append(obs)
        out["reward"].append(r)
        out["end"].append(int(term) + 2 * int(trunc))
        out["info"].append(info)
        if term:
            obs, info = env.reset()
            out["info"].append(info)
    return {
        "obs": np.array(out["obs"], dtype=np.float32),
        "reward": np.array(out["reward"]),
        "end": np.array(out["end"], dtype=np.int8),
        "info": np.array(json.dumps(_jsonable(out["info"]))),
    }


def _teleop(env: HIMTeleopEnv, seed: int, random_steps: tuple[int, ...]) -> dict:
    """One episode of ``env``: the oracle's actions, random (seeded) ones at ``random_steps``; the sEMG
    windows kept as checksums, the scene's hand and object after every step."""
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    emg, hand, rewards, infos = [], [], [], [info]
    done = False
    while not done:
        a = int(rng.integers(10)) if len(rewards) in random_steps else env.expert_action()
        obs, r, term, trunc, info = env.step(a)
        x = obs.astype(np.float64)
        emg.append([x.sum(), np.square(x).sum(), *x[:, -1]])
        task = env.executor.task(env.executor.scene)
        hand.append(np.concatenate([task.joint_pos(), task.object_pose()]))
        rewards.append(r)
        infos.append(info)
        done = term or trunc
    return {
        "emg": np.array(emg),
        "hand": np.array(hand),
        "reward": np.array(rewards),
        "info": np.array(json.dumps(_jsonable(infos))),
    }


def _record() -> dict[str, np.ndarray]:
    runs: dict[str, dict] = {}
    env = HandPrimitiveEnv("robot", "pinch", **NOMINAL)
    runs["pinch_random"] = _primitive(env, 5, "random", 250, every=2)
    runs["pinch_expert"] = _primitive(env, 6, "expert", 260, every=5)
    env = HandPrimitiveEnv("robot", "rotary_step", **NOMINAL)
    runs["dial_expert"] = _primitive(env, 7, "expert", 460, every=5)
    env = HandPrimitiveEnv("robot", "rock")
    runs["lid_random_scaled"] = _primitive(env, 9, "random", 40)
    short = {"n_motions": 1, "motions": ["pinch"], "rest_s": (1.0, 1.0)}
    runs["teleop"] = _teleop(HIMTeleopEnv("robot", **short), 3, (5, 9, 30))
    return {f"{run}/{k}": v for run, parts in runs.items() for k, v in parts.items()}


def _close(a: object, b: object, path: str = "") -> None:
    """Recursive comparison of two JSON values: numbers to 1e-9 (relative), all else exactly."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{path}: keys {sorted(a)} != {sorted(b)}"
        for k in a:
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and not isinstance(b, bool):
        assert isinstance(b, int | float) and np.isclose(a, b, rtol=1e-9, atol=1e-12), f"{path}: {a} != {b}"
    else:
        assert a == b and type(a) is type(b), f"{path}: {a!r} != {b!r}"


@pytest.fixture(scope="module")
def replay() -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    with np.load(DATA, allow_pickle=False) as f:
        pinned = {k: f[k] for k in f.files}
    return pinned, _record()


@pytest.mark.slow
def test_the_rollouts_match_the_recorded_ones(replay):
    pinned, now = replay
    assert set(now) == set(pinned)
    for key, want in pinned.items():
        got = now[key]
        if key.endswith("/info"):
            _close(json.loads(str(got)), json.loads(str(want)), key)
        elif key.endswith("/end"):
            np.testing.assert_array_equal(got, want, err_msg=key)
        else:
            assert got.shape == want.shape, f"{key}: shape {got.shape} != {want.shape}"
            np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-7, err_msg=key)


def test_the_recordings_cover_ends_failures_and_successes():
    with np.load(DATA, allow_pickle=False) as f:
        infos = {k: json.loads(str(f[k])) for k in f.files if k.endswith("/info")}
        ends = {k: f[k] for k in f.files if k.endswith("/end")}
    assert ends["pinch_random/end"].any() and ends["pinch_expert/end"].any() and ends["dial_expert/end"].any()
    final = [i for k, v in infos.items() if k != "teleop/info" for i in v if i["progress"] or i["failure"]]
    assert any(i["is_success"] for i in final) and any(i["failure"] for i in final)
    reports = [i["completed"] for i in infos["teleop/info"] if i["completed"]]
    assert any(r["aborted"] for r in reports) and any(r["success"] for r in reports)


if __name__ == "__main__":
    if "--write" not in sys.argv:
        sys.exit("usage: python tests/teleop/envs/test_envs_pinned_rollouts.py --write")
    DATA.parent.mkdir(exist_ok=True)
    np.savez_compressed(DATA, **_record())
    print(f"wrote {DATA} ({DATA.stat().st_size / 1e3:.0f} kB)")
