"""PrimitiveScheduler: labels and stream events → smooth, bounded, finite fingertip targets.

Bad input: ``test_primitive_scheduler_bad_input.py``; the fixtures: ``conftest.py``.
"""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np
import pytest

from teleop.primitives import make_primitives
from teleop.primitives.scheduler import (
    MAX_ACCEL,
    MAX_SPEED,
    PrimitiveScheduler,
    SchedulerOutput,
    peak_rates,
)
from teleop.sim.hand import HAND_LENGTH_RANGE, HandModel

DT = 0.01
STATES = {"rest", "blend", "run", "return", "hold"}


def run(sched: PrimitiveScheduler, t_end: float, events=(), *, data_until: float = np.inf, dt: float = DT):
    """Tick from 0 to ``t_end``; ``events`` are (t, "command" | "offset" | "data", label) at tick times."""
    pending = sorted(events, key=lambda e: e[0])
    outs: list[SchedulerOutput] = []
    ts = np.round(np.arange(0.0, t_end + dt / 2, dt), 9)
    for t in ts:
        if t <= data_until:
            sched.data(t)
        while pending and pending[0][0] <= t + 1e-12:
            _, kind, label = pending.pop(0)
            if kind == "command":
                sched.command(label, t)
            else:
                getattr(sched, kind)(t)
        outs.append(sched.targets(t))
    return ts, outs


def stack(outs):
    return np.array([o.targets for o in outs])


def check_bounds(x: np.ndarray, vmax: float, amax: float, dt: float = DT) -> None:
    step = np.linalg.norm(np.diff(x, axis=0), axis=-1)
    second = np.linalg.norm(np.diff(x, 2, axis=0), axis=-1)
    assert step.max() <= vmax * dt * (1 + 1e-9), f"speed {step.max() / dt:.4g} m/s > {vmax}"
    assert second.max() <= amax * dt**2 * (1 + 1e-9), f"acceleration {second.max() / dt**2:.4g} > {amax}"


# -- the primitives and the default bounds ---------------------------------------------------------
def test_the_ten_primitives_stay_inside_the_default_bounds(prims):
    rates = np.array([peak_rates(p) for p in prims.values()])
    assert rates[:, 0].max() < MAX_SPEED / 2 and rates[:, 1].max() < MAX_ACCEL / 5  # nominal: wide margin
    big = HandModel(HAND_LENGTH_RANGE[1], scene=False)
    fastest = np.array([peak_rates(p) for p in make_primitives(big, amplitude=1.5, speed=2.0)])
    assert fastest[:, 0].max() < MAX_SPEED and fastest[:, 1].max() < MAX_ACCEL


def test_a_primitive_beyond_the_bounds_is_reported(prims, rest, caplog):
    with caplog.at_level(logging.WARNING, logger="teleop.primitives.scheduler"):
        PrimitiveScheduler(prims, rest, max_speed=0.1)
    assert "beyond the bounds" in caplog.text and "pinch" in caplog.text


# -- commands --------------------------------------------------------------------------------------
def test_a_command_runs_the_primitive_then_rests(prims, rest):
    p = prims[0]
    s = PrimitiveScheduler(prims, rest)
    t0 = 0.5
    ts, outs = run(s, t0 + p.duration + 1.0, [(t0, "command", 0)])
    x = stack(outs)
    states = [o.state for o in outs]
    assert set(states[: int(t0 / DT)]) == {"rest"} and np.all(x[: int(t0 / DT)] == rest)
    after_blend = (ts >= t0 + s.blend_s) & (ts < t0 + p.duration)
    assert {states[i] for i in np.flatnonzero(after_blend)} == {"run"}
    expected = p.targets(ts[after_blend] - t0)
    assert np.abs(x[after_blend] - expected).max() < 1e-9
    assert np.abs(x[after_blend] - rest).max() > 0.01  # it did move
    running = [o for o in outs if o.state == "run"]
    assert all(o.motion == 0 and np.array_equal(o.active, p.finger_mask) for o in running)
    phases = [o.phase for o in outs if o.motion == 0]
    assert phases[0] == 0.0 and np.all(np.diff(phases) > 0) and phases[-1] > 0.99
    end = ts > t0 + p.duration
    assert {states[i] for i in np.flatnonzero(end)} == {"rest"}
    assert np.abs(x[end] - rest).max() < 1e-9 and np.isnan(outs[-1].phase) and outs[-1].motion == -1
    check_bounds(x, MAX_SPEED, MAX_ACCEL)


