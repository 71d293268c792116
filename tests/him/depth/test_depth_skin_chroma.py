"""The skin test of Eq. 16 rejects unsaturated pixels: black, grey and white have Cr = Cb = 128."""

from __future__ import annotations

import numpy as np
import pytest

from him.depth.camera import CameraIntrinsics
from him.depth.color import SKIN_CB_RANGE, SKIN_CR_RANGE, SKIN_MIN_CHROMA, rgb_to_ycbcr, skin_ycbcr
from him.depth.segment import SegmentationParams, segment_hand, skin_mask
from him.errors import InvalidInputError

K200 = CameraIntrinsics(200, 200, 580.0, 580.0, 99.5, 99.5)


@pytest.mark.parametrize("grey", [0, 1, 16, 64, 128, 200, 255])
def test_grey_is_inside_the_papers_cr_range_but_not_skin(grey: int) -> None:
    px = np.array([[grey, grey, grey]], np.uint8)
    _, cb, cr = rgb_to_ycbcr(px)[0]
    assert cb == pytest.approx(128.0, abs=1e-9) and cr == pytest.approx(128.0, abs=1e-9)
    assert SKIN_CR_RANGE[0] <= cr <= SKIN_CR_RANGE[1]  # the paper's test alone calls it skin
    assert not skin_ycbcr(px)[0]


@pytest.mark.parametrize(
    ("rgb", "skin"),
    [
        ((224, 172, 150), True),  # the tests' light skin
        ((194, 150, 130), True),  # Macbeth "light skin"
        ((115, 82, 68), True),  # Macbeth "dark skin"
        ((58, 41, 34), True),  # dark skin at half brightness: chroma 9.8
        ((141, 85, 36), True),  # brown skin
        ((150, 100, 200), False),  # purple: Cr 142.9 in the paper's range, Cb 164.5 bluish
        ((110, 120, 140), False),  # blue-grey desk, Cr 122.2
        ((3, 1, 2), False),  # near-black noise, chroma 1
        ((0, 0, 255), False),  # blue
    ],
)
def test_skin_ycbcr_on_known_colours(rgb: tuple[int, int, int], skin: bool) -> None:
    assert bool(skin_ycbcr(np.array(rgb, np.uint8))) is skin


def test_all_black_frame_has_no_skin_and_no_hand() -> None:
    black = np.zeros((200, 200, 3), np.uint8)
    assert not skin_mask(black).any()
    depth = np.full((200, 200), 1000, np.uint16)
    depth[60:140, 60:140] = 700
    r = segment_hand(depth, black, K200)
    assert not r.valid and "no skin pixels (Cr, Cb and chroma in range)" in r.reason


def test_noisy_dark_frame_has_no_skin() -> None:
    rng = np.random.default_rng(3)
    dark = np.clip(rng.normal(20, 3, (200, 200, 3)), 0, 255).astype(np.uint8)
    assert skin_ycbcr(dark).mean() < 1e-3
    assert not skin_mask(dark).any()  # the median filter removes what is left


def test_the_papers_test_alone_is_still_available() -> None:
    px = np.zeros((1, 1, 3), np.uint8)
    assert skin_mask(px, smoothing_px=1, cb_range=(0.0, 255.0), min_chroma=0.0)[0, 0]
    p = SegmentationParams(skin_cb_range=(0.0, 255.0), skin_min_chroma=0.0)
    assert p.skin_min_chroma == 0.0 and SKIN_CB_RANGE == (77.0, 127.0) and SKIN_MIN_CHROMA == 6.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cr_range": (188.0, 125.0)}, r"cr_range must be \(low, high\) with 0 <= low < high <= 255"),
        ({"cb_range": "wide"}, r"cb_range must be \(low, high\) numbers, got 'wide'"),
        ({"min_chroma": -1.0}, r"min_chroma must be a finite number in \[0, 128\], got -1.0"),
        ({"min_chroma": float("nan")}, r"min_chroma must be a finite number in \[0, 128\], got nan"),
    ],
)
def test_skin_ycbcr_argument_errors(kwargs: dict, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        skin_ycbcr(np.zeros((2, 2, 3), np.uint8), **kwargs)


def test_simulated_hand_skin_passes_the_stricter_test() -> None:
    # The desk scene as the synthetic Kinect renders it: the hand's lit skin material
    # (sim_assets/hands/human/right_hand.xml) must be skin, the desk and the wall not.
    import mujoco

    import sim_assets
    from teleop.sim.kinect import KinectCamera
    from teleop.sim.scene import park_objects

    model = mujoco.MjModel.from_xml_path(str(sim_assets.SCENE_XML))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("rest").id)
    park_objects(model, data)
    mujoco.mj_forward(model, data)
    with KinectCamera(model, rng=0, mirror=False) as cam:  # the segmentation is unmirrored
        rgb = cam.render(data).rgb
        seg = cam.render_segmentation(data)
    root = model.body("hand_root").id
    hand_geoms = [g for g in range(model.ngeom) if model.body_rootid[model.geom_bodyid[g]] == root]
    hand = np.isin(seg, hand_geoms)
    assert hand.sum() > 2000
    assert skin_ycbcr(rgb[hand]).mean() > 0.99  # all of it on this machine: chroma 8.3–32.5, Cb ≤ 123
    for name in ("desk", "wall"):
        assert skin_ycbcr(rgb[seg == model.geom(name).id]).mean() < 0.01, name
