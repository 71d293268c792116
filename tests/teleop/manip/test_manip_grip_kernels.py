"""The grip expert's compiled arithmetic gives the numpy computations' results bit for bit: the pads'
targets, their alignment, the press and its clipped controls; the IK's unchecked tick is its step."""

from __future__ import annotations

import numpy as np
import pytest

from teleop.manip import ManipulationTask
from teleop.manip import _grip_kernels as gk

ALL = [gk.kernels(), gk]  # compiled, and the plain Python functions


def _rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    return q


@pytest.mark.parametrize("fns", ALL, ids=["compiled", "plain"])
def test_pad_targets_are_the_numpy_blend(fns) -> None:
    rng = np.random.default_rng(0)
    for n in (1, 3, 5):
        xmat = _rotations(rng, 7).reshape(7, 9)
        palm, bodies = 2, rng.choice([0, 1, 3, 4, 5, 6], size=n, replace=False)
        offsets, plain = rng.normal(size=(n, 3)) * 0.01, rng.normal(size=(n, 3)) * 0.05
        demo, measured, follow = rng.normal(size=3) * 0.05, rng.normal(size=3) * 0.05, 0.3
        rho, dirs, near = rng.uniform(0.01, 0.02, n), rng.normal(size=(n, 3)), rng.uniform(0, 1, n)
        off = np.einsum("ji,njk,nk->ni", xmat[palm].reshape(3, 3), xmat[bodies].reshape(-1, 3, 3), offsets)
        for anchored in (False, True):
            c = demo + follow * (measured - demo) if anchored else demo
            p = plain - off
            want = p + near[:, None] * ((c + rho[:, None] * dirs) - p)
            out = np.empty((n, 3))
            fns.pad_targets_into(xmat, palm, bodies, offsets, plain, demo, measured, follow, anchored,
                                 rho, dirs, near, out)  # fmt: skip
            np.testing.assert_array_equal(out, want)


@pytest.mark.parametrize("fns", ALL, ids=["compiled", "plain"])
def test_alignment_is_the_numpy_step(fns) -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        n = 4
        on = np.flatnonzero(rng.random(n) < 0.6)
        idle = np.setdiff1d(np.arange(n), on)
        targets = rng.normal(size=(n, 3)) * 0.05
        pads = targets + rng.normal(size=(n, 3)) * 0.004
        u = rng.normal(size=(on.size, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        offset = rng.normal(size=(n, 3)) * 0.003
        want_off, want = offset.copy(), targets.copy()
        want_off[idle] *= 0.8
        if on.size:
            err = want[on] - pads[on]
            err -= np.sum(err * u, axis=1, keepdims=True) * u
            off = want_off[on] + 0.3 * err
            norm = np.linalg.norm(off, axis=1, keepdims=True)
            want_off[on] = off * np.minimum(1.0, 0.005 / np.maximum(norm, 1e-12))
        want += want_off
        assert fns.align_into(targets, pads, on, u, idle, offset, 0.3, 0.005, on.size > 0)
        np.testing.assert_array_equal(offset, want_off)
        np.testing.assert_array_equal(targets, want)
    targets[0, 1] = np.nan
    assert not fns.align_into(targets, pads, on, u, idle, offset, 0.3, 0.005, False)


@pytest.mark.parametrize("fns", ALL, ids=["compiled", "plain"])
def test_press_controls_are_the_numpy_sum_and_clip(fns) -> None:
    rng = np.random.default_rng(2)
    nv, n_act = 20, 18
    for m in (0, 1, 3):
        jacs = rng.normal(size=(5, 3, nv))
        forces = rng.normal(size=(m, 3))
        lengths, ids = rng.normal(size=n_act + 2), rng.permutation(n_act + 2)[:n_act]
        act_ok = np.flatnonzero(rng.random(n_act) < 0.8)
        dof_ok, gain_ok = rng.integers(0, nv, act_ok.size), rng.uniform(0.5, 3.0, act_ok.size)
        low, high = -np.full(n_act, 0.8), np.full(n_act, 0.8)
        tau = np.zeros(nv)
        for r in range(m):
            tau += jacs[r].copy().T @ forces[r]
        delta = np.zeros(n_act)
        delta[act_ok] = tau[dof_ok] / gain_ok
        want = np.clip(lengths[ids] + delta, low, high)
        out = np.empty(n_act)
        fns.press_ctrl_into(jacs, forces, lengths, ids, act_ok, dof_ok, gain_ok, low, high, np.empty(nv), out)
        np.testing.assert_array_equal(out, want)


def test_unchecked_ik_tick_is_the_checked_one() -> None:
    task = ManipulationTask("robot", "pinch")
    a, b = task.make_pad_ik(), task.make_pad_ik()
    for k in range(0, 60, 3):
        targets = task.pad_targets(a, k)
        np.testing.assert_array_equal(a.step_unchecked(targets), b.step(targets).q)
