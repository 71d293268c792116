"""The ten in-hand motions of :mod:`him.motions` as task-space primitives.

Each builder takes the hand's :class:`~teleop.primitives.anchors.HandAnchors` and an amplitude and
returns ``(nominal duration s, path, object path)``. Shared structure: the involved fingertips blend from
rest to a grasp on the object (fingertip points from forward kinematics, the object between the finger
pads and the thumb, sizes as fractions of the hand size ``S``), perform the in-hand part, and blend back
to rest; the other fingers follow a small sympathetic flexion (15 % of the way to the opposition
posture). The object is shown where it is (in the palm frame): at its grasp pose before and after.

========== ================================================================================== ======
motion      in-hand part (amplitude scales it)                                                 T (s)
========== ================================================================================== ======
pinch       T, I open wider than the bead (aperture 6 % S), close on it, hold, release          2.0
dyn. tripod T, I, M hold a pen and draw 4 elliptic loops (6 × 4 % S), pen tilting               3.0
squeeze     all five close around a bulb and press twice towards its centre (2 % S)             2.5
twiddle     T and I shear the nut in antiphase along the pad (3 % S, 3 cycles): it spins        3.0
rock        T, I, M rock a lid ±12° about its axis, 2 cycles                                     3.0
radial_roll T slides along the radial side of I (5 % S, 2 cycles), I counter-moves by 25 %      2.5
index_roll  T rolls a bead proximally along I (8 % S) and back, once                           3.0
full_roll   T carries a ball across the I, M, R, L pads in turn; each finger presses as it passes 4.0
rotary_step T, I, M turn a dial 20° twice; between turns the thumb, then the fingers, re-grip   4.0
linear_step fingers, then thumb, re-grip and push a pencil 3.5 % S towards the palm, twice       3.5
========== ================================================================================== ======
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from teleop.primitives.anchors import HandAnchors
from teleop.primitives.base import PathFn, axis_angle_quat, bump, keyframes, rotate

__all__ = ["BUILDERS"]

Builder = Callable[[HandAnchors, float], tuple[float, PathFn, PathFn | None]]
_T, _I, _M, _R, _L = range(5)
_X, _Z = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
_ID_QUAT = np.array([1.0, 0.0, 0.0, 0.0])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perp(v: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Unit component of ``v`` perpendicular to unit ``u``."""
    return _unit(v - (v @ u) * u)


def _compose(A: HandAnchors, g: np.ndarray, tips: dict[int, np.ndarray]) -> np.ndarray:
    """Offsets (n, 5, 3) from rest: the given fingers at ``tips[i]`` (n, 3), the others sympathetic.

    ``g`` (n,) is the grasp envelope (0 at rest, 1 grasping) that scales the sympathetic flexion.
    """
    out = 0.15 * g[:, None, None] * (A.flexed - A.rest)[None]
    for i, p in tips.items():
        out[:, i] = p - A.rest[i]
    return out