def test_the_held_label_is_ignored_while_running_and_after_one_execution(prims, rest):
    p = prims[3]
    once = run(PrimitiveScheduler(prims, rest), 1.0 + p.duration, [(0.1, "command", 3)])[1]
    repeated = [(t, "command", 3) for t in np.arange(0.1, 1.0 + p.duration, 0.3)]
    again = run(PrimitiveScheduler(prims, rest), 1.0 + p.duration, repeated)[1]
    np.testing.assert_array_equal(stack(once), stack(again))
    assert again[-1].state == "rest"


def test_repeat_restarts_a_held_label_without_a_jump(prims, rest):
    p = prims[0]
    s = PrimitiveScheduler(prims, rest, repeat=True)
    ts, outs = run(s, 0.1 + 2.5 * p.duration, [(0.1, "command", 0)])
    later = ts > 0.1 + p.duration + DT
    assert {o.state for o, keep in zip(outs, later, strict=True) if keep} == {"run"}
    phases = np.array([o.phase for o in outs])
    assert (np.diff(phases[ts > 0.2]) < -0.9).sum() == 2  # two restarts
    check_bounds(stack(outs), MAX_SPEED, MAX_ACCEL)


def test_a_new_label_mid_primitive_blends_without_a_jump(prims, rest):
    # With bounds far above anything, the cross-fade itself must be smooth: position and velocity
    # continuous, so the step and the second difference stay those of the primitives.
    free = PrimitiveScheduler(prims, rest, max_speed=1e3, max_accel=1e6)
    ts, outs = run(free, 5.0, [(0.2, "command", 0), (1.0, "command", 8)])
    x = stack(outs)
    check_bounds(x, 0.9, 40.0)
    switch = np.flatnonzero(ts == 1.0)[0]
    assert outs[switch].state == "blend" and outs[switch].motion == 8
    assert outs[switch].phase == 0.0 and outs[switch - 1].motion == 0
    mask = prims[0].finger_mask | prims[8].finger_mask
    assert np.array_equal(outs[switch + 1].active, mask)
    # after the cross-fade the targets are the new primitive's
    late = (ts >= 1.0 + free.blend_s) & (ts <= 1.0 + prims[8].duration)
    assert np.abs(x[late] - prims[8].targets(ts[late] - 1.0)).max() < 1e-9


@pytest.mark.parametrize(("vmax", "amax"), [(MAX_SPEED, MAX_ACCEL), (0.15, 2.0)])
def test_switching_respects_the_speed_and_acceleration_bounds(prims, rest, vmax, amax):
    s = PrimitiveScheduler(prims, rest, max_speed=vmax, max_accel=amax)
    events = [(0.2, "command", 7), (1.3, "command", 2), (1.4, "command", 5), (2.0, "offset", None)]
    _, outs = run(s, 4.0, events)
    x = stack(outs)
    check_bounds(x, vmax, amax)
    assert np.abs(x[-1] - rest).max() < 1e-9 and outs[-1].state == "rest"


def test_rapid_commands_nest_blends_and_stay_bounded(prims, rest):
    events = [(0.1 + k * DT, "command", k % 10) for k in range(40)]
    _, outs = run(PrimitiveScheduler(prims, rest), 6.0, events)
    x = stack(outs)
    assert np.all(np.isfinite(x))
    check_bounds(x, MAX_SPEED, MAX_ACCEL)
    assert outs[-1].state == "rest"


