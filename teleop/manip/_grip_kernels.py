"""Compiled arithmetic of the grip expert's tick: the pads' targets, their alignment and press.

:meth:`teleop.manip.reach.GripSetup.pad_targets` and the alignment of
:class:`teleop.manip.expert.GripExpert` work on a few 3-vectors per pad; as numpy calls (an
``einsum`` over three operands, fancy indexing, reductions of three numbers) they cost tens of
microseconds per control tick, as does the press's sum of ``Jᵀ F`` over the pads and its
clipped actuator targets. Here each is one loop, compiled with numba like
:mod:`teleop.manip.kernels` (``njit``, machine code cached on disk where numba finds a writable cache
folder).

The arithmetic is the numpy code's, operation by operation: the ``einsum("ji,njk,nk->ni", ...)``
accumulates the products ``(a·b)·c`` over ``k``, then those sums over ``j``; a sum of three products
along a row is accumulated left to right, as ``np.sum(..., axis=1)`` and ``np.linalg.norm(..., axis=1)``
do, and so is each ``Jᵀ F`` entry (as numpy's product of a (3, nv) matrix's transpose and a
3-vector), so the targets, and the physics they drive, are the same to the last bit. Without numba the same
functions run as plain Python, with the same results. :func:`kernels` returns the compiled functions.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from teleop.manip.kernels import jit_or_plain

__all__ = ["align_into", "kernels", "pad_targets_into", "press_ctrl_into"]


def pad_targets_into(
    xmat: np.ndarray,
    palm: int,
    tip_bodies: np.ndarray,
    pad_offsets: np.ndarray,
    plain: np.ndarray,
    demo: np.ndarray,
    measured: np.ndarray,
    follow: float,
    anchored: bool,
    rho: np.ndarray,
    dirs: np.ndarray,
    near: np.ndarray,
    out: np.ndarray,
) -> None:
    """The pad-centre targets of one tick into ``out`` (n_pads, 3), palm frame, m.

    ``plain − R_palmᵀ R_tip offset`` blended by ``near`` with ``c + rho·dirs``, the grip's centre
    ``c = demo + follow (measured − demo)`` if ``anchored``, else ``demo``.

    Args:
        xmat: (nbody, 9) body orientations of the IK's data, row-major.
        palm: the palm body's id; ``tip_bodies`` (n_pads,) int the pads' bodies.
        pad_offsets: (n_pads, 3) m, the pad centres in their bodies' frames.
        plain: (n_pads, 3) m, the retargeted fingertip targets of the tick.
        demo: (3,) m, the demonstrated object centre (or the grip's centre itself).
        measured: (3,) m, the measured object centre (read only if ``anchored``).
        follow: the fraction of ``measured − demo`` the centre follows.
        anchored: whether the centre follows ``measured``.
        rho: (n_pads,) m grip radii, ``dirs`` (n_pads, 3) unit directions, ``near`` (n_pads,) blend weights.
        out: (n_pads, 3) float64, written.
    """
    c0, c1, c2 = demo[0], demo[1], demo[2]
    if anchored:
        c0 = c0 + follow * (measured[0] - c0)
        c1 = c1 + follow * (measured[1] - c1)
        c2 = c2 + follow * (measured[2] - c2)
    for a in range(pad_offsets.shape[0]):
        b = tip_bodies[a]
        for i in range(3):
            acc = 0.0
            for j in range(3):
                s = 0.0
                for k in range(3):
                    s += xmat[palm, 3 * j + i] * xmat[b, 3 * j + k] * pad_offsets[a, k]
                acc += s
            p = plain[a, i] - acc
            c = c0 if i == 0 else (c1 if i == 1 else c2)
            g = c + rho[a] * dirs[a, i]
            out[a, i] = p + near[a] * (g - p)


def align_into(
    targets: np.ndarray,
    pads: np.ndarray,
    on: np.ndarray,
    dirs: np.ndarray,
    idle: np.ndarray,
    offset: np.ndarray,
    gain: float,
    largest: float,
    align: bool,
) -> bool:
    """One step of the pads' alignment into ``offset`` (n_pads, 3) m, then ``targets += offset``.

    The idle pads' ``offset`` rows decay by 0.8. If ``align``, for each pressing pad ``i = on[r]``:
    its error ``targets[i] − pads[i]`` less its part along ``dirs[r]``, times ``gain``, is added to
    ``offset[i]``, whose length is then capped at ``largest`` m.

    Args:
        targets: (n_pads, 3) m, the pads' targets, updated in place; ``pads`` (n_pads, 3) m their
            measured centres (read only if ``align``).
        on: (m,) int, the pressing pads; ``dirs`` (m, 3) their unit grip directions; ``idle`` the others.
        offset: (n_pads, 3) float64, the corrections, updated in place.
        gain: the integral gain per tick; ``largest``: the cap, m.

    Returns:
        Whether every target is finite.
    """
    for r in range(idle.shape[0]):
        i = idle[r]
        for j in range(3):
            offset[i, j] *= 0.8
    if align:
        for r in range(on.shape[0]):
            i = on[r]
            e0 = targets[i, 0] - pads[i, 0]
            e1 = targets[i, 1] - pads[i, 1]
            e2 = targets[i, 2] - pads[i, 2]
            s = e0 * dirs[r, 0] + e1 * dirs[r, 1] + e2 * dirs[r, 2]
            e0 -= s * dirs[r, 0]
            e1 -= s * dirs[r, 1]
            e2 -= s * dirs[r, 2]
            o0 = offset[i, 0] + gain * e0
            o1 = offset[i, 1] + gain * e1
            o2 = offset[i, 2] + gain * e2
            n = math.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
            f = math.nan if math.isnan(n) else min(1.0, largest / max(n, 1e-12))
            offset[i, 0] = o0 * f
            offset[i, 1] = o1 * f
            offset[i, 2] = o2 * f
    finite = True
    for i in range(targets.shape[0]):
        for j in range(3):
            targets[i, j] += offset[i, j]
            finite = finite and math.isfinite(targets[i, j])
    return finite


def press_ctrl_into(
    jacs: np.ndarray,
    forces: np.ndarray,
    lengths: np.ndarray,
    length_ids: np.ndarray,
    act_ok: np.ndarray,
    dof_ok: np.ndarray,
    gain_ok: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    tau: np.ndarray,
    out: np.ndarray,
) -> None:
    """The actuator targets that hold a posture and press with the pads' forces, clipped, into ``out``.

    ``tau = Σ_r jacs[r]ᵀ forces[r]``; ``out[a] = clip(lengths[length_ids[a]] + Δ[a], low, high)`` with
    ``Δ[act_ok] = tau[dof_ok] / gain_ok`` and 0 elsewhere (the clip keeps ``np.minimum(np.maximum())``'s
    choice at ties and a NaN).

    Args:
        jacs: (≥m, 3, nv) the pressing pads' position Jacobians; ``forces`` (m, 3) N their forces.
        lengths: the actuator lengths at the posture, read at ``length_ids`` (n_act,) int.
        act_ok: (n,) int actuators on a joint, ``dof_ok`` (n,) int its dof, ``gain_ok`` (n,) its stiffness.
        low, high: (n_act,) the control ranges.
        tau: (nv,) float64 scratch, written.
        out: (n_act,) float64, written.
    """
    nv = tau.shape[0]
    for j in range(nv):
        tau[j] = 0.0
    for r in range(forces.shape[0]):
        f0, f1, f2 = forces[r, 0], forces[r, 1], forces[r, 2]
        for j in range(nv):
            tau[j] += jacs[r, 0, j] * f0 + jacs[r, 1, j] * f1 + jacs[r, 2, j] * f2
    for a in range(out.shape[0]):
        out[a] = 0.0
    for r in range(act_ok.shape[0]):
        out[act_ok[r]] = tau[dof_ok[r]] / gain_ok[r]
    for a in range(out.shape[0]):
        x = lengths[length_ids[a]] + out[a]
        if x < low[a]:
            x = low[a]
        if x > high[a]:
            x = high[a]
        out[a] = x


_FUNCTIONS = (align_into, pad_targets_into, press_ctrl_into)
_compiled: SimpleNamespace | None = None


def kernels() -> SimpleNamespace:
    """The functions of this module by name, compiled with numba (plain Python without it).

    The first call imports numba and wraps them (each compiles at its first call with new argument
    types, or loads its machine code from numba's cache); later calls return the same namespace.
    """
    global _compiled
    if _compiled is None:
        _compiled = jit_or_plain(_FUNCTIONS, "the grip expert's arithmetic")
    return _compiled
