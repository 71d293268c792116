"""Tests of the fast IK backend (teleop.sim._ik_fast): the same QP and velocity as mink, and its fallbacks."""

from __future__ import annotations

import logging

import mink
import mujoco
import numpy as np
import pytest
import qpsolvers

import sim_assets
from him.errors import InvalidInputError
from him.joints import TIP_SITES
from teleop.hands import SimHand, resolve_hand
from teleop.sim import _ik_fast
from teleop.sim import _ik_kernels as kernels_py
from teleop.sim.ik import FingertipIK

TIGHT = {"primal_tol": 1e-12, "dual_tol": 1e-14}  # daqp's defaults leave bounds violated by up to 1e-6


def _human() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(sim_assets.HAND_XML))


def _wristed() -> mujoco.MjModel:
    """The human hand on a wrist: two hinges and a slide move the palm in the world."""
    spec = mujoco.MjSpec.from_file(str(sim_assets.HAND_XML))
    rest = list(spec.key("rest").qpos)
    spec.delete(spec.key("rest"))
    b = spec.body("hand_root")
    b.add_joint(name="wrist_flex", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0], range=[-1, 1])
    b.add_joint(name="wrist_dev", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1, 0, 0], range=[-0.5, 0.5])
    b.add_joint(name="wrist_lift", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1], range=[-0.05, 0.05])
    spec.add_key(name="rest", qpos=[0.0, 0.0, 0.0, *rest])  # the wrist's joints come first in qpos
    return spec.compile()


def _robot() -> tuple[mujoco.MjModel, tuple[str, ...], str]:
    h = SimHand(resolve_hand("robot"))
    return h.model, h.tip_sites, h.palm_body


CASES = {
    "human": lambda: (_human(), TIP_SITES, "hand_root", 10.0),
    "human, no speed limit": lambda: (_human(), TIP_SITES, "hand_root", None),
    "robot": lambda: (*_robot(), 10.0),
    "moving palm (wrist)": lambda: (_wristed(), TIP_SITES, "hand_root", 10.0),
    # the index's proximal phalanx as the root: its dofs move the root and not the other tips
    "moving root (finger)": lambda: (
        _human(),
        ("thumb_tip", "index_tip", "middle_tip"),
        "index_proximal",
        10.0,
    ),
}


