"""The simulated demonstrator: one subject performs a protocol through the human-like hand and IK.

For each trial the motion primitive gives fingertip targets in the palm frame; mink IK turns them into
joint angles at the control rate; the joint trajectory of the whole session (rest included) drives the
synthetic sEMG; the Kinect renders colour and depth crops centred on the palm at the frame times,
with the trial's object following its scripted pose (mocap). Everything comes out as one
:class:`him.data.Recording` with ground truth (trial table, per-sample labels, joint angles).

The demonstrator is a seated person (:func:`teleop.sim.scene.place_person`): the torso at the
subject's body distance behind the hand, the right arm reaching the wrist, so the background of the
hand is the body, then the room. Each subject puts the Kinect down a little differently (camera
position and aim, ``Protocol.camera_*_sd``) and holds the hand their own way (``wrist_*_sd``).

With a ``frame_sink``, :func:`simulate_session` also computes every frame's ground truth
(:class:`teleop.sim.ground_truth.FrameTruth`: part labels, 21 keypoints, ideal depth) and hands it
over frame by frame, so that a long session never holds its ground truth in memory.

Randomness: the data set's seed and the subject id determine everything (``np.random.SeedSequence``),
so a session is reproducible and independent of which worker computes it.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from typing import NamedTuple

import mujoco
import numpy as np

from him import __version__
from him.data import Recording, make_trials
from him.emg.subject import SubjectModel
from him.emg.synth import synthesize_emg
from him.joints import CANONICAL_JOINTS
from him.motions import REST_LABEL, get_motion
from teleop.generate.protocol import Protocol, TrialPlan
from teleop.primitives import AMPLITUDE_RANGE, SPEED_RANGE, Primitive, hand_anchors, make_primitive, sample
from teleop.sim.ground_truth import FrameTruth, HandTruthModel
from teleop.sim.hand import HAND_LENGTH_RANGE, HandModel
from teleop.sim.ik import FingertipIK
from teleop.sim.kinect import KinectCamera, KinectCrop
from teleop.sim.scene import BODY_DISTANCE_RANGE, park_objects, place_object, place_person

__all__ = [
    "SKIN_TONES",
    "FrameSink",
    "SessionPlan",
    "TrialMotion",
    "perform",
    "plan_session",
    "pose_scene",
    "simulate_session",
    "wrist_pose",
]

log = logging.getLogger(__name__)

SKIN_TONES: tuple[tuple[float, float, float], ...] = (
    (0.93, 0.76, 0.64),
    (0.87, 0.67, 0.55),
    (0.78, 0.58, 0.45),
    (0.66, 0.47, 0.35),
    (0.55, 0.38, 0.27),
)
"""Skin colours (RGB in [0, 1]) from light to dark; a subject gets a blend of two neighbours. All render
with a BT.601 Cr (Eq. 16) inside the paper's skin range under the scene's lights."""


FrameSink = Callable[[int, int, KinectCrop, FrameTruth], None]
"""Receives ``(trial index, frame index within the trial, crop, ground truth)`` for every frame."""


class SessionPlan(NamedTuple):
    """What one subject brings and does, drawn from the protocol and the seed.

    ``trials`` carry each repetition's amplitude, speed and wrist pose (the subject's own way of
    holding the hand plus a small per-trial change; offsets from the scene's hand pose).
    ``body_distance`` is how far the chest is behind the wrist (m); ``camera_pos`` (3,) m and
    ``camera_rpy`` (3,) rad offset the Kinect from the scene's pose (rotation about its own axes).
    """

    subject_id: int
    hand_length: float
    skin_rgb: tuple[float, float, float]
    amplitude_bias: float
    speed_bias: float
    trials: tuple[TrialPlan, ...]
    body_distance: float = 0.36
    camera_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    camera_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


class TrialMotion(NamedTuple):
    """One primitive performed through IK at the control rate."""

    primitive: Primitive
    t: np.ndarray
    q: np.ndarray
    tip_error: np.ndarray
    object_pose: np.ndarray | None


def _rngs(seed: int, subject_id: int) -> dict[str, np.random.Generator]:
    children = np.random.SeedSequence([int(seed), int(subject_id)]).spawn(3)
    return dict(zip(("plan", "emg", "kinect"), map(np.random.default_rng, children), strict=True))


def plan_session(protocol: Protocol, subject_id: int, seed: int) -> SessionPlan:
    """Draw the subject's hand length and skin tone and each trial's amplitude and speed.

    Trial start times are filled in by :func:`simulate_session` once the durations are known.
    """
    rng = _rngs(seed, subject_id)["plan"]
    length = float(rng.uniform(*HAND_LENGTH_RANGE))
    x = float(rng.uniform(0, len(SKIN_TONES) - 1))
    i = min(int(x), len(SKIN_TONES) - 2)
    w = x - i
    skin = tuple(float((1 - w) * a + w * b) for a, b in zip(SKIN_TONES[i], SKIN_TONES[i + 1], strict=True))

    def normal(sd: float, n: int | None = None) -> np.ndarray:
        return sd * np.clip(rng.standard_normal(n), -2.5, 2.5)

    amp_bias, speed_bias = (float(v) for v in normal(protocol.style_sd, 2))
    wrist_pos = normal(protocol.wrist_pos_sd_m, 3)
    wrist_rpy = normal(np.deg2rad(protocol.wrist_rot_sd_deg), 3)
    trials = []
    for k, (motion, rep) in enumerate((m, r) for m in protocol.motions for r in range(protocol.repetitions)):
        amp = float(np.clip(1.0 + amp_bias + normal(protocol.amplitude_jitter), *AMPLITUDE_RANGE))
        speed = float(np.clip(1.0 + speed_bias + normal(protocol.speed_jitter), *SPEED_RANGE))
        pos = wrist_pos + normal(protocol.trial_wrist_pos_sd_m, 3)
        rpy = wrist_rpy + normal(np.deg2rad(protocol.trial_wrist_rot_sd_deg), 3)
        trials.append(
            TrialPlan(k, motion, rep, np.nan, amp, speed, tuple(map(float, pos)), tuple(map(float, rpy)))
        )
    # Drawn after everything else, so the draws above do not depend on these.
    body = float(rng.uniform(*BODY_DISTANCE_RANGE))
    cam_pos = tuple(map(float, normal(protocol.camera_pos_sd_m, 3)))
    cam_rpy = tuple(map(float, normal(np.deg2rad(protocol.camera_rot_sd_deg), 3)))
    return SessionPlan(
        subject_id,
        length,
        skin,
        amp_bias,
        speed_bias,
        tuple(trials),
        body,
        cam_pos,
        cam_rpy,  # type: ignore[arg-type]
    )


def place_camera(hand: HandModel, plan: SessionPlan, camera: str = "kinect") -> None:
    """Move the scene's Kinect by the subject's ``camera_pos`` and turn it by ``camera_rpy``."""
    m = hand.model
    cam = m.camera(camera).id
    local = np.empty(4)
    mujoco.mju_euler2Quat(local, np.asarray(plan.camera_rpy, dtype=np.float64), "xyz")
    quat = np.empty(4)
    mujoco.mju_mulQuat(quat, m.cam_quat[cam].copy(), local)
    m.cam_pos[cam] = m.cam_pos[cam] + np.asarray(plan.camera_pos)
    m.cam_quat[cam] = quat


def wrist_pose(hand: HandModel, tp: TrialPlan) -> tuple[np.ndarray, np.ndarray]:
    """World pose of the palm frame for a trial: the scene's pose offset by the trial's wrist pose."""
    p0, q0 = hand.root_pose0
    local = np.empty(4)
    mujoco.mju_euler2Quat(local, np.asarray(tp.wrist_rpy, dtype=np.float64), "xyz")
    quat = np.empty(4)
    mujoco.mju_mulQuat(quat, q0, local)
    return p0 + np.asarray(tp.wrist_pos), quat


def perform(
    hand: HandModel,
    ik: FingertipIK,
    motion: int | str,
    amplitude: float = 1.0,
    speed: float = 1.0,
    anchors: object | None = None,
) -> TrialMotion:
    """Execute one primitive kinematically: one IK step per control tick from the rest posture."""
    prim = make_primitive(motion, anchors if anchors is not None else hand, amplitude, speed)
    t, targets, obj = sample(prim, 1.0 / ik.dt)
    ik.reset()
    q = np.empty((len(t), len(CANONICAL_JOINTS)))
    err = np.empty((len(t), targets.shape[1]))
    for i in range(len(t)):
        res = ik.step(targets[i])
        q[i] = res.q[hand.qpos_adr]
        err[i] = res.error
    return TrialMotion(prim, t, q, err, obj)


def pose_scene(
    hand: HandModel,
    q: np.ndarray,
    object_name: str,
    object_pose: np.ndarray | None,
    body_distance: float | None = None,
) -> None:
    """Set the hand to ``q`` and the trial's object to its palm-frame pose; park the other objects.

    With ``body_distance`` (m), the demonstrator's body follows the wrist (:func:`place_person`).
    """
    hand.set_q(q, forward=False)
    if body_distance is not None:
        mujoco.mj_kinematics(hand.model, hand.data)
        b = hand.root_body_id
        place_person(
            hand.model,
            hand.data,
            hand.data.xpos[b],
            hand.data.xmat[b].reshape(3, 3),
            body_distance,
            hand.hand_length,
        )
    if object_pose is None:
        park_objects(hand.model, hand.data)
    else:
        park_objects(hand.model, hand.data, except_=object_name)
        mujoco.mj_kinematics(hand.model, hand.data)
        p, r = hand.palm_pose()
        palm_quat = np.empty(4)
        mujoco.mju_mat2Quat(palm_quat, r.ravel())
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, palm_quat, object_pose[3:])
        place_object(hand.model, hand.data, object_name, p + r @ object_pose[:3], quat)
    mujoco.mj_forward(hand.model, hand.data)


def _frame_times(protocol: Protocol, duration: float) -> np.ndarray:
    if protocol.frames == "key":
        k = protocol.key_frames
        return duration * (np.arange(1, k + 1) / (k + 1))
    return np.arange(0.0, duration, 1.0 / protocol.fps)


def simulate_session(
    protocol: Protocol, subject_id: int, seed: int, frame_sink: FrameSink | None = None
) -> Recording:
    """Simulate one subject's whole session and return it as a validated :class:`Recording`.

    Args:
        frame_sink: called with every frame's crop and ground truth (see :data:`FrameSink`), in
            order; ``None`` computes no ground truth. The sensor noise and the recording do not depend
            on it.
    """
    rngs = _rngs(seed, subject_id)
    plan = plan_session(protocol, subject_id, seed)
    subject = SubjectModel.sample(subject_id, seed, protocol.difficulty)
    hand = HandModel(plan.hand_length, skin_rgb=plan.skin_rgb)
    place_camera(hand, plan)
    ik = FingertipIK(hand.model, dt=1.0 / protocol.control_hz)
    anchors = hand_anchors(hand)
    rate = protocol.control_hz
    rest = hand.rest_q()

    performed: list[tuple[TrialPlan, int, TrialMotion]] = []
    tick = round(protocol.lead_in_s * rate)
    for tp in plan.trials:
        motion = perform(hand, ik, tp.motion, tp.amplitude, tp.speed, anchors)
        performed.append((dataclasses.replace(tp, start_s=tick / rate), tick, motion))
        tick += len(motion.t) + round(protocol.rest_s * rate)
    q_all = np.tile(rest, (tick, 1))
    for _, start, motion in performed:
        q_all[start : start + len(motion.t)] = motion.q

    emg = synthesize_emg(q_all, CANONICAL_JOINTS, rate, subject, rng=rngs["emg"], fs=protocol.emg_fs)
    n = emg.counts.shape[0]
    per_tick = protocol.emg_fs / rate
    starts = np.array([round(s * per_tick) for _, s, _ in performed])
    stops = np.array([round((s + len(m.t)) * per_tick) for _, s, m in performed])
    label = np.full(n, REST_LABEL, np.int16)
    trial_idx = np.full(n, -1, np.int16)
    for k, ((tp, _, _), a, b) in enumerate(zip(performed, starts, stops, strict=True)):
        label[a:b] = tp.motion
        trial_idx[a:b] = k

    camera = KinectCamera(hand.model, rng=rngs["kinect"])
    truth_model = HandTruthModel(hand.model) if frame_sink is not None else None
    depth, rgb, frame_t, frame_trial, origin = [], [], [], [], []
    try:
        for k, (tp, start, motion) in enumerate(performed):
            obj_name = get_motion(tp.motion).object
            hand.set_root_pose(*wrist_pose(hand, tp))
            for j, ft in enumerate(_frame_times(protocol, motion.primitive.duration)):
                x = ft * rate
                i = min(int(x), len(motion.t) - 2)
                w = x - i
                q = (1 - w) * motion.q[i] + w * motion.q[i + 1]
                pose = motion.primitive.object_pose(np.array([ft]))
                pose_scene(hand, q, obj_name, None if pose is None else pose[0], plan.body_distance)
                crop = camera.render_crop(hand.data, size=protocol.crop_size, rgb=protocol.store_rgb)
                if truth_model is not None and frame_sink is not None:
                    frame_sink(k, j, crop, truth_model.frame_truth(camera, hand.data, crop))
                depth.append(crop.depth_mm)
                if protocol.store_rgb:
                    rgb.append(crop.rgb)
                frame_t.append(start / rate + ft)
                frame_trial.append(k)
                origin.append(crop.origin)
    finally:
        camera.close()
        hand.set_root_pose()

    err = np.concatenate([m.tip_error for _, _, m in performed])
    attrs = {
        "generator": "teleop.generate.demonstrator",
        "generator_version": __version__,
        "seed": int(seed),
        "protocol": protocol.to_dict(),
        "subject_model": subject.to_dict(),
        "hand_length_m": plan.hand_length,
        "skin_rgb": list(plan.skin_rgb),
        "trial_amplitude": [tp.amplitude for tp, _, _ in performed],
        "trial_speed": [tp.speed for tp, _, _ in performed],
        "style_bias": [plan.amplitude_bias, plan.speed_bias],
        "trial_wrist_pos_m": [list(tp.wrist_pos) for tp, _, _ in performed],
        "trial_wrist_rpy_rad": [list(tp.wrist_rpy) for tp, _, _ in performed],
        "body_distance_m": plan.body_distance,
        "camera_offset_m": list(plan.camera_pos),
        "camera_offset_rpy_rad": list(plan.camera_rpy),
        "ik_tip_error_rms_m": float(np.sqrt(np.mean(err**2))),
        "ik_tip_error_max_m": float(err.max()),
    }
    return Recording(
        subject_id=subject_id,
        fs=protocol.emg_fs,
        emg=emg.counts,
        scale_uV=emg.scale_uV,
        emg_label=label,
        emg_trial=trial_idx,
        trials=make_trials(
            starts, stops, [tp.motion for tp, _, _ in performed], [tp.repetition for tp, _, _ in performed]
        ),
        depth=np.stack(depth) if depth else None,
        rgb=np.stack(rgb) if rgb else None,
        frame_t=np.asarray(frame_t, np.float64),
        frame_trial=np.asarray(frame_trial, np.int16),
        crop_origin=np.asarray(origin, np.int32).reshape(-1, 2),
        intrinsics=camera.intrinsics,
        joints=q_all.astype(np.float32),
        joint_names=CANONICAL_JOINTS,
        joints_fs=rate,
        attrs=attrs,
    )
