"""TaskRenderer: colour and Kinect-like depth frames of a task's camera, headless."""

from __future__ import annotations

import types

import mujoco
import numpy as np
import pytest

import sim_assets
import teleop  # noqa: F401  (MUJOCO_GL)
from him.errors import HimError, InvalidInputError
from teleop.envs.rendering import TaskRenderer


def _scene_task() -> types.SimpleNamespace:
    """The desk scene at rest as a stand-in task (model, data, camera): the palm 0.886 m from the camera."""
    model = mujoco.MjModel.from_xml_path(str(sim_assets.SCENE_XML))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("rest").id)
    mujoco.mj_forward(model, data)
    return types.SimpleNamespace(model=model, data=data, camera="kinect")


@pytest.fixture(scope="module")
def task():
    return _scene_task()


def test_rgb_and_depth_frames_have_the_documented_shapes_and_units(task):
    with TaskRenderer(task, 160, 120, view_depth_m=None, rng=0) as r:
        rgb, depth = r.rgb(), r.depth()
    assert rgb.shape == (120, 160, 3) and rgb.dtype == np.uint8
    assert depth.shape == (120, 160) and depth.dtype == np.uint16
    assert rgb.std() > 5  # not a blank image
    # The hand at the image centre is about 0.89 m away; the back wall 2.5 m; nothing beyond 4 m.
    centre = depth[55:65, 75:85]
    assert np.median(centre[centre > 0]) == pytest.approx(886, abs=80)
    assert depth.max() <= 4000 and (depth > 0).mean() > 0.5


def test_the_camera_is_moved_back_so_that_a_manipulation_task_is_within_the_kinect_range():
    from teleop.manip import ManipulationTask

    task = ManipulationTask("robot", "rotary_step")
    task.reset(None)
    with TaskRenderer(task, 160, 120, view_depth_m=None, noise=None) as close:
        near = close.depth()
    with TaskRenderer(task, 160, 120, noise=None) as r, TaskRenderer(task, 160, 120, rng=0) as kinect:
        ideal, sensed = r.depth(), kinect.depth()
        centre = r.data.xpos[1:].mean(axis=0)
        cam = r.data.cam_xpos[r.camera_id]
        forward = -r.data.cam_xmat[r.camera_id].reshape(3, 3)[:, 2]
    assert float((centre - cam) @ forward) == pytest.approx(0.7, abs=1e-9)
    hand = (ideal > 0) & (ideal < 0.9 * ideal.max())  # nearer than the backdrop
    assert hand.mean() > 0.03 and 0.4 < np.median(ideal[hand]) / 1000 < 0.9
    assert (sensed[hand] > 0).mean() > 0.8  # the Kinect reads the hand: it lies beyond its 0.4 m
    assert near.min() < 400  # the task's own camera is closer than the Kinect's range


def test_depth_is_reproducible_under_a_seed_and_noisy_unlike_the_ideal_sensor(task):
    a = TaskRenderer(task, 160, 120, rng=3)
    b = TaskRenderer(task, 160, 120, rng=3)
    ideal = TaskRenderer(task, 160, 120, noise=None)
    try:
        da, db, di = a.depth(), b.depth(), ideal.depth()
        assert np.array_equal(da, db)
        assert not np.array_equal(da, a.depth())  # new noise each frame
        a.seed(3)
        assert np.array_equal(a.depth(), da)  # reseeding restarts the noise
        both = (da > 0) & (di > 0)
        assert np.median(np.abs(da[both].astype(int) - di[both].astype(int))) < 30  # mm
    finally:
        for r in (a, b, ideal):
            r.close()


def test_rendering_does_not_change_the_simulation(task):
    before = task.data.qpos.copy(), task.data.qvel.copy(), task.data.time
    with TaskRenderer(task, 64, 48) as r:
        r.rgb()
        r.depth()
    assert np.array_equal(task.data.qpos, before[0]) and np.array_equal(task.data.qvel, before[1])
    assert task.data.time == before[2]


def test_a_frame_larger_than_the_offscreen_buffer_is_rendered(task):
    with TaskRenderer(task, 800, 600) as r:
        assert r.depth().shape == (600, 800)


def test_no_context_is_created_before_the_first_frame_and_closing_is_final(task):
    r = TaskRenderer(task)
    assert r._camera is None
    r.close()
    r.close()  # idempotent
    with pytest.raises(HimError, match="closed"):
        r.rgb()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"width": 8}, "width must be an integer number of pixels in 16–4096, got 8"),
        ({"height": 240.0}, "height must be an integer number of pixels"),
        ({"width": True}, "width must be an integer"),
        ({"noise": "kinect"}, "noise must be a KinectV1Params or None, got str"),
        ({"rng": -1}, "rng must be None, a non-negative int seed"),
        ({"view_depth_m": 0.0}, "view_depth_m"),
    ],
)
def test_bad_arguments_are_refused(task, kwargs, message):
    with pytest.raises(InvalidInputError, match=message):
        TaskRenderer(task, **kwargs)


def test_a_task_without_a_model_or_with_an_unknown_camera_is_refused(task):
    with pytest.raises(InvalidInputError, match=r"task must be a ManipulationTask .*got int"):
        TaskRenderer(3)
    other = types.SimpleNamespace(model=task.model, data=task.data, camera="overhead")
    with pytest.raises(
        InvalidInputError, match="camera 'overhead' is not in its model; the model has: 'kinect'"
    ):
        TaskRenderer(other)