def _random_state(ik: FingertipIK, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A random in-range q (set on ``ik``), and targets a few cm from the tips, some tips untargeted."""
    lo, hi = ik.model.jnt_range.T
    ik.reset(lo + (hi - lo) * rng.uniform(0, 1, ik.model.nq))
    targets = ik.tip_positions() + rng.normal(0.0, 0.02, (len(ik.tip_sites), 3))
    active = rng.uniform(size=len(ik.tip_sites)) < 0.8
    active[0] = True
    return np.ascontiguousarray(targets), active


@pytest.mark.parametrize("case", list(CASES))
def test_fast_qp_and_velocity_equal_minks(case):
    model, tips, root, vmax = CASES[case]()
    ik = FingertipIK(model, tip_sites=tips, root=root, velocity_limit=vmax, backend="mink")
    paths = [
        _ik_fast.FastFingertipQP(
            model,
            ik._site_ids,
            ik._root_id,
            position_cost=1.0,
            posture_cost=ik.posture_cost,
            lm_damping=1.0,
            damping=1e-12,
            limit_gain=0.95,
            velocity_limit=vmax,
            dt=ik.dt,
            compiled=c,
        )
        for c in (False, True)
    ]
    rng = np.random.default_rng(7)
    n_at_bounds = 0
    for _ in range(25):
        targets, active = _random_state(ik, rng)
        tasks = ik._set_targets(targets, active)
        problem = mink.build_ik(ik.configuration, tasks, ik.dt, 1e-12, ik.limits)
        v_mink = mink.solve_ik(ik.configuration, tasks, ik.dt, "daqp", limits=ik.limits, **TIGHT)
        for fast in paths:
            dq, status, h, c, lb, ub = fast.step(ik.configuration.data, targets, active, ik.rest_q)
            assert status > 0
            np.testing.assert_allclose(h, problem.P, rtol=0, atol=1e-12 * np.abs(problem.P).max())
            np.testing.assert_allclose(c, problem.q, rtol=0, atol=1e-12 * np.abs(problem.q).max())
            np.testing.assert_allclose(dq / ik.dt, v_mink, rtol=0, atol=1e-9 * np.abs(v_mink).max())
        n_at_bounds += int(np.sum((dq <= lb) | (dq >= ub)))
    assert n_at_bounds > 20  # the bounds are active in these cases, not only the free minimiser


@pytest.mark.parametrize("case", ["human", "robot", "moving palm (wrist)", "moving root (finger)"])
def test_solve_converges_to_minks_q(case):
    model, tips, root, _ = CASES[case]()
    fast = FingertipIK(model, tip_sites=tips, root=root)
    slow = FingertipIK(model, tip_sites=tips, root=root, backend="mink")
    assert (fast.backend, slow.backend) == ("fast", "mink")
    rng = np.random.default_rng(3)
    targets, _ = _random_state(fast, rng)  # a few cm away: some steps at the speed limit
    a = fast.solve(targets, q0=fast.rest_q)
    b = slow.solve(targets, q0=slow.rest_q)
    assert a.iterations == b.iterations > 5 and a.converged == b.converged
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.error, b.error, rtol=0, atol=1e-7)


def test_steps_track_like_mink_at_100_hz():
    model = _human()
    fast, slow = FingertipIK(model), FingertipIK(model, backend="mink")
    rest = fast.tip_positions()
    for k in range(60):
        x = rest + (0.5 - 0.5 * np.cos(np.pi * k / 30)) * np.array([-0.02, 0.0, -0.01])
        a, b = fast.step(x), slow.step(x)
        assert a.iterations == b.iterations == 1
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.error, b.error, rtol=0, atol=1e-10)


def _box_problem(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    a = rng.normal(size=(n + 3, n))
    h = a.T @ a + 1e-3 * np.eye(n)
    c = rng.normal(size=n)
    lb = -rng.uniform(0.0, 1.0, n)
    ub = rng.uniform(0.0, 1.0, n)
    lb[0], ub[1] = -np.inf, np.inf
    lb[2] = ub[2] = 0.25  # a fixed variable
    return h, c, lb, ub


@pytest.mark.parametrize("compiled", [False, True])
def test_box_qp_solver_is_exact(compiled):
    k = kernels_py.compiled() if compiled else None
    rng = np.random.default_rng(11)
    for _ in range(40):
        h, c, lb, ub = _box_problem(rng, 20)
        if k is None:
            x, status = _ik_fast.solve_box_qp(h, c, lb, ub, 100)
        else:
            x = np.empty(20)
            status = k.box_qp(h, c, lb, ub, 100, x)
        ref = qpsolvers.solve_qp(
            h, c, lb=np.maximum(lb, -1e20), ub=np.minimum(ub, 1e20), solver="daqp", **TIGHT
        )
        assert status > 1
        np.testing.assert_allclose(x, ref, rtol=0, atol=1e-10)
    x, status = _ik_fast.solve_box_qp(np.eye(2), np.ones(2), np.array([0.0, 1.0]), np.array([1.0, 0.0]), 10)
    assert status == _ik_fast.INFEASIBLE


def test_python_kernels_give_the_compiled_numbers():
    """The loop kernels run as plain Python (no numba) give the same QP as the numpy path."""
    model = _human()
    ik = FingertipIK(model, backend="mink")
    fast = _ik_fast.FastFingertipQP(
        model, ik._site_ids, ik._root_id, position_cost=1.0, posture_cost=1e-3, lm_damping=1.0,
        damping=1e-12, limit_gain=0.95, velocity_limit=10.0, dt=ik.dt, compiled=False,
    )  # fmt: skip
    targets, active = _random_state(ik, np.random.default_rng(5))
    ref = fast.step(ik.configuration.data, targets, active, ik.rest_q)
    d = ik.configuration.data
    h, c = np.empty((model.nv, model.nv)), np.empty(model.nv)
    objective = getattr(kernels_py.objective, "py_func", kernels_py.objective)
    objective(
        d.qpos, d.site_xpos, d.xpos, d.xmat, d.xanchor, d.xaxis, fast.site_ids, active, targets, fast.root,
        fast.dof_jnt, fast.hinge, fast.sign, ik.rest_q, fast.costs, h, c,
    )  # fmt: skip
    np.testing.assert_allclose(h, ref[2], rtol=1e-13, atol=1e-18)
    np.testing.assert_allclose(c, ref[3], rtol=1e-13, atol=1e-18)


@pytest.mark.parametrize("joint", ["free", "ball"])
def test_unsupported_model_falls_back_to_mink(joint, caplog):
    spec = mujoco.MjSpec.from_file(str(sim_assets.HAND_XML))
    rest = np.array(spec.key("rest").qpos)
    spec.delete(spec.key("rest"))
    b = spec.body("hand_root")
    if joint == "free":
        b.add_freejoint(name="float")
    else:
        b.add_joint(name="wrist", type=mujoco.mjtJoint.mjJNT_BALL, range=[0.0, 1.0])
    model = spec.compile()
    q = model.qpos0.copy()
    q[-rest.size :] = rest  # the new joint's coordinates come first
    with caplog.at_level(logging.INFO, logger="teleop.sim.ik"):
        ik = FingertipIK(model, rest_q=q)
    assert ik.backend == "mink"
    assert f"joint {'float' if joint == 'free' else 'wrist'!r} is a {joint} joint" in caplog.text
    targets = ik.tip_positions() + np.array([0.0, 0.0, -0.003])
    assert ik.solve(targets).converged


def test_backend_choice_and_bad_backend():
    model = _human()
    assert FingertipIK(model).backend == "fast"
    assert FingertipIK(model, backend="mink").backend == "mink"
    with pytest.raises(InvalidInputError, match=r"unknown IK backend 'qp'; expected one of: fast, mink"):
        FingertipIK(model, backend="qp")


def test_infeasible_bounds_keep_q_and_warn_like_mink(caplog):
    """A joint beyond its range by more than one step: range and speed bounds exclude each other."""
    model = _human()
    j = model.joint("index_pip").id
    q = FingertipIK(model).rest_q
    q[model.jnt_qposadr[j]] = model.jnt_range[j, 1] + 0.5
    for backend in ("fast", "mink"):
        ik = FingertipIK(model, backend=backend)
        ik.reset(q)
        with caplog.at_level(logging.WARNING, logger="teleop.sim.ik"):
            res = ik.step(ik.tip_positions() + 0.001)
        assert not res.converged and res.iterations == 0
        np.testing.assert_array_equal(res.q, q)
        assert "no solution" in caplog.text
        caplog.clear()


def test_spent_active_set_budget_goes_to_the_qp_solver():
    model = _human()
    fast, slow = FingertipIK(model), FingertipIK(model, backend="mink")
    fast._fast.max_iter = 0  # every QP with an active bound now goes to daqp
    targets = fast.tip_positions() + np.array([0.0, 0.0, -0.03])  # far: the speed limit binds
    a, b = fast.step(targets), slow.step(targets)
    assert np.abs(a.q - fast.rest_q).max() == pytest.approx(10.0 * fast.dt)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-6 * fast.dt)  # daqp's own tolerance


@pytest.mark.parametrize("case", ["human", "robot", "moving palm (wrist)"])
def test_advance_into_its_arrays_is_the_step_of_the_tuple(case):
    """The compiled tick into the solver's own arrays adds the Δq of :meth:`FastFingertipQP.step`,
    bit for bit, and leaves H, c and the bounds of the QP in them."""
    model, tips, root, vmax = CASES[case]()
    ik = FingertipIK(model, tip_sites=tips, root=root, velocity_limit=vmax)
    fast = ik._fast
    if not fast.compiled:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(13)
    d = ik.configuration.data
    for _ in range(10):
        targets, active = _random_state(ik, rng)
        q0 = d.qpos.copy()
        dq, status, h, c, lb, ub = fast.step(d, targets, active, ik.rest_q)
        assert status > 0
        assert fast.advance(d, targets, active, ik.rest_q, ik.solver) == ""
        assert d.qpos.tobytes() == (q0 + dq).tobytes()
        for mine, ref in zip(fast._out, (h, c, lb, ub, dq), strict=True):
            assert mine.tobytes() == ref.tobytes()
        frozen = targets.copy()
        frozen.flags.writeable = False
        for other in (np.asfortranarray(targets), frozen):  # copied to the compiled signature's layout
            d.qpos[:] = q0
            assert fast.advance(d, other, active, ik.rest_q, ik.solver) == ""
            assert d.qpos.tobytes() == (q0 + dq).tobytes()
