"""Tests of teleop.primitives: boundary conditions, smoothness, distinctness, scaling, IK tracking."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest

from him.errors import InvalidInputError
from him.motions import MOTION_NAMES, MOTIONS
from teleop.primitives import (
    PRIMITIVES,
    hand_anchors,
    make_primitive,
    make_primitives,
    sample,
)
from teleop.sim.hand import HandModel
from teleop.sim.ik import FingertipIK

FINGER_ORDER = ("thumb", "index", "middle", "ring", "little")


@pytest.fixture(scope="module")
def hand() -> HandModel:
    return HandModel(0.19, scene=False)


@pytest.fixture(scope="module")
def prims(hand):
    return {p.name: p for p in make_primitives(hand)}


def test_registry_follows_motion_order(prims):
    assert tuple(PRIMITIVES) == MOTION_NAMES
    assert tuple(prims) == MOTION_NAMES
    assert make_primitive(3, hand_anchors(HandModel(scene=False))).name == "twiddle"
    assert make_primitive("Motion 1", hand_anchors(HandModel(scene=False))).name == "pinch"


@pytest.mark.parametrize("name", MOTION_NAMES)
def test_starts_and_ends_at_rest_with_zero_velocity(prims, name):
    p = prims[name]
    T = p.duration
    for t in (0.0, T, T + 1.0, -1.0):
        assert np.abs(p.targets([t])[0] - p.rest).max() < 1e-6
    h = 1e-3
    for t0, t1 in ((0.0, h), (T - h, T)):
        v = np.abs(p.targets([t1])[0] - p.targets([t0])[0]).max() / h
        assert v < 1e-3, f"{name}: speed {v} m/s at an end"
    mid = p.targets(np.linspace(0, T, 50))
    assert np.abs(mid - p.rest).max() > 0.005  # it does move


@pytest.mark.parametrize("name", MOTION_NAMES)
def test_smooth_bounded_acceleration(prims, name):
    p = prims[name]
    dt = 1e-3
    x = p.targets(np.arange(0, p.duration + dt, dt))
    acc = np.diff(x, 2, axis=0) / dt**2
    a = np.linalg.norm(acc, axis=2)
    assert a.max() < 15.0, f"{name}: peak acceleration {a.max():.2f} m/s²"
    # continuous acceleration: no jump between neighbouring samples
    assert np.linalg.norm(np.diff(acc, axis=0), axis=2).max() < 0.2
    assert max(a[0].max(), a[-1].max()) < 0.05 * a.max()  # minimum jerk: zero acceleration at the ends


@pytest.mark.parametrize("name", MOTION_NAMES)
def test_object_pose_is_finite_with_unit_quaternions(prims, name):
    p = prims[name]
    t, targets, pose = sample(p, 100.0)
    assert targets.shape == (len(t), 5, 3) and t[0] == 0.0 and t[-1] >= p.duration
    assert pose is not None and pose.shape == (len(t), 7) and np.all(np.isfinite(pose))
    assert np.allclose(np.linalg.norm(pose[:, 3:], axis=1), 1.0, atol=1e-12)
    # the object stays between the involved fingertips (within a hand's width of them)
    involved = targets[:, p.finger_mask]
    grasp = slice(len(t) // 3, 2 * len(t) // 3)
    assert np.linalg.norm(involved[grasp] - pose[grasp, None, :3], axis=2).max() < 0.06


@pytest.mark.parametrize("name", MOTION_NAMES)
def test_involved_fingers_lead_the_motion(prims, name):
    p = prims[name]
    disp = np.linalg.norm(p.targets(np.linspace(0, p.duration, 200)) - p.rest, axis=2).max(axis=0)
    mask = p.finger_mask
    assert [f for f, m in zip(FINGER_ORDER, mask, strict=True) if m] == list(
        MOTIONS[MOTION_NAMES.index(name)].fingers
    )
    others = disp[~mask]
    # non-involved fingers move only sympathetically (a few mm), involved fingers by centimetres
    assert others.max(initial=0.0) < 0.012
    assert disp[mask][1:].min() > 0.02 if mask[1:].any() else True


def test_primitives_differ_from_one_another(prims):
    tau = np.linspace(0, 1, 200)
    traj = {n: p.targets(tau * p.duration) - p.rest for n, p in prims.items()}
    dist = {}
    for a, b in itertools.combinations(MOTION_NAMES, 2):
        dist[a, b] = float(np.sqrt(np.mean(np.sum((traj[a] - traj[b]) ** 2, axis=2))))
        assert dist[a, b] > 0.003, f"{a} and {b} are nearly the same ({dist[a, b] * 1e3:.2f} mm RMS)"
    # some pairs are closer than others, as in real data
    assert dist["radial_roll", "index_roll"] < np.median(list(dist.values()))


def test_scales_with_hand_length(prims):
    big = HandModel(0.19 * 1.1, scene=False)
    for name in MOTION_NAMES:
        p, q = prims[name], make_primitive(name, big)
        t = np.linspace(0, p.duration, 60)
        dp, dq = p.targets(t) - p.rest, q.targets(t) - q.rest
        assert np.allclose(dq, 1.1 * dp, atol=1e-6), name
        assert np.allclose(q.rest, 1.1 * p.rest, atol=1e-6)


def test_amplitude_and_speed(hand):
    for name in MOTION_NAMES:
        small, large = make_primitive(name, hand, amplitude=0.5), make_primitive(name, hand, amplitude=1.5)
        t = np.linspace(0, small.duration, 400)
        assert np.abs(large.targets(t) - small.targets(t)).max() > 0.003, name
    # the in-hand part of twiddle (antiphase shear) is linear in the amplitude
    t = np.linspace(0, 3.0, 300)
    x = {a: make_primitive("twiddle", hand, amplitude=a).targets(t) for a in (0.5, 1.0, 1.5)}
    assert np.allclose(x[1.5] - x[1.0], x[1.0] - x[0.5], atol=1e-12)
    shear = np.abs(x[1.5] - x[0.5])[:, :2].max()
    assert shear == pytest.approx(0.03 * hand_anchors(hand).size, rel=0.02)  # ±3 % S swing difference
    slow, fast = make_primitive("twiddle", hand, speed=0.5), make_primitive("twiddle", hand, speed=2.0)
    assert slow.duration == pytest.approx(4 * fast.duration)
    t = np.linspace(0, fast.duration, 30)
    assert np.allclose(fast.targets(t), slow.targets(4 * t))


@pytest.fixture(scope="module")
def ik(hand) -> FingertipIK:
    return FingertipIK(hand.model, dt=0.01)


@pytest.mark.parametrize("name", MOTION_NAMES)
def test_ik_tracks_each_primitive_within_2mm(prims, ik, name):
    _, targets, _ = sample(prims[name], 100.0)
    ik.reset()
    err = np.array([ik.step(x).error for x in targets])
    rms = float(np.sqrt(np.mean(err**2)))
    assert rms <= 2e-3, f"{name}: RMS {rms * 1e3:.2f} mm"


def test_bad_inputs(hand):
    with pytest.raises(
        InvalidInputError, match=r"unknown motion 'twirl'; expected one of: pinch, dynamic_tripod"
    ):
        make_primitive("twirl", hand)
    with pytest.raises(InvalidInputError, match=r"unknown motion id 12"):
        make_primitive(12, hand)
    with pytest.raises(InvalidInputError, match=r"amplitude must be within 0.5–1.5.*got 2.0"):
        make_primitive("pinch", hand, amplitude=2.0)
    with pytest.raises(InvalidInputError, match=r"amplitude must be finite and > 0"):
        make_primitive("pinch", hand, amplitude=-1.0)
    with pytest.raises(InvalidInputError, match=r"speed must be within 0.5–2.0.*got 3"):
        make_primitive("pinch", hand, speed=3)
    with pytest.raises(InvalidInputError, match=r"speed must be finite and > 0"):
        make_primitive("pinch", hand, speed=0)
    with pytest.raises(
        InvalidInputError, match=r"hand must be a HandModel, a mujoco\.MjModel or HandAnchors, got str"
    ):
        make_primitive("pinch", "hand.xml")
    p = make_primitive("pinch", hand)
    with pytest.raises(InvalidInputError, match=r"rate_hz must be finite and > 0"):
        sample(p, 0)
    with pytest.raises(InvalidInputError, match=r"t contains nan"):
        p.targets([0.0, np.nan])


def _thumb_finger_pairs(model) -> list[tuple[int, int]]:
    def geoms(prefixes):
        return [
            g
            for g in range(model.ngeom)
            if model.geom_contype[g] and model.body(model.geom_bodyid[g]).name.startswith(prefixes)
        ]

    return list(itertools.product(geoms(("thumb",)), geoms(("index", "middle", "ring", "little"))))


@pytest.mark.parametrize("name", MOTION_NAMES)
def test_thumb_never_enters_the_fingers(prims, hand, ik, name):
    """Tracked kinematically, the thumb's capsules stay clear of every finger's capsules: the object
    lies between them, so the primitive never asks the thumb into the finger geometry."""
    model = hand.model
    data = mujoco.MjData(model)
    pairs = _thumb_finger_pairs(model)
    _, targets, _ = sample(prims[name], 100.0)
    ik.reset()
    closest = np.inf
    for k, x in enumerate(targets):
        q = ik.step(x).q
        if k % 4:
            continue
        data.qpos[hand.qpos_adr] = q[hand.qpos_adr]
        mujoco.mj_kinematics(model, data)
        closest = min(closest, min(mujoco.mj_geomDistance(model, data, a, b, 0.01, None) for a, b in pairs))
    assert closest > -2e-4, f"{name}: thumb and finger capsules overlap by {-closest * 1e3:.1f} mm"


def test_minjerk_weight_is_minjerk_of_one_number():
    from teleop.primitives.base import minjerk, minjerk_weight

    rng = np.random.default_rng(3)
    xs = [*rng.uniform(-0.5, 1.5, 2000), *(np.arange(1, 40) * 0.01 / 0.2), -0.0, 0.0, 1.0, 1e-300, np.inf]
    for x in xs:
        w = minjerk_weight(float(x))
        assert type(w) is float
        assert np.float64(w).tobytes() == np.float64(minjerk(float(x))).tobytes(), x
    assert np.isnan(minjerk_weight(float("nan"))) and np.isnan(minjerk(float("nan")))
    assert minjerk_weight(-np.inf) == 0.0 and minjerk_weight(2.0) == 1.0
