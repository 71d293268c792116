"""The gymnasium environments: steps/s beside the physics they run, vectorised, and a stability run.

Usage: ``python benchmarks/bench_envs.py [--quick] [--only speed,stability] [--episodes N] [--hand robot]``

(a) ``speed``: for ``him/HandPrimitive-v0`` and ``him/HIMTeleop-v0`` (random actions, no rendering;
    HIMTeleop's ten tasks built before the clock starts, and again in each vector worker's first steps;
    one untimed step in ten first, so that compiled kernels and first tasks are not timed):
    env steps/s of one env, and of ``gymnasium.vector.SyncVectorEnv`` and ``AsyncVectorEnv`` with 2
    workers (total steps/s over both; for HandPrimitive also with one motion at the nominal size, as
    autoresets otherwise build a task for each new motion and size, 0.3–0.7 s each); beside it, in
    the same run, the cost of the bare ``mujoco.mj_step`` calls of one env step (the same number of
    physics steps on a copy of the env's state after the step, timed after every step) and the
    overhead ratio env step / bare physics (target ≤ 1.5×): of the total wall times, the median of the
    steps' ratios (which other processes on the machine disturb less), and of the total process CPU
    times (``time.process_time``, which the machine's other processes disturb less still). HIMTeleop
    is timed again with the oracle's actions (``expert_action()``, the subject's true label), which
    switch primitives only when the subject's motion changes, where random actions switch at nearly
    every step (a task reset each). A second pass, timed method by
    method, splits a step's time: for HIMTeleop into the simulated subject (IK and sEMG synthesis of
    the stream), the expert (IK and grip targets; its IK's share beside it), the task's step (physics
    and its checks) and the rest of the env; for HandPrimitive into the task's step and the rest; and
    the time of ``gym.make``'s wrappers around the env's own step.
(b) ``stability``: ``--episodes`` random-action episodes per env (default 1000; ``--quick`` 10):
    episodes with a non-finite observation or reward, a MuJoCo warning (any kind, counted on the
    task's data after every step), a :class:`~him.errors.SimulationError`, or the object more than
    0.5 m from the palm (escaping the scene). HIMTeleop episodes are one-motion sessions here.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without install
os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import mujoco
import numpy as np

import teleop  # noqa: F401  (sets MUJOCO_GL)
from him.errors import SimulationError
from teleop.envs import register_envs

SECTIONS = ("speed", "stability")
ENV_IDS = ("him/HandPrimitive-v0", "him/HIMTeleop-v0")
ESCAPE_M = 0.5


def _task(env: gym.Env):
    """The env's current ManipulationTask and the physics steps of one env step."""
    u = env.unwrapped
    ex = getattr(u, "executor", None)
    if ex is not None:
        task = ex.task(ex.scene)
        return task, ex.ticks * task.substeps
    task = getattr(u, "task", None)
    if task is None:
        return None, 0
    return task, int(getattr(u, "frame_skip", 1)) * task.substeps


class Timers:
    """Cumulative wall time of a few methods, patched on their classes, counted while :attr:`on`."""

    def __init__(self) -> None:
        self.total: dict[str, float] = defaultdict(float)
        self.on = False
        self._running: set[str] = set()
        self._undo: list[tuple[type, str, object]] = []

    def wrap(self, cls: type, name: str, label: str, within: str | None = None) -> None:
        """Time ``cls.name`` as ``label`` (only in calls made from the method timed as ``within``)."""
        original = getattr(cls, name, None)
        if original is None:  # a method of another version of the code
            return
        total, running = self.total, self._running

        def timed(*a, **kw):
            if not self.on or (within is not None and within not in running):
                return original(*a, **kw)
            running.add(label)
            t = time.perf_counter()
            try:
                return original(*a, **kw)
            finally:
                total[label] += time.perf_counter() - t
                running.discard(label)

        self._undo.append((cls, name, original))
        setattr(cls, name, timed)

    def restore(self) -> None:
        for cls, name, original in reversed(self._undo):
            setattr(cls, name, original)
        self._undo.clear()


def _kwargs(env_id: str, hand: str, short: bool) -> dict:
    kw: dict = {"hand": hand}
    if env_id == "him/HIMTeleop-v0" and short:
        kw.update(n_motions=1, rest_s=(1.5, 2.0))
    return kw


