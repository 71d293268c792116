"""The synthetic Kinect of teleop.sim.kinect rendering the desk scene of sim_assets/scene.xml."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest
from scipy import ndimage

import sim_assets
from him.depth.camera import KINECT_V1, CameraIntrinsics
from him.depth.color import SKIN_CR_RANGE, rgb_to_cr
from him.depth.noise import KinectV1Params
from him.errors import HimError, InvalidInputError
from teleop.sim.kinect import KinectCamera
from teleop.sim.scene import OBJECT_NAMES, park_objects, place_object

TIPS = ("thumb_tip", "index_tip", "middle_tip", "ring_tip", "little_tip")
LO, HI = SKIN_CR_RANGE


def _scene(keyframe: bool = True) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(sim_assets.SCENE_XML))
    data = mujoco.MjData(model)
    if keyframe:
        mujoco.mj_resetDataKeyframe(model, data, model.key("rest").id)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.fixture(scope="module")
def rig():
    model, data = _scene()
    with KinectCamera(model, rng=0, mirror=False) as cam:  # the frames in project()'s image coordinates
        yield model, data, cam


@pytest.fixture()
def fresh(rig):
    """The module's rig with every object parked and the rest posture, restored after the test."""
    model, data, cam = rig
    mujoco.mj_resetDataKeyframe(model, data, model.key("rest").id)
    park_objects(model, data)
    mujoco.mj_forward(model, data)
    yield model, data, cam
    park_objects(model, data)
    mujoco.mj_resetDataKeyframe(model, data, model.key("rest").id)
    mujoco.mj_forward(model, data)


def _hand_geoms(model: mujoco.MjModel) -> np.ndarray:
    root = model.body("hand_root").id
    ids = [g for g in range(model.ngeom) if model.body_rootid[model.geom_bodyid[g]] == root]
    return np.array(ids)


