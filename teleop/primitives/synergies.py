"""Pinch, dynamic tripod, squeeze, twiddle and rock: the object is held in one grip throughout."""

from __future__ import annotations

import numpy as np

from teleop.primitives.anchors import HandAnchors
from teleop.primitives.base import PathFn, axis_angle_quat, bump, keyframes, rotate
from teleop.primitives.grips import (
    WIDTH,
    X,
    Y,
    blend_to,
    compose,
    disc_grip,
    opposed,
    oscillation,
    perp,
    static_pose,
    unit,
)

__all__ = ["dynamic_tripod", "pinch", "rock", "squeeze", "twiddle"]

_T, _I, _M, _R, _L = range(5)


def pinch(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s, f = A.size, A.flexed[_I]
    u = A.towards_thumb(f)
    (grip_t, bead), grip_i = opposed(A, f, u, WIDTH["bead"]), f
    open_t, open_i = grip_t + amp * 0.03 * s * u, A.blend(_I, 0.5) - amp * 0.03 * s * u
    times = (0.0, 0.25, 0.45, 0.7, 1.0)

    def path(tau: np.ndarray) -> np.ndarray:
        t_ = keyframes(tau, times, [A.rest[_T], open_t, grip_t, grip_t, A.rest[_T]])
        i_ = keyframes(tau, times, [A.rest[_I], open_i, grip_i, grip_i, A.rest[_I]])
        return compose(A, bump(tau, 0, 0.45, 0.7, 1), {_T: t_, _I: i_})

    return 2.0, path, static_pose(bead)


def dynamic_tripod(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    gi, gm = A.blend(_I, 0.7), A.blend(_M, 0.7)
    m = 0.5 * (gi + gm)
    u = A.towards_thumb(m)
    thumb, pen = opposed(A, np.array([gi, gm]), u, WIDTH["pen"])
    grip = {_T: thumb, _I: gi, _M: gm}
    e1 = perp(X, u)
    e2 = np.cross(u, e1)

    def loops(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        env = bump(tau, 0.2, 0.3, 0.7, 0.8)
        phi = 2 * np.pi * 4 * (tau - 0.2) / 0.6
        return env * np.cos(phi), env * np.sin(phi)

    def disp(tau: np.ndarray) -> np.ndarray:
        c, sn = loops(tau)
        return amp * s * (0.03 * c[:, None] * e1 + 0.02 * sn[:, None] * e2)

    def path(tau: np.ndarray) -> np.ndarray:
        g, d = bump(tau, 0, 0.2, 0.8, 1), disp(tau)
        return compose(A, g, {i: blend_to(A, i, g, p) + d for i, p in grip.items()})

    def obj(tau: np.ndarray) -> np.ndarray:
        c, _ = loops(tau)
        return np.column_stack([pen + disp(tau), axis_angle_quat(e2, 0.3 * amp * c)])

    return 3.0, path, obj


def squeeze(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    grip = {i: A.blend(i, 0.7) for i in (_I, _M, _R, _L)}
    mg = np.mean(list(grip.values()), axis=0)
    u = A.towards_thumb(mg)
    # the four pads wrap around the bulb: it is as wide as the thumb's distance from their centroid
    grip[_T], centre = opposed(A, mg, u, WIDTH["bulb"])
    # the fingers press towards the bulb without closing sideways onto one another
    inward = {i: perp(centre - p, Y) for i, p in grip.items()}
    inward[_T] = unit(centre - grip[_T])

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.25, 0.75, 1)
        press = amp * 0.02 * s * (bump(tau, 0.25, 0.33, 0.4, 0.48) + bump(tau, 0.5, 0.58, 0.65, 0.73))
        tips = {i: blend_to(A, i, g, p) + press[:, None] * inward[i] for i, p in grip.items()}
        return compose(A, g, tips)

    return 2.5, path, static_pose(centre)


def twiddle(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s, f = A.size, A.blend(_I, 0.7)
    u = A.towards_thumb(f)
    r = 0.5 * WIDTH["nut"] * s
    thumb, nut = opposed(A, f, u, WIDTH["nut"])
    w = perp(X, u)
    n = np.cross(u, w)

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.2, 0.8, 1)
        sh = amp * 0.03 * s * oscillation(tau, 3)
        t_ = blend_to(A, _T, g, thumb) + sh[:, None] * w
        i_ = blend_to(A, _I, g, f) - sh[:, None] * w
        return compose(A, g, {_T: t_, _I: i_})

    def obj(tau: np.ndarray) -> np.ndarray:
        sh = amp * 0.03 * s * oscillation(tau, 3)
        return np.column_stack([np.tile(nut, (len(tau), 1)), axis_angle_quat(n, sh / r)])

    return 3.0, path, obj


def rock(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    pts, centre, _, k = disc_grip(A, WIDTH["lid"])

    def angle(tau: np.ndarray) -> np.ndarray:
        return amp * np.deg2rad(12.0) * oscillation(tau, 2)

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.2, 0.8, 1)
        moved = rotate(pts, centre, k, angle(tau)) - pts
        return compose(A, g, {i: blend_to(A, i, g, pts[j]) + moved[:, j] for j, i in enumerate((_T, _I, _M))})

    def obj(tau: np.ndarray) -> np.ndarray:
        return np.column_stack([np.tile(centre, (len(tau), 1)), axis_angle_quat(k, angle(tau))])

    return 3.0, path, obj
