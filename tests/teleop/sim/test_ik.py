"""Tests of teleop.sim.ik: convergence, subsets of tips, unreachable targets, bad input, limits."""

from __future__ import annotations

import logging

import mink
import mujoco
import numpy as np
import pytest

import sim_assets
from him.errors import InvalidInputError
from him.joints import TIP_SITES
from teleop.sim.ik import FingertipIK, IKResult


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(sim_assets.HAND_XML))


def _flexed_targets(ik: FingertipIK, model: mujoco.MjModel) -> np.ndarray:
    """Fingertip positions of a reachable posture (fingers flexed 40/40/20°), by forward kinematics."""
    q = ik.rest_q.copy()
    for f in ("index", "middle", "ring", "little"):
        for j, deg in (("mcp", 40), ("pip", 40), ("dip", 20)):
            q[model.jnt_qposadr[model.joint(f"{f}_{j}").id]] = np.deg2rad(deg)
    q[model.jnt_qposadr[model.joint("thumb_mcp").id]] = np.deg2rad(30)
    ik.reset(q)
    tips = ik.tip_positions()
    ik.reset()
    return tips


def test_solve_converges_on_reachable_targets(model):
    ik = FingertipIK(model)
    targets = _flexed_targets(ik, model)
    assert np.linalg.norm(ik.tip_positions() - targets, axis=1).max() > 0.01  # starts far
    res = ik.solve(targets)
    assert isinstance(res, IKResult)
    assert res.converged and res.max_error < 1e-3
    assert res.q.shape == (model.nq,) and res.q.dtype == np.float64
    assert np.allclose(ik.tip_positions(), targets, atol=1e-3)


def test_subset_of_tips_by_dict_and_by_constructor(model):
    full = FingertipIK(model)
    targets = _flexed_targets(full, model)
    res = full.solve({"thumb_tip": targets[0], "index_tip": targets[1]})
    assert res.converged and res.error[:2].max() < 1e-3
    assert np.all(res.error[2:] == 0.0)  # no target, nothing reported
    pair = FingertipIK(model, tip_sites=("thumb_tip", "index_tip"))
    res2 = pair.solve(targets[:2])
    assert res2.error.shape == (2,) and res2.converged


def test_out_of_reach_is_finite_within_limits_and_reported(model):
    ik = FingertipIK(model)
    targets = ik.tip_positions()
    targets[1] += [0.5, 0.0, 0.0]
    res = ik.solve(targets)
    assert not res.converged
    assert np.all(np.isfinite(res.q))
    jnt = np.arange(model.njnt)
    adr = model.jnt_qposadr[jnt]
    lo, hi = model.jnt_range[jnt].T
    assert np.all(res.q[adr] >= lo - 1e-6) and np.all(res.q[adr] <= hi + 1e-6)
    assert res.error[1] > 0.3  # the unreachable tip is reported far off
    assert res.error[[0, 2, 3, 4]].max() < 1e-3  # the others still track
    # the index is stretched out towards the target
    assert ik.tip_positions()[1, 0] > targets[1, 0] - 0.5 + 0.02


def test_nan_target_names_the_tip(model):
    ik = FingertipIK(model)
    targets = ik.tip_positions()
    targets[2, 1] = np.nan
    q_before = ik.q
    with pytest.raises(InvalidInputError, match=r"middle_tip.*finite"):
        ik.step(targets)
    with pytest.raises(InvalidInputError, match=r"ring_tip.*finite"):
        ik.solve({"ring_tip": [0.1, np.inf, 0.0]})
    assert np.array_equal(ik.q, q_before)


def test_bad_inputs(model):
    with pytest.raises(InvalidInputError, match=r"unknown tip site.*nail.*has sites"):
        FingertipIK(model, tip_sites=("thumb_tip", "nail"))
    with pytest.raises(InvalidInputError, match=r"unknown root body 'wrist'.*hand_root"):
        FingertipIK(model, root="wrist")
    with pytest.raises(InvalidInputError, match=r"unknown QP solver 'cvx'.*daqp"):
        FingertipIK(model, solver="cvx")
    with pytest.raises(InvalidInputError, match=r"dt must be finite and > 0"):
        FingertipIK(model, dt=0.0)
    ik = FingertipIK(model)
    with pytest.raises(InvalidInputError, match=r"shape \(5, 3\).*got shape \(4, 3\)"):
        ik.step(np.zeros((4, 3)))
    with pytest.raises(InvalidInputError, match=r"unknown tip.*pinky_tip.*expected some of: thumb_tip"):
        ik.step({"pinky_tip": [0, 0, 0]})
    with pytest.raises(InvalidInputError, match=r"must have shape \(20,\)"):
        ik.reset(np.zeros(3))


def test_velocity_limit_bounds_every_step(model):
    vmax = 2.0
    ik = FingertipIK(model, dt=0.01, velocity_limit=vmax)
    targets = _flexed_targets(ik, model)
    q_prev = ik.q
    steps = []
    for _ in range(15):
        res = ik.step(targets)
        steps.append(np.abs(res.q - q_prev).max())
        q_prev = res.q
    assert max(steps) <= vmax * 0.01 + 1e-9
    assert max(steps) > 0.9 * vmax * 0.01  # the limit is active: it is what bounds the step
    free = FingertipIK(model, dt=0.01, velocity_limit=None)
    first = free.step(targets)
    assert np.abs(first.q - free.rest_q).max() > vmax * 0.01


def test_failed_qp_keeps_q_and_warns(model, monkeypatch, caplog):
    ik = FingertipIK(model, backend="mink")
    q0 = ik.q

    def fail(*args, **kwargs):
        raise mink.NoSolutionFound("daqp")

    monkeypatch.setattr(mink, "solve_ik", fail)
    with caplog.at_level(logging.WARNING, logger="teleop.sim.ik"):
        res = ik.step(ik.tip_positions() + 0.01)
    assert not res.converged and res.iterations == 0
    assert np.array_equal(res.q, q0) and np.all(np.isfinite(res.error))
    assert "no solution" in caplog.text

    monkeypatch.setattr(mink, "solve_ik", lambda *a, **k: np.full(model.nv, np.nan))
    res = ik.solve(ik.tip_positions() + 0.01)
    assert not res.converged and np.array_equal(res.q, q0)
    assert "non-finite velocity" in caplog.text


def test_step_tracks_a_moving_target_at_100_hz(model):
    ik = FingertipIK(model, dt=0.01)
    rest = ik.tip_positions()
    errs = []
    for k in range(100):
        s = 0.5 - 0.5 * np.cos(np.pi * k / 100)
        res = ik.step(rest + s * np.array([-0.01, 0.0, -0.005]))
        errs.append(res.max_error)
    assert max(errs) < 2e-4
    assert len(TIP_SITES) == res.error.shape[0]
