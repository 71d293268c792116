"""Ground truth of the desk scene: part labels, 21 keypoints with visibility, the person behind the hand."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from him import InvalidInputError
from teleop.generate.demonstrator import pose_scene
from teleop.sim import HandModel, KinectCamera
from teleop.sim.ground_truth import FINGERS, KEYPOINT_NAMES, PART_IDS, HandTruthModel, mirror_truth
from teleop.sim.scene import place_person


@pytest.fixture(scope="module")
def rig():
    hand = HandModel()
    cam = KinectCamera(hand.model, noise=None, rng=0)
    yield hand, cam, HandTruthModel(hand.model)
    cam.close()


def _poses(hand: HandModel, n: int = 6) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    lo, hi = hand.joint_range.T
    return [hand.rest_q()] + [lo + (hi - lo) * rng.uniform(0.0, 0.7, lo.shape) for _ in range(n - 1)]


def test_visible_tips_lie_on_their_finger_label_and_the_body_is_behind_the_hand(rig) -> None:
    hand, cam, gt = rig
    assert len(KEYPOINT_NAMES) == 21 and KEYPOINT_NAMES[0] == "wrist" and KEYPOINT_NAMES[4] == "thumb_tip"
    seen = 0
    for q in _poses(hand):
        pose_scene(hand, q, "pen", None, 0.36)
        crop = cam.render_crop(hand.data, rgb=False)
        t = gt.frame_truth(cam, hand.data, crop)
        assert t.labels.shape == crop.depth_ideal.shape and t.labels.dtype == np.uint8
        for finger in FINGERS:
            k = KEYPOINT_NAMES.index(f"{finger}_tip")
            if t.visible[k]:
                u, v = np.floor(t.keypoints_uv[k] + 0.5).astype(int)
                assert t.labels[v, u] == PART_IDS[finger], finger
                seen += 1
        # 2-D keypoints are the projection of the 3-D ones with the crop's intrinsics
        assert np.allclose(t.intrinsics.project(t.keypoints_cam), t.keypoints_uv)
        # the person is 0.3–0.45 m behind the hand, the room behind that
        hand_z = np.nanmedian(t.depth_ideal[t.labels == PART_IDS["palm"]])
        body_z = np.nanmedian(t.depth_ideal[t.labels == PART_IDS["body"]])
        assert (t.labels == PART_IDS["body"]).mean() > 0.2
        assert 0.25 < body_z - hand_z < 0.6
    assert seen >= 20


def test_labels_follow_the_segmentation_and_the_ideal_depth_of_a_full_frame(rig) -> None:
    hand, cam, gt = rig
    pose_scene(hand, hand.rest_q(), "pen", None, 0.4)
    t = gt.frame_truth(cam, hand.data)
    counts = np.bincount(t.labels.ravel(), minlength=len(PART_IDS))
    assert all(counts[PART_IDS[p]] > 50 for p in ("body", "palm", *FINGERS))
    assert counts[PART_IDS["object"]] == 0  # parked under the desk
    assert t.origin == (0, 0) and t.depth_ideal.shape == (480, 640)
    assert np.isfinite(t.depth_ideal[t.labels == PART_IDS["palm"]]).all()
    assert t.visible[0] and t.visible.sum() >= 15  # the flat rest hand shows most of its joints
    pos, rot = cam.pose(hand.data)
    flip = np.array([-1.0, 1.0, 1.0]) if cam.mirror else 1.0  # delivered frames: x to the left
    assert np.allclose(t.camera_pos, pos) and np.allclose(t.camera_rot, rot * flip)


def test_mirror_truth_flips_images_and_keypoints_alike(rig) -> None:
    hand, cam, gt = rig
    pose_scene(hand, hand.rest_q(), "pen", None, 0.36)
    crop = cam.render_crop(hand.data, rgb=False)
    t = gt.frame_truth(cam, hand.data, crop)
    m = mirror_truth(t, cam.intrinsics.width)
    assert np.array_equal(m.labels, t.labels[:, ::-1])
    assert np.allclose(m.keypoints_uv[:, 0], t.intrinsics.width - 1 - t.keypoints_uv[:, 0])
    assert np.allclose(m.intrinsics.project(m.keypoints_cam), m.keypoints_uv)
    assert m.origin == (t.origin[0], 640 - t.origin[1] - 200)


def test_ground_truth_refuses_a_model_without_the_hand() -> None:
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body name='b'><geom size='.1'/></body></worldbody></mujoco>"
    )
    with pytest.raises(
        InvalidInputError, match=r"the model lacks the hand body\(ies\): hand_root, thumb_metacarpal"
    ):
        HandTruthModel(model)


@pytest.mark.parametrize("distance", [0.1, 0.8, float("nan")])
def test_place_person_refuses_a_body_distance_out_of_range(rig, distance) -> None:
    hand, _, _ = rig
    with pytest.raises(InvalidInputError, match=r"body_distance must be within 0.3–0.45 m, got"):
        place_person(hand.model, hand.data, [0, 0, 0.11], np.eye(3), distance)


def test_place_person_refuses_a_misshapen_wrist_pose(rig) -> None:
    hand, _, _ = rig
    with pytest.raises(
        InvalidInputError, match=r"wrist_pos must be 3 finite numbers.*shapes \(2,\) and \(3, 3\)"
    ):
        place_person(hand.model, hand.data, [0, 0], np.eye(3))
