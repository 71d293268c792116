"""The compiled path of :mod:`teleop.sim._ik_fast`: the same QP and active-set method as loops.

These are the kernels that :func:`compiled` compiles with numba; as plain Python
they give the same numbers, slowly. The matrices have some twenty rows, so hand-written loops (a
Cholesky factorisation per face, no BLAS or LAPACK call and its threads) are the fast form. The maths
and the statuses are those of :mod:`teleop.sim._ik_fast` (its module docstring).
"""

from __future__ import annotations

import functools
import math
from types import SimpleNamespace

import numpy as np

from him.depth._numba import compile_kernels

__all__ = ["box_qp", "chol_solve", "compiled", "ik_step", "ik_step_into", "objective", "tip_errors"]

_INFEASIBLE = -1
_FAILED = 0
_NONFINITE = -2


def objective(
    qpos: np.ndarray,
    site_xpos: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    xanchor: np.ndarray,
    xaxis: np.ndarray,
    site_ids: np.ndarray,
    active: np.ndarray,
    targets: np.ndarray,
    root: int,
    dof_jnt: np.ndarray,
    hinge: np.ndarray,
    sign: np.ndarray,
    rest: np.ndarray,
    costs: np.ndarray,
    h: np.ndarray,
    c: np.ndarray,
) -> None:
    """Write the QP's (nv, nv) ``h`` and (nv,) ``c`` (:func:`teleop.sim._ik_fast.qp_objective`; ``costs``
    as in :func:`teleop.sim._ik_fast.ik_step`)."""
    nv = qpos.shape[0]
    h[:, :] = 0.0
    jte = np.zeros(nv)
    jac = np.empty((3, nv))
    e = np.empty(3)
    err2 = 0.0
    for t in range(site_ids.shape[0]):
        if not active[t]:
            continue
        s_id = site_ids[t]
        for i in range(3):
            acc = site_xpos[s_id, i] - xpos[root, i]
            for j in range(3):
                acc -= xmat[root, 3 * i + j] * targets[t, j]
            e[i] = acc
            err2 += acc * acc
        for k in range(nv):
            s = sign[t, k]
            jn = dof_jnt[k]
            ax, ay, az = xaxis[jn, 0], xaxis[jn, 1], xaxis[jn, 2]
            if s == 0.0:
                jac[0, k] = jac[1, k] = jac[2, k] = 0.0
            elif hinge[k]:
                dx = site_xpos[s_id, 0] - xanchor[jn, 0]
                dy = site_xpos[s_id, 1] - xanchor[jn, 1]
                dz = site_xpos[s_id, 2] - xanchor[jn, 2]
                jac[0, k] = s * (ay * dz - az * dy)
                jac[1, k] = s * (az * dx - ax * dz)
                jac[2, k] = s * (ax * dy - ay * dx)
            else:
                jac[0, k], jac[1, k], jac[2, k] = s * ax, s * ay, s * az
        for a in range(nv):
            ja0, ja1, ja2 = jac[0, a], jac[1, a], jac[2, a]
            if ja0 == 0.0 and ja1 == 0.0 and ja2 == 0.0:
                continue
            jte[a] += ja0 * e[0] + ja1 * e[1] + ja2 * e[2]
            for b in range(a + 1):
                h[a, b] += ja0 * jac[0, b] + ja1 * jac[1, b] + ja2 * jac[2, b]
    w2, p2 = costs[0] * costs[0], costs[1] * costs[1]
    diag = p2 + costs[3] + costs[2] * w2 * err2
    for a in range(nv):
        for b in range(a):
            h[a, b] *= w2
            h[b, a] = h[a, b]
        h[a, a] = w2 * h[a, a] + diag
        c[a] = w2 * jte[a] + p2 * (qpos[a] - rest[a])


def chol_solve(
    h: np.ndarray, idx: np.ndarray, m: int, rhs: np.ndarray, low: np.ndarray, y: np.ndarray
) -> bool:
    """Solve ``h[idx[:m]][:, idx[:m]] y[:m] = rhs[:m]`` by Cholesky (``low`` (n, n) scratch).

    Returns False (``y`` undefined) if the submatrix is not positive definite.
    """
    for i in range(m):
        fi = idx[i]
        for j in range(i + 1):
            acc = h[fi, idx[j]]
            for k in range(j):
                acc -= low[i, k] * low[j, k]
            if i == j:
                if not acc > 0.0:
                    return False
                low[i, i] = math.sqrt(acc)
            else:
                low[i, j] = acc / low[j, j]
    for i in range(m):
        acc = rhs[i]
        for k in range(i):
            acc -= low[i, k] * y[k]
        y[i] = acc / low[i, i]
    for i in range(m - 1, -1, -1):
        acc = y[i]
        for k in range(i + 1, m):
            acc -= low[k, i] * y[k]
        y[i] = acc / low[i, i]
    return True


