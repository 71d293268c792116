"""The projector shadow falls on the right of a foreground object in mirrored frames, as in real ones.

A Kinect v1's projector sits 7.5 cm on the IR camera's right (+x), so in the sensor's own image the
shadow of a near object lies on its left; OpenNI delivers the frames mirrored, where the real frames
show it on the right. A box 0.8 m from the camera before a wall 1.6 m away casts a band of about
f·b (1/0.8 − 1/1.6) = 27 px.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from him.depth.camera import KINECT_V1
from teleop.sim.kinect import KinectCamera

SCENE = f"""
<mujoco>
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <geom name="wall" type="box" size="2 2 0.01" pos="0 0 -1.6"/>
    <geom name="box" type="box" size="0.06 0.06 0.02" pos="0 0 -0.8"/>
    <camera name="kinect" pos="0 0 0" fovy="{KINECT_V1.fovy_deg}"/>
  </worldbody>
</mujoco>
"""
SHADOW_PX = 580.0 * 0.075 * (1 / 0.8 - 1 / 1.6)


@pytest.fixture(scope="module")
def box_scene() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _shadow_sides(depth_mm: np.ndarray) -> tuple[float, float]:
    """Fraction of no-reading pixels in the band of the predicted shadow width left and right of the box,
    over the rows the box covers (the box: readings nearer than 1.2 m)."""
    near = (depth_mm > 0) & (depth_mm < 1200)
    rows = np.flatnonzero(near.any(axis=1))
    rows = rows[len(rows) // 4 : -len(rows) // 4]  # the middle half: clear of the corners
    band = round(SHADOW_PX * 0.6)
    left, right = [], []
    for v in rows:
        cols = np.flatnonzero(near[v])
        lo, hi = cols.min(), cols.max()
        left.append(np.mean(depth_mm[v, lo - band : lo] == 0))
        right.append(np.mean(depth_mm[v, hi + 1 : hi + 1 + band] == 0))
    return float(np.mean(left)), float(np.mean(right))


@pytest.mark.parametrize(("mirror", "side"), [(True, "right"), (False, "left")])
def test_projector_shadow_side_of_a_foreground_object(box_scene, mirror, side):
    model, data = box_scene
    with KinectCamera(model, rng=5, mirror=mirror) as cam:
        full = cam.render(data, rgb=False).depth_mm
        crop = cam.render_crop(data, center_world=[0.0, 0.0, -0.8], size=200, rgb=False).depth_mm
    for depth_mm in (full, crop):
        left, right = _shadow_sides(depth_mm)
        shadowed, lit = (right, left) if side == "right" else (left, right)
        assert shadowed > 0.9, (left, right)
        assert lit < 0.05, (left, right)
        # The band ends near the parallax prediction: the wall reads again beyond it.
        near = (depth_mm > 0) & (depth_mm < 1200)
        v = int(np.median(np.flatnonzero(near.any(axis=1))))
        cols = np.flatnonzero(near[v])
        edge = cols.max() + 1 if side == "right" else cols.min() - 1
        step = 1 if side == "right" else -1
        run = 0
        while depth_mm[v, edge + step * run] == 0:
            run += 1
        assert run == pytest.approx(SHADOW_PX, abs=6)