def _timed_steps(
    env: gym.Env, steps: int, timers: Timers | None = None, oracle: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per step: the env's step time and the bare physics of one env step on a copy of its state, s,
    as wall-clock times and as the process's CPU times.

    ``timers`` count during the steps only (not during the resets between episodes). ``oracle``: the
    actions of ``env.unwrapped.expert_action()``, else random ones.
    """
    scratch: dict[int, mujoco.MjData] = {}
    t_env, t_phys = np.zeros(steps), np.full(steps, np.nan)
    c_env, c_phys = np.zeros(steps), np.full(steps, np.nan)
    wall, cpu = time.perf_counter, time.process_time
    for i in range(steps):
        a = env.unwrapped.expert_action() if oracle else env.action_space.sample()
        if timers is not None:
            timers.on = True
        c, t = cpu(), wall()
        _, _, term, trunc, _ = env.step(a)
        t_env[i], c_env[i] = wall() - t, cpu() - c
        if timers is not None:
            timers.on = False
        task, k = _task(env)
        if task is not None:
            d = scratch.get(id(task.model)) or mujoco.MjData(task.model)
            scratch[id(task.model)] = d
            mujoco.mj_copyData(d, task.model, task.data)
            c, t = cpu(), wall()
            mujoco.mj_step(task.model, d, k)
            t_phys[i], c_phys[i] = wall() - t, cpu() - c
        if term or trunc:
            env.reset()
    return t_env, t_phys, c_env, c_phys


def _overhead(label: str, steps: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]) -> None:
    """Print a row: steps/s, the bare physics and the overhead ratios (wall, median, CPU)."""
    t_env, t_phys, c_env, c_phys = steps
    per = t_env.mean()
    print(f"  {label}: single {1 / per:7.0f} steps/s ({1000 * per:.2f} ms/step)", end="")
    ok = np.isfinite(t_phys)
    if not ok.any():
        print("; (no task exposed: physics not timed)")
        return
    phys = t_phys[ok].mean()
    median = float(np.median(t_env[ok] / t_phys[ok]))
    cpu = c_env[ok].sum() / c_phys[ok].sum()
    print(f"; bare mj_step of one step {1000 * phys:.2f} ms -> overhead {per / phys:.2f}x", end="")
    print(f" (median of the steps' {median:.2f}x; CPU time {cpu:.2f}x)")


def _make(env_id: str, hand: str, steps: int) -> gym.Env:
    """The env made by id, its tasks built and a tenth of ``steps`` stepped (untimed)."""
    env = gym.make(env_id, **_kwargs(env_id, hand, False))
    ex = getattr(env.unwrapped, "executor", None)
    if ex is not None:  # build every motion's task first: construction is not a step's cost
        for m in env.unwrapped.motions:
            ex.task(m)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(max(steps // 10, 10)):
        if any(env.step(env.action_space.sample())[2:4]):
            env.reset()
    return env


def speed(env_id: str, hand: str, steps: int) -> None:
    from teleop.generate.live import SimulatedSubject
    from teleop.manip import GripExpert, ManipulationTask
    from teleop.sim.ik import FingertipIK

    env = _make(env_id, hand, steps)
    _overhead(f"{env_id}, random", _timed_steps(env, steps))
    if env_id == "him/HIMTeleop-v0":
        _overhead(f"{env_id}, oracle", _timed_steps(env, steps, oracle=True))
    # the split, and gym.make's wrappers (the step's time outside the env's own step), in a second pass
    timers = Timers()
    timers.wrap(type(env.unwrapped), "step", "env")
    timers.wrap(SimulatedSubject, "read", "subject")
    timers.wrap(GripExpert, "act", "expert")
    timers.wrap(FingertipIK, "step", "expert's IK", within="expert")
    timers.wrap(FingertipIK, "step_unchecked", "expert's IK", within="expert")
    timers.wrap(ManipulationTask, "step", "task step")
    timers.wrap(ManipulationTask, "step_normalised", "task step")
    n = max(steps // 2, 10)
    wrapped = _timed_steps(env, n, timers)[0]
    timers.restore()
    env.close()
    total = {k: v / n for k, v in timers.total.items()}
    inner = total.pop("env")
    rest = inner - sum(v for k, v in total.items() if k != "expert's IK")
    parts = "".join(f"{k} {1000 * v:.3f}, " for k, v in total.items())
    print(f"    per step, ms: {parts}rest of the env {1000 * rest:.3f}", end="")
    print(f"; gym.make's wrappers {1e6 * (wrapped.mean() - inner):.1f} µs")
    runs = [("", {})]
    if env_id == "him/HandPrimitive-v0":  # without the tasks that autoresets build for new motions and sizes
        runs.append((", one motion and size", {"motion": "pinch", "hand_scale_range": (1.0, 1.0)}))
    for label, extra in runs:
        for name, cls in (("sync", gym.vector.SyncVectorEnv), ("async", gym.vector.AsyncVectorEnv)):
            kw = {**_kwargs(env_id, hand, False), **extra}
            venv = cls([lambda kw=kw: gym.make(env_id, **kw) for _ in range(2)])
            venv.reset(seed=0)
            venv.action_space.seed(0)
            n = max(steps // 2, 10)
            for _ in range(max(n // 10, 5)):  # first tasks and compiled kernels, untimed
                venv.step(venv.action_space.sample())
            t = time.perf_counter()
            for _ in range(n):
                venv.step(venv.action_space.sample())
            dt = time.perf_counter() - t
            venv.close()
            print(f"    {name} x2{label}: {2 * n / dt:7.0f} steps/s in total")


def _escaped(task) -> bool:
    pos = task.object_pose()[:3]
    return not np.all(np.isfinite(pos)) or float(np.linalg.norm(pos)) > ESCAPE_M


def stability(env_id: str, hand: str, episodes: int) -> None:
    env = gym.make(env_id, **_kwargs(env_id, hand, True))
    env.action_space.seed(1)
    bad: dict[str, int] = defaultdict(int)
    steps = 0
    t0 = time.perf_counter()
    for ep in range(episodes):
        obs, _ = env.reset(seed=1000 + ep)
        done, flags = False, set()
        while not done:
            try:
                obs, r, term, trunc, _ = env.step(env.action_space.sample())
            except SimulationError:
                flags.add("SimulationError")
                break
            steps += 1
            done = term or trunc
            x = obs["emg"] if isinstance(obs, dict) else obs
            if not (np.all(np.isfinite(x)) and np.isfinite(r)):
                flags.add("non-finite")
            task, _ = _task(env)
            if task is not None:
                if int(task.data.warning.number.sum()):
                    flags.add("MuJoCo warning")
                if _escaped(task):
                    flags.add("object escaped")
        for f in flags:
            bad[f] += 1
    env.close()
    wall = time.perf_counter() - t0
    what = ", ".join(f"{k}: {v}" for k, v in sorted(bad.items())) or "none"
    print(
        f"  {env_id}: {episodes} random episodes, {steps} steps in {wall:.1f} s; "
        f"episodes with problems: {what}"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n", 1)[0])
    p.add_argument("--quick", action="store_true", help="fewer steps and episodes")
    p.add_argument("--only", default=",".join(SECTIONS), help="sections, comma-separated (default all)")
    p.add_argument("--episodes", type=int, default=None, help="stability episodes per env (default 1000)")
    p.add_argument("--hand", default="robot", help="hand of both envs (default robot)")
    p.add_argument("--env", default="all", choices=("all", *ENV_IDS), help="environment (default all)")
    args = p.parse_args()
    only = [s.strip() for s in args.only.split(",") if s.strip()]
    unknown = [s for s in only if s not in SECTIONS]
    if unknown:
        p.error(f"unknown section(s) {', '.join(unknown)}; expected any of: {', '.join(SECTIONS)}")
    register_envs()
    ids = ENV_IDS if args.env == "all" else (args.env,)
    print(
        f"hand {args.hand}, MUJOCO_GL={os.environ['MUJOCO_GL']}, mujoco {mujoco.__version__}, "
        f"gymnasium {gym.__version__}"
    )
    if "speed" in only:
        print("(a) speed, random actions (and the oracle's for HIMTeleop), no rendering")
        for env_id in ids:
            speed(env_id, args.hand, 200 if args.quick else 2000)
    if "stability" in only:
        episodes = args.episodes or (10 if args.quick else 1000)
        print("(b) stability")
        for env_id in ids:
            stability(env_id, args.hand, episodes)


if __name__ == "__main__":
    main()