def box_qp(h: np.ndarray, c: np.ndarray, lb: np.ndarray, ub: np.ndarray, max_iter: int, x: np.ndarray) -> int:
    """Write into ``x`` (n,) the minimiser of :func:`teleop.sim._ik_fast.solve_box_qp`; returns its status."""
    n = c.shape[0]
    for i in range(n):
        if lb[i] > ub[i]:
            x[:] = 0.0
            return _INFEASIBLE
    idx = np.arange(n)
    low = np.empty((n, n))
    rhs = -c
    y = np.empty(n)
    if not chol_solve(h, idx, n, rhs, low, y):
        return _FAILED
    state = np.zeros(n, dtype=np.int64)  # 0 free, -1 at lb, +1 at ub, 2 fixed (lb == ub)
    clipped = False
    for i in range(n):
        x[i] = y[i]
        if lb[i] == ub[i]:
            state[i], x[i] = 2, lb[i]
            clipped = True
        elif y[i] < lb[i]:
            state[i], x[i] = -1, lb[i]
            clipped = True
        elif y[i] > ub[i]:
            state[i], x[i] = 1, ub[i]
            clipped = True
    if not clipped:
        return 1
    scale = 0.0
    xmax = 1e-300
    for i in range(n):
        scale = max(scale, abs(c[i]))
        xmax = max(xmax, abs(x[i]))
    hmax = 0.0
    for i in range(n):
        for j in range(n):
            hmax = max(hmax, abs(h[i, j]))
    tol = 1e-12 * (scale + hmax * xmax)
    yf = np.empty(n)
    for it in range(max_iter):
        m = 0
        for i in range(n):
            if state[i] == 0:
                idx[m] = i
                m += 1
        for r in range(m):
            fi = idx[r]
            acc = -c[fi]
            for j in range(n):
                if state[j] != 0:
                    acc -= h[fi, j] * x[j]
            rhs[r] = acc
        if m > 0 and not chol_solve(h, idx, m, rhs, low, y):
            return _FAILED
        ratio, block = 1.0, -1
        for r in range(m):  # the first bound met on the way from x to the face minimiser
            i = idx[r]
            yf[i] = y[r]
            if y[r] < lb[i] or y[r] > ub[i]:
                t = ((lb[i] if y[r] < lb[i] else ub[i]) - x[i]) / (y[r] - x[i])
                if t < ratio:
                    ratio, block = max(t, 0.0), i
        if block >= 0:
            for r in range(m):
                i = idx[r]
                x[i] = min(max(x[i] + ratio * (yf[i] - x[i]), lb[i]), ub[i])
            if yf[block] < lb[block]:
                x[block], state[block] = lb[block], -1
            else:
                x[block], state[block] = ub[block], 1
            continue
        for r in range(m):
            x[idx[r]] = y[r]
        worst, k = -tol, -1
        for i in range(n):
            if state[i] == -1 or state[i] == 1:
                g = c[i]
                for j in range(n):
                    g += h[i, j] * x[j]
                mult = g if state[i] == -1 else -g
                if mult < worst:
                    worst, k = mult, i
        if k < 0:
            return it + 2
        state[k] = 0
    return _FAILED


