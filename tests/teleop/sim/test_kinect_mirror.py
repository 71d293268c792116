"""KinectCamera delivers mirrored frames by default, as OpenNI does."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

import sim_assets
from him.errors import InvalidInputError
from teleop.sim.kinect import KinectCamera, mirror_image, mirror_uv


def test_mirror_flips_depth_and_colour_alike_and_crops_around_the_mirrored_centre():
    model = mujoco.MjModel.from_xml_path(str(sim_assets.SCENE_XML))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("rest").id)
    mujoco.mj_forward(model, data)
    with KinectCamera(model, rng=4) as m, KinectCamera(model, rng=4, mirror=False) as p:
        assert m.mirror and not p.mirror
        fm, fp = m.render(data), p.render(data)
        assert np.array_equal(fm.depth_mm, mirror_image(fp.depth_mm))
        assert np.array_equal(fm.rgb, mirror_image(fp.rgb))
        assert np.array_equal(fm.depth_ideal, mirror_image(fp.depth_ideal), equal_nan=True)
        cm, cp = m.render_crop(data), p.render_crop(data)
        assert np.array_equal(cm.depth_mm, mirror_image(cp.depth_mm))
        w = m.intrinsics.width
        assert cm.center_uv[0] == pytest.approx(w - 1 - cp.center_uv[0])
        assert cm.origin == (cp.origin[0], w - cp.origin[1] - 200)
        r0, c0 = cm.origin
        assert np.array_equal(cm.depth_ideal, fm.depth_ideal[r0 : r0 + 200, c0 : c0 + 200], equal_nan=True)
        uv = mirror_uv(p.project(data.site("palm_center").xpos, data), w)
        assert uv == pytest.approx(cm.center_uv)
    with pytest.raises(InvalidInputError, match=r"mirror must be True or False, got 'yes'"):
        KinectCamera(model, mirror="yes")
    with pytest.raises(InvalidInputError, match=r"uv must have shape \(\.\.\., 2\)"):
        mirror_uv([1.0, 2.0, 3.0], 640)