# -- offset ----------------------------------------------------------------------------------------
def test_offset_returns_to_rest_from_mid_motion(prims, rest):
    s = PrimitiveScheduler(prims, rest)
    ts, outs = run(s, 2.5, [(0.1, "command", 1), (1.2, "offset", None)])
    x = stack(outs)
    i = np.flatnonzero(ts == 1.2)[0]
    assert np.abs(x[i] - rest).max() > 0.005  # it was away from rest
    assert {o.state for o in outs[i : i + int(s.blend_s / DT)]} == {"return"}
    assert all(o.motion == -1 and np.isnan(o.phase) for o in outs[i:])
    assert outs[-1].state == "rest" and np.abs(x[-1] - rest).max() < 1e-9
    check_bounds(x, MAX_SPEED, MAX_ACCEL)
    # a rest command is the same as an offset
    rest_cmd = run(PrimitiveScheduler(prims, rest), 2.5, [(0.1, "command", 1), (1.2, "command", -1)])[1]
    np.testing.assert_array_equal(stack(rest_cmd), x)


def test_an_offset_clears_the_held_label(prims, rest):
    s = PrimitiveScheduler(prims, rest)
    _, outs = run(s, 3.0, [(0.1, "command", 4), (0.8, "offset", None), (1.5, "command", 4)])
    assert outs[-1].state in {"blend", "run"} and outs[-1].motion == 4


# -- stalls ----------------------------------------------------------------------------------------
def test_a_stall_holds_then_returns_and_ignores_commands(prims, rest):
    s = PrimitiveScheduler(prims, rest, stall_s=0.2, stall_hold_s=0.5)
    ts, outs = run(s, 3.0, [(0.1, "command", 7), (1.5, "command", 2)], data_until=1.0)
    x = stack(outs)
    states = np.array([o.state for o in outs])
    stall = 1.0 + 0.2
    assert set(states[(ts > 0.4) & (ts <= stall)]) <= {"run"}
    hold = (ts > stall) & (ts < stall + 0.5)
    assert set(states[hold]) == {"hold"} and s.stalled
    assert all(o.motion == -1 for o, h in zip(outs, hold, strict=True) if h)  # the command at 1.5 s
    settled = hold & (ts > stall + 0.15)  # the limiter has braked to the held pose
    assert np.abs(x[settled] - x[settled][0]).max() < 1e-12
    assert np.abs(x[settled][0] - rest).max() > 0.005
    ret = (ts >= stall + 0.5 + DT) & (ts < stall + 0.5 + s.blend_s)
    assert set(states[ret]) == {"return"}
    assert states[-1] == "rest" and np.abs(x[-1] - rest).max() < 1e-9
    check_bounds(x, MAX_SPEED, MAX_ACCEL)


def test_resumed_data_accepts_commands_again(prims, rest):
    s = PrimitiveScheduler(prims, rest)
    run(s, 1.0, [(0.1, "command", 0)], data_until=0.3)
    assert s.stalled and s.held_label == -1
    s.command(2, 1.0)
    assert s.targets(1.0).motion == -1  # still stalled: ignored
    s.data(1.01)
    assert not s.stalled
    s.command(0, 1.01)  # the label held before the stall starts again
    out = s.targets(1.02)
    assert out.state == "blend" and out.motion == 0


def test_data_resuming_during_the_hold_returns_to_rest(prims, rest):
    s = PrimitiveScheduler(prims, rest)
    ts, outs = run(s, 3.0, [(0.1, "command", 7), (1.4, "data", None)], data_until=1.0)
    states = [o.state for o, t in zip(outs, ts, strict=True) if t >= 1.4]
    assert states[0] == "return" and states[-1] == "rest"