def ik_step(
    qpos: np.ndarray,
    site_xpos: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    xanchor: np.ndarray,
    xaxis: np.ndarray,
    site_ids: np.ndarray,
    active: np.ndarray,
    targets: np.ndarray,
    root: int,
    dof_jnt: np.ndarray,
    hinge: np.ndarray,
    sign: np.ndarray,
    rest: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    step: np.ndarray,
    costs: np.ndarray,
    max_iter: int,
    apply: bool,
) -> tuple[np.ndarray, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`teleop.sim._ik_fast.ik_step` as loops: ``(Δq, status, H, c, lb, ub)``."""
    nv = qpos.shape[0]
    h = np.empty((nv, nv))
    c = np.empty(nv)
    lb = np.empty(nv)
    ub = np.empty(nv)
    dq = np.empty(nv)
    status = ik_step_into(
        qpos, site_xpos, xpos, xmat, xanchor, xaxis, site_ids, active, targets, root, dof_jnt, hinge, sign,
        rest, lower, upper, step, costs, max_iter, apply, h, c, lb, ub, dq,
    )  # fmt: skip
    return dq, status, h, c, lb, ub


def ik_step_into(
    qpos: np.ndarray,
    site_xpos: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    xanchor: np.ndarray,
    xaxis: np.ndarray,
    site_ids: np.ndarray,
    active: np.ndarray,
    targets: np.ndarray,
    root: int,
    dof_jnt: np.ndarray,
    hinge: np.ndarray,
    sign: np.ndarray,
    rest: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    step: np.ndarray,
    costs: np.ndarray,
    max_iter: int,
    apply: bool,
    h: np.ndarray,
    c: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    dq: np.ndarray,
) -> int:
    """:func:`ik_step` into the caller's arrays ``h`` (nv, nv), ``c``, ``lb``, ``ub``, ``dq`` (nv,);
    returns the status (no arrays to hand back: a compiled call's result arrays cost microseconds)."""
    nv = qpos.shape[0]
    objective(
        qpos, site_xpos, xpos, xmat, xanchor, xaxis, site_ids, active, targets, root, dof_jnt, hinge,
        sign, rest, costs, h, c,
    )  # fmt: skip
    gain = costs[4]
    for k in range(nv):
        lb[k] = max(gain * (lower[k] - qpos[k]), -step[k])
        ub[k] = min(gain * (upper[k] - qpos[k]), step[k])
    status = box_qp(h, c, lb, ub, max_iter, dq)
    if status > 0:
        for k in range(nv):
            if not math.isfinite(dq[k]):
                return _NONFINITE
        if apply:
            for k in range(nv):
                qpos[k] += dq[k]
    return status


def tip_errors(
    site_xpos: np.ndarray,
    xpos: np.ndarray,
    xmat: np.ndarray,
    site_ids: np.ndarray,
    root: int,
    targets: np.ndarray,
    active: np.ndarray,
) -> np.ndarray:
    """:func:`teleop.sim._ik_fast.tip_errors` as loops: (n_tips,) metres."""
    out = np.zeros(site_ids.shape[0])
    for t in range(site_ids.shape[0]):
        if not active[t]:
            continue
        acc = 0.0
        for j in range(3):
            p = 0.0
            for i in range(3):
                p += (site_xpos[site_ids[t], i] - xpos[root, i]) * xmat[root, 3 * i + j]
            acc += (p - targets[t, j]) ** 2
        out[t] = math.sqrt(acc)
    return out


@functools.lru_cache(maxsize=1)
def compiled() -> SimpleNamespace | None:
    """These kernels compiled by numba, or None without numba.

    The machine code is compiled once per machine (numba's disk cache) and loaded here, by a call of
    each kernel on a two-dof problem, so that a controller's first tick does not wait for it.
    """
    k = compile_kernels((objective, chol_solve, box_qp, ik_step_into, ik_step, tip_errors))
    if k is not None:
        frames = np.tile(np.eye(3).ravel(), (2, 1))
        axes = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
        one, dofs, sites = np.ones(1, dtype=bool), np.arange(2), np.zeros(1, dtype=np.int64)
        tip, target, zero = np.full((1, 3), 0.1), np.zeros((1, 3)), np.zeros(2)
        bounds, costs = np.ones(2), np.array([1.0, 1e-3, 1.0, 1e-12, 0.95])
        problem = (
            zero, tip, np.zeros((2, 3)), frames, np.zeros((2, 3)), axes, sites, one, target, 0, dofs,
            np.array([True, False]), np.ones((1, 2)), zero, -bounds, bounds, 1e-3 * bounds, costs, 10, False,
        )  # fmt: skip
        k.ik_step(*problem)
        k.ik_step_into(*problem, np.empty((2, 2)), np.empty(2), np.empty(2), np.empty(2), np.empty(2))
        k.tip_errors(tip, np.zeros((2, 3)), frames, sites, 0, target, one)
    return k
