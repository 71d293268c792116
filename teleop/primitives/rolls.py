"""Radial, index and full roll: the object rolls along the fingers under the thumb."""

from __future__ import annotations

import numpy as np

from teleop.primitives.anchors import HandAnchors
from teleop.primitives.base import PathFn, axis_angle_quat, bump, keyframes, ramp
from teleop.primitives.grips import PAD, WIDTH, X, blend_to, compose, opposed, oscillation, perp, unit

__all__ = ["full_roll", "index_roll", "radial_roll"]

_T, _I, _M, _R, _L = range(5)


def radial_roll(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    gi = A.blend(_I, 0.6)
    y, x = A.radial[_I], A.distal[_I]
    r = 0.01 * s
    axis = unit(np.cross(y, x))
    # the thread lies on the radial side of the index pad; the thumb's distal phalanx, turned sideways
    # against it, needs more room than its pad depth
    side = (WIDTH["thread"] + 2 * PAD + 0.025) * s

    def shifts(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sh = amp * 0.05 * s * oscillation(tau, 2)
        return sh, -0.25 * sh

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.2, 0.8, 1)
        st, si = shifts(tau)
        t_ = blend_to(A, _T, g, gi + side * y) + st[:, None] * x
        i_ = blend_to(A, _I, g, gi) + si[:, None] * x
        return compose(A, g, {_T: t_, _I: i_})

    def obj(tau: np.ndarray) -> np.ndarray:
        st, si = shifts(tau)
        pos = gi + (PAD + 0.5 * WIDTH["thread"]) * s * y + 0.5 * (st + si)[:, None] * x
        return np.column_stack([pos, axis_angle_quat(axis, (st - si) / (2 * r))])

    return 2.5, path, obj


def index_roll(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    gi = A.blend(_I, 0.6)
    u = A.towards_thumb(gi)
    r = 0.5 * WIDTH["bead"] * s
    thumb, bead = opposed(A, gi, u, WIDTH["bead"])
    w = perp(X, u)
    n = np.cross(u, w)
    times = (0.2, 0.5, 0.8)

    def shifts(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = keyframes(tau, times, [0.0, -amp * 0.08 * s, 0.0])
        return d, -0.15 * d

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.2, 0.8, 1)
        dt_, di = shifts(tau)
        t_ = blend_to(A, _T, g, thumb) + dt_[:, None] * w
        i_ = blend_to(A, _I, g, gi) + di[:, None] * w
        return compose(A, g, {_T: t_, _I: i_})

    def obj(tau: np.ndarray) -> np.ndarray:
        dt_, di = shifts(tau)
        pos = bead + 0.5 * (dt_ + di)[:, None] * w
        return np.column_stack([pos, axis_angle_quat(n, (dt_ - di) / (2 * r))])

    return 3.0, path, obj


def full_roll(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    rb = 0.5 * WIDTH["ball"] * s
    fingers = (_I, _M, _R, _L)
    grip = {i: A.blend(i, 0.8) for i in fingers}
    free = {i: A.blend(i, 0.2) for i in fingers}
    u = {i: A.towards_thumb(p) for i, p in grip.items()}
    times = (0.0, 0.15, 0.35, 0.55, 0.75, 1.0)
    held = [opposed(A, grip[i], u[i], WIDTH["ball"]) for i in fingers]
    thumb_keys = [A.rest[_T], *(t for t, _ in held), A.rest[_T]]
    ball_keys = [held[0][1], *(b for _, b in held), held[-1][1]]

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.15, 0.75, 1)
        tips = {_T: keyframes(tau, times, thumb_keys)}
        for k, i in enumerate(fingers, start=1):
            tk = times[k]
            press = amp * 0.025 * s * bump(tau, tk - 0.1, tk - 0.03, tk + 0.03, tk + 0.1)
            # once the ball has passed, the finger opens so that the thumb passes beside it
            opened = ramp(tau, tk + 0.05, tk + 0.17)[:, None] if i != _L else 0.0
            target = grip[i] + opened * (free[i] - grip[i])
            tips[i] = blend_to(A, i, g, target) + press[:, None] * u[i]
        return compose(A, g, tips)

    def obj(tau: np.ndarray) -> np.ndarray:
        pos = keyframes(tau, times, ball_keys)
        return np.column_stack([pos, axis_angle_quat(X, -(pos[:, 1] - ball_keys[0][1]) / rb)])

    return 4.0, path, obj