def test_a_gap_between_data_events_without_ticks_counts_as_a_stall(prims, rest):
    s = PrimitiveScheduler(prims, rest)
    s.data(0.0)
    s.command(1, 0.0)
    assert s.targets(0.1).state == "blend"
    s.data(0.45)  # 0.45 s since the last data, no tick in between: held, then resumed
    assert not s.stalled and s.targets(0.45).state == "return"


def test_stall_watchdog_can_be_disabled(prims, rest):
    s = PrimitiveScheduler(prims, rest, stall_s=None)
    s.command(0, 0.0)
    assert s.targets(1.0).state == "run" and not s.stalled


# -- quiet stream, finiteness, random sequences ----------------------------------------------------
def test_a_quiet_stream_never_moves_the_targets(prims, rest):
    s = PrimitiveScheduler(prims, rest)
    _, outs = run(s, 3.0, [(1.0, "offset", None)], data_until=1.5)  # an offset and a stall, no command
    assert all(np.array_equal(o.targets, rest) and o.state == "rest" for o in outs)
    assert s.stalled
    assert all(o.active.all() and o.motion == -1 for o in outs)


def test_a_non_finite_primitive_output_keeps_the_previous_targets(prims, rest, caplog):
    good = prims[0]

    def path(tau):
        out = good.path(tau)
        out[(tau > 0.4) & (tau < 0.6)] = np.nan
        return out

    bad = replace(good, path=path)
    s = PrimitiveScheduler({0: bad, 1: prims[1]}, rest)
    with caplog.at_level(logging.WARNING, logger="teleop.primitives.scheduler"):
        _, outs = run(s, 3.0, [(0.1, "command", 0)])
    x = stack(outs)
    assert np.all(np.isfinite(x)) and s.rejected > 0
    assert caplog.text.count("non-finite fingertip targets") == 1
    check_bounds(x, MAX_SPEED, MAX_ACCEL)


@pytest.mark.parametrize("seed", [0, 1])
def test_random_event_sequences_stay_finite_and_bounded(prims, rest, seed):
    rng = np.random.default_rng(seed)
    vmax, amax = (MAX_SPEED, MAX_ACCEL) if seed == 0 else (0.2, 4.0)
    s = PrimitiveScheduler(prims, rest, max_speed=vmax, max_accel=amax, repeat=bool(seed))
    n_ticks, x, states = 1500, [], set()
    event_ticks = set(rng.choice(n_ticks, size=250, replace=False).tolist())
    alive = True
    for k in range(n_ticks):
        t = k * DT
        if k in event_ticks:
            r = rng.random()
            if r < 0.55:
                s.command(int(rng.integers(-1, 10)), t)
            elif r < 0.75:
                s.offset(t)
            else:
                alive = not alive  # start or end a data gap
        if alive:
            s.data(t)
        out = s.targets(t)
        x.append(out.targets)
        states.add(out.state)
        assert out.targets.shape == (5, 3) and out.active.shape == (5,)
        assert (out.motion == -1) == np.isnan(out.phase)
    xs = np.array(x)
    assert np.all(np.isfinite(xs))
    check_bounds(xs, vmax, amax)
    assert states <= STATES and {"blend", "run", "return"} <= states


def test_irregular_ticks_respect_the_bounds(prims, rest):
    rng = np.random.default_rng(3)
    s = PrimitiveScheduler(prims, rest, stall_s=None)
    ts = np.cumsum(rng.uniform(0.0, 0.03, 400))
    s.command(2, 0.0)
    xs = []
    for i, t in enumerate(ts):
        if i == 100:
            s.command(9, t)
        xs.append(s.targets(t).targets)
    x, dts = np.array(xs), np.diff(ts)
    v = np.diff(x, axis=0) / np.where(dts > 0, dts, 1.0)[:, None, None]
    assert np.all(np.linalg.norm(v, axis=-1) <= MAX_SPEED * (1 + 1e-9))
    dv = np.linalg.norm(np.diff(v, axis=0), axis=-1)
    assert np.all(dv <= MAX_ACCEL * dts[1:, None] * (1 + 1e-9) + 1e-12)
