"""Rotary and linear stepping: the thumb and the fingers re-grip the object in turn."""

from __future__ import annotations

import numpy as np

from teleop.primitives.anchors import HandAnchors
from teleop.primitives.base import PathFn, axis_angle_quat, bump, keyframes, rotate
from teleop.primitives.grips import ID_QUAT, WIDTH, Y, blend_to, compose, disc_grip, opposed, perp

__all__ = ["linear_step", "rotary_step"]

_T, _I, _M, _R, _L = range(5)


def rotary_step(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    pts, centre, u, k = disc_grip(A, WIDTH["dial"])
    theta, lift = amp * np.deg2rad(20.0), 0.03 * s
    # (thumb angle, thumb lift, fingers angle, fingers lift, dial angle), angles in steps of theta
    keys = [[0, 0, 0, 0, 0]]
    for step in range(2):
        keys += [
            [1, 0, 1, 0, step + 1],
            [1, 1, 1, 0, step + 1],
            [0, 1, 1, 0, step + 1],
            [0, 0, 1, 0, step + 1],
            [0, 0, 1, 1, step + 1],
            [0, 0, 0, 1, step + 1],
            [0, 0, 0, 0, step + 1],
        ]
    times = np.linspace(0.12, 0.88, len(keys))
    # the thumb lifts off away from the dial, the fingers off its rim without closing onto their neighbours
    out = np.array([u, -perp(u, Y), -perp(u, Y)])

    def params(tau: np.ndarray) -> np.ndarray:
        return keyframes(tau, times, keys)

    def path(tau: np.ndarray) -> np.ndarray:
        g, p = bump(tau, 0, 0.12, 0.88, 1), params(tau)
        tips = {}
        for j, i in enumerate((_T, _I, _M)):
            ang, lf = (p[:, 0], p[:, 1]) if j == 0 else (p[:, 2], p[:, 3])
            moved = rotate(pts[j : j + 1], centre, k, theta * ang)[:, 0]
            lifted = (
                moved + (lift * lf)[:, None] * (rotate(out[j : j + 1], np.zeros(3), k, theta * ang)[:, 0])
            )
            tips[i] = blend_to(A, i, g, pts[j]) + lifted - pts[j]
        return compose(A, g, tips)

    def obj(tau: np.ndarray) -> np.ndarray:
        return np.column_stack(
            [np.tile(centre, (len(tau), 1)), axis_angle_quat(k, theta * params(tau)[:, 4])]
        )

    return 4.0, path, obj


def linear_step(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    gi, gm = A.blend(_I, 0.5), A.blend(_M, 0.5)
    m = 0.5 * (gi + gm)
    u = A.towards_thumb(m)
    thumb, pencil = opposed(A, np.array([gi, gm]), u, WIDTH["pencil"])
    v = perp(A.palm - pencil, u)
    # the fingers lift off the pencil without moving sideways into their ulnar neighbours
    off = {_T: u, _I: -perp(u, Y), _M: -perp(u, Y)}
    d, lift = amp * 0.035 * s, 0.025 * s
    # (thumb shift, thumb lift, fingers shift, fingers lift, pencil shift), shifts in steps of d
    keys = [
        [0, 0, 0, 0, 0],
        [0, 0, 0, 1, 0],
        [1, 0, 1, 1, 1],
        [1, 0, 1, 0, 1],
        [1, 1, 1, 0, 1],
        [2, 1, 2, 0, 2],
        [2, 0, 2, 0, 2],
    ]
    times = np.linspace(0.15, 0.85, len(keys))
    grip = {_T: thumb, _I: gi, _M: gm}

    def path(tau: np.ndarray) -> np.ndarray:
        g, p = bump(tau, 0, 0.15, 0.85, 1), keyframes(tau, times, keys)
        tips = {}
        for i, q in grip.items():
            sh, lf = (p[:, 0], p[:, 1]) if i == _T else (p[:, 2], p[:, 3])
            tips[i] = blend_to(A, i, g, q + (d * sh)[:, None] * v + (lift * lf)[:, None] * off[i])
        return compose(A, g, tips)

    def obj(tau: np.ndarray) -> np.ndarray:
        p = keyframes(tau, times, keys)
        return np.column_stack([pencil + (d * p[:, 4])[:, None] * v, np.tile(ID_QUAT, (len(tau), 1))])

    return 3.5, path, obj