def test_frame_layout_and_camera_matches_kinect_v1(fresh) -> None:
    _, data, cam = fresh
    assert cam.intrinsics == KINECT_V1
    assert cam.near_m <= 0.4 and cam.far_m >= 4.0
    frame = cam.render(data)
    assert frame.rgb.shape == (480, 640, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth_ideal.shape == (480, 640) and frame.depth_ideal.dtype == np.float32
    assert frame.depth_mm.shape == (480, 640) and frame.depth_mm.dtype == np.uint16
    assert cam.render(data, rgb=False).rgb is None
    # The model's static pose of a world-fixed camera equals the simulated one.
    for a, b in zip(cam.pose(), cam.pose(data), strict=True):
        assert a == pytest.approx(b, abs=1e-9)
    # The CV frame: +z along the view (world +y here), +y down (world -z).
    _, rot = cam.pose(data)
    assert rot[:, 2] == pytest.approx([0, 1, 0], abs=1e-9)
    assert rot[:, 1] == pytest.approx([0, 0, -1], abs=1e-9)


def test_depth_at_projected_points_equals_the_true_depth(fresh) -> None:
    model, data, cam = fresh
    centre = np.array([0.1, -0.3, 0.2])
    place_object(model, data, "ball", centre)
    mujoco.mj_forward(model, data)
    frame = cam.render(data)
    u, v = cam.project(centre, data)
    pc = cam.to_camera_frame(centre, data)
    r = model.geom("ball").size[0]
    dist = np.linalg.norm(pc)
    expected = (dist - r) * pc[2] / dist  # the sphere's nearest point on the ray through its centre
    row, col = round(v), round(u)
    assert frame.depth_ideal[row, col] == pytest.approx(expected, abs=1e-3)
    assert cam.render_segmentation(data)[row, col] == model.geom("ball").id
    assert abs(np.median(frame.depth_mm[row - 1 : row + 2, col - 1 : col + 2]) - 1000 * expected) < 6
    # The palm: the site lies 0.8 mm inside the palm's face; the sensor reads it within a few mm.
    palm = data.site("palm_center").xpos
    z_palm = cam.to_camera_frame(palm, data)[2]
    u, v = cam.project(palm, data)
    row, col = round(v), round(u)
    assert frame.depth_ideal[row, col] == pytest.approx(z_palm, abs=3e-3)
    window = frame.depth_mm[row - 2 : row + 3, col - 2 : col + 3].astype(float)
    assert np.all(window > 0)
    assert abs(np.median(window) - 1000 * z_palm) < 5


def test_points_behind_the_camera_project_to_nan(fresh) -> None:
    _, data, cam = fresh
    uv = cam.project([[0.0, -2.0, 0.16], [0.0, 0.0, 0.16]], data)
    assert np.all(np.isnan(uv[0])) and np.all(np.isfinite(uv[1]))
    assert uv[1] == pytest.approx([KINECT_V1.cx, KINECT_V1.cy], abs=1e-6)


def test_pixels_without_a_surface_read_no_depth(fresh) -> None:
    model, data, cam = fresh
    wall = model.geom("wall").id
    # The demonstrator's body behind the hand (mocap bodies "person*"), when the scene has one, goes too.
    person = [model.body_mocapid[b] for b in range(model.nbody) if model.body(b).name.startswith("person")]
    person = [i for i in person if i >= 0]
    saved = model.geom_pos[wall].copy(), data.mocap_pos.copy()
    model.geom_pos[wall] = [0.0, 50.0, 0.0]  # beyond the far plane: the upper image sees nothing
    data.mocap_pos[person] += [0.0, 50.0, 0.0]
    try:
        mujoco.mj_forward(model, data)
        frame = cam.render(data, rgb=False)
    finally:
        model.geom_pos[wall], data.mocap_pos[:] = saved
        mujoco.mj_forward(model, data)
    empty = np.isnan(frame.depth_ideal)
    assert empty[:100].all()  # above the hand, up to the top edge
    assert 0.2 < empty.mean() < 0.9
    assert np.all(frame.depth_ideal[~empty] < cam.far_m)
    # The sensor's lateral noise reads up to 5 px away (0.8 px σ): further from a surface, all zero.
    far_from_surface = ndimage.binary_erosion(empty, np.ones((11, 11), bool), border_value=1)
    assert far_from_surface.mean() > 0.2
    assert np.all(frame.depth_mm[far_from_surface] == 0)
    assert np.mean(frame.depth_mm[empty] == 0) > 0.97


def test_frames_are_deterministic_for_a_seed() -> None:
    model, data = _scene()
    with KinectCamera(model, rng=7) as a, KinectCamera(model, rng=np.random.default_rng(7)) as b:
        fa, fb = a.render(data, rgb=False), b.render(data, rgb=False)
        assert np.array_equal(fa.depth_mm, fb.depth_mm)
        assert np.array_equal(a.render_crop(data).depth_mm, b.render_crop(data).depth_mm)
        again = a.render(data, rgb=False)
    assert np.array_equal(again.depth_ideal, fa.depth_ideal)  # rendering itself is exact
    assert not np.array_equal(again.depth_mm, fa.depth_mm)  # the sensor noise is drawn per frame
    with KinectCamera(model, noise=None) as ideal:
        f = ideal.render(data, rgb=False)
    expected = np.rint(np.nan_to_num(f.depth_ideal, nan=0.0) * 1000)
    assert np.array_equal(f.depth_mm, expected.astype(np.uint16))


def test_parked_objects_are_out_of_view_and_placed_ones_appear(fresh) -> None:
    model, data, cam = fresh
    object_bodies = [model.body(n).id for n in OBJECT_NAMES]
    object_geoms = np.flatnonzero(np.isin(model.geom_bodyid, object_bodies))
    seg = cam.render_segmentation(data)
    assert not np.isin(seg, object_geoms).any()
    assert np.isin(seg, _hand_geoms(model)).sum() > 2000  # the hand is there
    place_object(model, data, "pen", data.site("palm_center").xpos + np.array([0.03, -0.05, 0.0]))
    mujoco.mj_forward(model, data)
    assert (cam.render_segmentation(data) == model.geom("pen").id).sum() > 100


def test_skin_is_inside_the_cr_range_and_desk_and_wall_are_outside(fresh) -> None:
    model, data, cam = fresh
    rgb = cam.render(data).rgb
    seg = cam.render_segmentation(data)
    cr = rgb_to_cr(rgb)
    hand = np.isin(seg, _hand_geoms(model))
    assert LO <= np.median(cr[hand]) <= HI
    assert np.mean((cr[hand] >= LO) & (cr[hand] <= HI)) > 0.98
    # The palm region around the projected palm centre (the crop's "red centre point").
    u, v = cam.project(data.site("palm_center").xpos, data)
    palm = cr[round(v) - 5 : round(v) + 6, round(u) - 5 : round(u) + 6]
    assert LO <= np.median(palm) <= HI
    for name in ("desk", "wall"):
        pix = cr[seg == model.geom(name).id]
        assert pix.size > 10_000
        assert np.mean((pix >= LO) & (pix <= HI)) < 0.01, name


def test_objects_have_non_skin_colours(fresh) -> None:
    model, data, cam = fresh
    palm = data.site("palm_center").xpos
    for i, name in enumerate(OBJECT_NAMES):  # a row in front of the hand, 0.6 m from the camera
        place_object(model, data, name, [palm[0] - 0.16 + 0.04 * i, -0.3, palm[2]])
    mujoco.mj_forward(model, data)
    cr = rgb_to_cr(cam.render(data).rgb)
    seg = cam.render_segmentation(data)
    for name in OBJECT_NAMES:
        pix = cr[seg == model.geom(name).id]
        assert pix.size >= 20, name
        assert not LO <= np.median(pix) <= HI, (name, np.median(pix))


@pytest.mark.parametrize("pose", ["rest", "extended"])
def test_palm_centre_crop_contains_the_whole_hand(rig, pose) -> None:
    model, data, cam = rig
    if pose == "extended":
        data.qpos[:] = 0.0
        mujoco.mj_forward(model, data)
    try:
        crop = cam.render_crop(data)
        seg = cam.render_segmentation(data)
        full = cam.render(data, rgb=False)
    finally:
        mujoco.mj_resetDataKeyframe(model, data, model.key("rest").id)
        mujoco.mj_forward(model, data)
    assert crop.rgb.shape == (200, 200, 3) and crop.depth_mm.shape == (200, 200)
    assert crop.depth_mm.dtype == np.uint16
    r0, c0 = crop.origin
    assert crop.intrinsics == KINECT_V1.cropped(crop.origin, (200, 200))
    u, v = crop.center_uv
    assert (r0 + 100, c0 + 100) == (round(v), round(u))
    tips = cam.project(np.array([data.site(n).xpos for n in TIPS]), data)
    assert np.all((tips[:, 0] >= c0) & (tips[:, 0] < c0 + 200) & (tips[:, 1] >= r0) & (tips[:, 1] < r0 + 200))
    # Every hand pixel but the forearm stub lies inside the crop, at least 2 px from its edge.
    hand = np.isin(seg, _hand_geoms(model)) & (seg != model.geom("forearm").id)
    rows, cols = np.nonzero(hand)
    assert rows.min() >= r0 + 2 and rows.max() < r0 + 198
    assert cols.min() >= c0 + 2 and cols.max() < c0 + 198
    # The crop is the full frame's ideal depth, cut out.
    assert np.array_equal(crop.depth_ideal, full.depth_ideal[r0 : r0 + 200, c0 : c0 + 200], equal_nan=True)
    # The sensor reads the hand: all but its frayed edges (lateral noise) have depth.
    in_crop = hand[r0 : r0 + 200, c0 : c0 + 200]
    core = ndimage.binary_erosion(in_crop, np.ones((5, 5), bool))
    assert np.mean(crop.depth_mm[core] > 0) > 0.99
    read = core & (crop.depth_mm > 0)
    assert np.median(np.abs(crop.depth_mm[read] - 1000.0 * crop.depth_ideal[read])) < 4


@pytest.mark.parametrize("hand_length", [0.17, 0.21])
def test_fingertips_of_small_and_large_hands_stay_in_the_crop(hand_length) -> None:
    from teleop.sim.hand import HandModel

    hand = HandModel(hand_length)
    hand.data.qpos[:] = 0.0  # fingers extended: the tallest hand
    mujoco.mj_forward(hand.model, hand.data)
    with KinectCamera(hand.model, noise=None) as cam:
        u, v = cam.project(hand.data.site("palm_center").xpos, hand.data)
        tips = cam.project(np.array([hand.data.site(n).xpos for n in TIPS]), hand.data)
    assert np.all(np.abs(tips - [round(u), round(v)]) < 99)


def test_crop_beyond_the_image_border_is_no_reading(fresh) -> None:
    _, data, cam = fresh
    crop = cam.render_crop(data, center_world=[-0.55, -0.1, 0.3], rgb=True)
    c0 = crop.origin[1]
    assert c0 < 0
    outside = slice(0, -c0)
    assert np.all(crop.depth_mm[:, outside] == 0)
    assert np.all(np.isnan(crop.depth_ideal[:, outside]))
    assert np.all(crop.rgb[:, outside] == 0)
    assert np.mean(crop.depth_mm[:, -c0:] > 0) > 0.9  # the wall


def test_invalid_cameras_are_refused_with_what_is_allowed() -> None:
    model, _ = _scene(keyframe=False)
    with pytest.raises(InvalidInputError, match=r"unknown camera 'webcam'; the model's cameras are: kinect"):
        KinectCamera(model, camera="webcam")
    with pytest.raises(InvalidInputError, match=r"unknown camera 3; the model's cameras are: kinect"):
        KinectCamera(model, camera=3)
    wide = CameraIntrinsics.from_fovy(640, 480, 58.0)
    with pytest.raises(InvalidInputError, match=r"has fovy = 44\.9590°, the intrinsics need 58\.0000°"):
        KinectCamera(model, intrinsics=wide)
    with pytest.raises(InvalidInputError, match=r"square pixels; got fx = 580\.0 and fy = 590\.0"):
        KinectCamera(model, intrinsics=CameraIntrinsics(640, 480, 580.0, 590.0, 319.5, 239.5))
    with pytest.raises(InvalidInputError, match=r"centred principal point \(319\.5, 239\.5\)"):
        KinectCamera(model, intrinsics=CameraIntrinsics(640, 480, 580.0, 580.0, 310.0, 239.5))
    big = CameraIntrinsics(1280, 960, 1160.0, 1160.0, 639.5, 479.5)
    with pytest.raises(
        InvalidInputError, match=r"1280×960 px do not fit the model's offscreen buffer 640×480"
    ):
        KinectCamera(model, intrinsics=big)
    with pytest.raises(InvalidInputError, match=r"noise must be a KinectV1Params or None, got dict"):
        KinectCamera(model, noise={"baseline_m": 0.075})
    model.cam_projection[0] = mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC
    with pytest.raises(InvalidInputError, match=r"orthographic; a Kinect needs a perspective camera"):
        KinectCamera(model)
    model.cam_projection[0] = mujoco.mjtProjection.mjPROJ_PERSPECTIVE
    model.cam_sensorsize[0] = [0.004, 0.003]
    with pytest.raises(InvalidInputError, match=r"defined by sensorsize/focal; define it by fovy"):
        KinectCamera(model)


def test_crop_arguments_are_checked() -> None:
    spec = mujoco.MjSpec.from_file(str(sim_assets.OBJECTS_XML))  # no hand, so no palm_center site
    spec.worldbody.add_camera(name="kinect", pos=[0, -0.9, 0.16], quat=[0.7071068, 0.7071068, 0, 0])
    spec.cameras[0].fovy = KINECT_V1.fovy_deg
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with KinectCamera(model, noise=KinectV1Params(lateral_sigma_px=0.0), rng=1) as cam:
        with pytest.raises(InvalidInputError, match=r"no site 'palm_center'; pass center_world"):
            cam.render_crop(data)
        with pytest.raises(InvalidInputError, match=r"center_world must be 3 finite numbers"):
            cam.render_crop(data, center_world=[0.0, np.inf, 0.0])
        with pytest.raises(InvalidInputError, match=r"is behind the camera"):
            cam.render_crop(data, center_world=[0.0, -2.0, 0.16])
        with pytest.raises(InvalidInputError, match=r"crop size must be a positive integer, got 0"):
            cam.render_crop(data, center_world=[0.0, 0.0, 0.16], size=0)
        with pytest.raises(InvalidInputError, match=r"points must have shape \(\.\.\., 3\)"):
            cam.project([1.0, 2.0], data)
        assert cam.render_crop(data, center_world=[0.0, 0.0, 0.16], size=64).depth_mm.shape == (64, 64)


def test_closed_camera_refuses_to_render() -> None:
    model, data = _scene(keyframe=False)
    cam = KinectCamera(model, noise=None)
    with cam:
        cam.render(data, rgb=False)
    with pytest.raises(HimError, match=r"the KinectCamera is closed"):
        cam.render(data)
    with pytest.raises(HimError, match=r"the KinectCamera is closed"):
        cam.render_segmentation(data)
    cam.close()  # closing twice is harmless