def _blend(A: HandAnchors, i: int, g: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rest → ``target`` ((3,) or (n, 3)) of finger ``i`` as ``g`` (n,) goes 0 → 1, (n, 3)."""
    return A.rest[i] + g[:, None] * (target - A.rest[i])


def _static(pos: np.ndarray) -> PathFn:
    return lambda tau: np.tile(np.concatenate([pos, _ID_QUAT]), (len(tau), 1))


def _osc(tau: np.ndarray, cycles: float, a: float = 0.2, d: float = 0.8, edge: float = 0.1) -> np.ndarray:
    """``sin`` of ``cycles`` periods over [a, d] under a smooth envelope with ``edge``-long ramps."""
    env = bump(tau, a, a + edge, d - edge, d)
    return env * np.sin(2 * np.pi * cycles * (tau - a) / (d - a))


def pinch(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s, f = A.size, A.flexed[_I]
    u = A.towards_thumb(f)
    r = 0.035 * s
    grip_t, grip_i = f + 2 * r * u, f
    open_t, open_i = grip_t + amp * 0.03 * s * u, A.blend(_I, 0.5) - amp * 0.03 * s * u
    times = (0.0, 0.25, 0.45, 0.7, 1.0)

    def path(tau: np.ndarray) -> np.ndarray:
        t_ = keyframes(tau, times, [A.rest[_T], open_t, grip_t, grip_t, A.rest[_T]])
        i_ = keyframes(tau, times, [A.rest[_I], open_i, grip_i, grip_i, A.rest[_I]])
        return _compose(A, bump(tau, 0, 0.45, 0.7, 1), {_T: t_, _I: i_})

    return 2.0, path, _static(f + r * u)


def dynamic_tripod(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    gi, gm = A.blend(_I, 0.7), A.blend(_M, 0.7)
    m = 0.5 * (gi + gm)
    u = A.towards_thumb(m)
    r = 0.02 * s
    grip = {_T: m + 2 * r * u, _I: gi, _M: gm}
    e1 = _perp(_X, u)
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
        return _compose(A, g, {i: _blend(A, i, g, p) + d for i, p in grip.items()})

    def obj(tau: np.ndarray) -> np.ndarray:
        c, _ = loops(tau)
        return np.column_stack([m + r * u + disp(tau), axis_angle_quat(e2, 0.3 * amp * c)])

    return 3.0, path, obj


def squeeze(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    grip = {i: A.blend(i, 0.7) for i in (_I, _M, _R, _L)}
    mg = np.mean(list(grip.values()), axis=0)
    u = A.towards_thumb(mg)
    rb = 0.1 * s
    centre = mg + rb * u
    grip[_T] = mg + 2 * rb * u
    inward = {i: _unit(centre - p) for i, p in grip.items()}

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.25, 0.75, 1)
        press = amp * 0.02 * s * (bump(tau, 0.25, 0.33, 0.4, 0.48) + bump(tau, 0.5, 0.58, 0.65, 0.73))
        tips = {i: _blend(A, i, g, p) + press[:, None] * inward[i] for i, p in grip.items()}
        return _compose(A, g, tips)

    return 2.5, path, _static(centre)


def twiddle(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s, f = A.size, A.blend(_I, 0.7)
    u = A.towards_thumb(f)
    r = 0.03 * s
    w = _perp(_X, u)
    n = np.cross(u, w)

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.2, 0.8, 1)
        sh = amp * 0.03 * s * _osc(tau, 3)
        t_ = _blend(A, _T, g, f + 2 * r * u) + sh[:, None] * w
        i_ = _blend(A, _I, g, f) - sh[:, None] * w
        return _compose(A, g, {_T: t_, _I: i_})

    def obj(tau: np.ndarray) -> np.ndarray:
        sh = amp * 0.03 * s * _osc(tau, 3)
        return np.column_stack([np.tile(f + r * u, (len(tau), 1)), axis_angle_quat(n, sh / r)])

    return 3.0, path, obj


def _lid_grip(A: HandAnchors, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Thumb opposite index + middle on a disc: (grip points (3, 3) T, I, M; centre; radial u; axis k)."""
    gi, gm = A.blend(_I, 0.7), A.blend(_M, 0.7)
    m = 0.5 * (gi + gm)
    u = A.towards_thumb(m)
    pts = np.array([m + 2 * radius * u, gi, gm])
    return pts, m + radius * u, u, _perp(_Z, u)


def rock(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    pts, centre, _, k = _lid_grip(A, 0.1 * A.size)

    def angle(tau: np.ndarray) -> np.ndarray:
        return amp * np.deg2rad(12.0) * _osc(tau, 2)

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.2, 0.8, 1)
        moved = rotate(pts, centre, k, angle(tau)) - pts
        return _compose(A, g, {i: _blend(A, i, g, pts[j]) + moved[:, j] for j, i in enumerate((_T, _I, _M))})

    def obj(tau: np.ndarray) -> np.ndarray:
        return np.column_stack([np.tile(centre, (len(tau), 1)), axis_angle_quat(k, angle(tau))])

    return 3.0, path, obj


def radial_roll(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    gi = A.blend(_I, 0.6)
    y, x = A.radial[_I], A.distal[_I]
    r = 0.01 * s
    axis = _unit(np.cross(y, x))

    def shifts(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sh = amp * 0.05 * s * _osc(tau, 2)
        return sh, -0.25 * sh

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.2, 0.8, 1)
        st, si = shifts(tau)
        t_ = _blend(A, _T, g, gi + 0.04 * s * y) + st[:, None] * x
        i_ = _blend(A, _I, g, gi) + si[:, None] * x
        return _compose(A, g, {_T: t_, _I: i_})

    def obj(tau: np.ndarray) -> np.ndarray:
        st, si = shifts(tau)
        pos = gi + 0.02 * s * y + 0.5 * (st + si)[:, None] * x
        return np.column_stack([pos, axis_angle_quat(axis, (st - si) / (2 * r))])

    return 2.5, path, obj


def index_roll(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    gi = A.blend(_I, 0.6)
    u = A.towards_thumb(gi)
    r = 0.035 * s
    w = _perp(_X, u)
    n = np.cross(u, w)
    times = (0.2, 0.5, 0.8)

    def shifts(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = keyframes(tau, times, [0.0, -amp * 0.08 * s, 0.0])
        return d, -0.15 * d

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.2, 0.8, 1)
        dt_, di = shifts(tau)
        t_ = _blend(A, _T, g, gi + 2 * r * u) + dt_[:, None] * w
        i_ = _blend(A, _I, g, gi) + di[:, None] * w
        return _compose(A, g, {_T: t_, _I: i_})

    def obj(tau: np.ndarray) -> np.ndarray:
        dt_, di = shifts(tau)
        pos = gi + r * u + 0.5 * (dt_ + di)[:, None] * w
        return np.column_stack([pos, axis_angle_quat(n, (dt_ - di) / (2 * r))])

    return 3.0, path, obj


def full_roll(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    rb = 0.06 * s
    fingers = (_I, _M, _R, _L)
    grip = {i: A.blend(i, 0.8) for i in fingers}
    u = {i: A.towards_thumb(p) for i, p in grip.items()}
    times = (0.0, 0.15, 0.35, 0.55, 0.75, 1.0)
    thumb_keys = [A.rest[_T], *(grip[i] + 2 * rb * u[i] for i in fingers), A.rest[_T]]
    ball_keys = [grip[_I] + rb * u[_I], *(grip[i] + rb * u[i] for i in fingers), grip[_L] + rb * u[_L]]

    def path(tau: np.ndarray) -> np.ndarray:
        g = bump(tau, 0, 0.15, 0.75, 1)
        tips = {_T: keyframes(tau, times, thumb_keys)}
        for k, i in enumerate(fingers, start=1):
            tk = times[k]
            press = amp * 0.025 * s * bump(tau, tk - 0.1, tk - 0.03, tk + 0.03, tk + 0.1)
            tips[i] = _blend(A, i, g, grip[i]) + press[:, None] * u[i]
        return _compose(A, g, tips)

    def obj(tau: np.ndarray) -> np.ndarray:
        pos = keyframes(tau, times, ball_keys)
        return np.column_stack([pos, axis_angle_quat(_X, -(pos[:, 1] - ball_keys[0][1]) / rb)])

    return 4.0, path, obj


def rotary_step(A: HandAnchors, amp: float) -> tuple[float, PathFn, PathFn | None]:
    s = A.size
    pts, centre, u, k = _lid_grip(A, 0.08 * A.size)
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
    out = np.array([u, -u, -u])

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
            tips[i] = _blend(A, i, g, pts[j]) + lifted - pts[j]
        return _compose(A, g, tips)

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
    r = 0.025 * s
    pencil = m + r * u
    v = _perp(A.palm - pencil, u)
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
    grip = {_T: m + 2 * r * u, _I: gi, _M: gm}

    def path(tau: np.ndarray) -> np.ndarray:
        g, p = bump(tau, 0, 0.15, 0.85, 1), keyframes(tau, times, keys)
        tips = {}
        for i, q in grip.items():
            sh, lf, sign = (p[:, 0], p[:, 1], 1.0) if i == _T else (p[:, 2], p[:, 3], -1.0)
            tips[i] = _blend(A, i, g, q + (d * sh)[:, None] * v + (sign * lift * lf)[:, None] * u)
        return _compose(A, g, tips)

    def obj(tau: np.ndarray) -> np.ndarray:
        p = keyframes(tau, times, keys)
        return np.column_stack([pencil + (d * p[:, 4])[:, None] * v, np.tile(_ID_QUAT, (len(tau), 1))])

    return 3.5, path, obj


BUILDERS: dict[str, Builder] = {
    b.__name__: b
    for b in (
        pinch,
        dynamic_tripod,
        squeeze,
        twiddle,
        rock,
        radial_roll,
        index_roll,
        full_roll,
        rotary_step,
        linear_step,
    )
}
"""Motion name → builder ``(anchors, amplitude) -> (nominal duration, path, object path)``."""
