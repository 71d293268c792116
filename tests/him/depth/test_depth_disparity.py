"""The correlation-window model of the Kinect v1 (him.depth.disparity) and its parameters."""

from __future__ import annotations

import numpy as np
import pytest

from him.depth.camera import KINECT_V1
from him.depth.disparity import box_sum, correlated_noise, noise_margin, tent_sum, tent_sum_numpy
from him.depth.noise import KinectDepthSimulator, KinectV1Params, depth_step
from him.errors import InvalidInputError


def test_box_sum_counts_the_window_inside_the_image():
    x = np.random.default_rng(1).random((7, 9))
    b = box_sum(x, 3)
    assert b[3, 4] == pytest.approx(x[2:5, 3:6].sum())
    assert b[0, 0] == pytest.approx(x[:2, :2].sum())
    assert b[6, 8] == pytest.approx(x[5:, 7:].sum())


def test_noise_field_has_unit_variance_and_smooth_neighbours():
    k, e = 9, noise_margin(9)
    white = np.random.default_rng(0).standard_normal((40, 300 + 2 * e, 300 + 2 * e))
    f = np.stack([correlated_noise(w, k, np.empty((300, 300), np.float32)) for w in white])
    assert f.std() == pytest.approx(1.0, abs=0.03)
    assert np.std(f[:, :, 1:] - f[:, :, :-1]) < 0.5  # independent pixels: √2


@pytest.mark.parametrize("k", [3, 9, 15])
def test_compiled_tent_filter_equals_the_numpy_prefix_sums(k):
    e = noise_margin(k)
    white = np.random.default_rng(k).standard_normal((37 + 2 * e, 53 + 2 * e))
    ref = tent_sum_numpy(white, k)
    assert ref.shape == (37, 53)
    assert np.allclose(tent_sum(white, k), ref, rtol=0, atol=1e-9 * k**3)
    f32 = tent_sum(white.astype(np.float32), k)
    assert f32.dtype == np.float32 and np.allclose(f32, ref, rtol=0, atol=1e-5 * k**3)


def test_noise_field_of_float32_deviates_matches_float64():
    k, e = 9, noise_margin(9)
    white = np.random.default_rng(2).standard_normal((60 + 2 * e, 70 + 2 * e))
    a = correlated_noise(white, k, np.empty((60, 70), np.float32))
    b = correlated_noise(white.astype(np.float32), k, np.empty((60, 70), np.float32))
    assert np.abs(a - b).max() < 1e-5


def test_noise_field_refuses_deviates_of_the_wrong_shape():
    match = r"white has shape \(20, 20\); expected \(26, 26\) for a 9-px window"
    with pytest.raises(InvalidInputError, match=match):
        correlated_noise(np.zeros((20, 20), np.float32), 9, np.empty((10, 10), np.float32))


def test_frames_show_plateaus_and_keep_the_temporal_spread():
    cam = KINECT_V1.cropped((190, 270), (100, 100))
    z = np.full(cam.shape, 0.8, np.float32)
    sim = KinectDepthSimulator(cam)
    rng = np.random.default_rng(3)
    frames = np.stack([sim.measure_m(z, rng) for _ in range(20)]).astype(np.float64)
    c = frames[:, 1:-1, 1:-1]
    equal = (c == frames[:, :-2, 1:-1]) & (c == frames[:, 2:, 1:-1])
    equal &= (c == frames[:, 1:-1, :-2]) & (c == frames[:, 1:-1, 2:])
    assert equal.mean() > 0.2  # independent per-pixel noise: under 5 %
    levels = np.unique(frames)
    assert np.median(np.diff(levels)) == pytest.approx(float(depth_step(0.8, cam.fx)), rel=0.02)


def test_minority_pixels_of_a_window_read_nothing():
    cam = KINECT_V1.cropped((190, 270), (100, 100))
    z = np.full(cam.shape, 1.6, np.float32)
    z[40:60, 40:42] = 0.8  # a strip 2 px wide: the minority of every window over it
    z[20:40, 60:80] = 0.8  # a square: its straight edges stay
    out = KinectDepthSimulator(cam, KinectV1Params(projector_side="left"))(z, np.random.default_rng(0))
    assert not np.any((out[40:60, 40:42] > 0) & (out[40:60, 40:42] < 1200))
    assert np.all(out[24:36, 62:78] > 0) and np.all(out[24:36, 62:78] < 1000)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"window_px": 8}, r"window_px must be an odd integer from 3 to 31 pixels .*got 8"),
        ({"window_px": 1}, r"window_px must be an odd integer from 3 to 31 pixels .*got 1"),
        ({"window_px": 33}, r"window_px must be an odd integer from 3 to 31 pixels .*got 33"),
        ({"window_px": 9.0}, r"window_px must be an odd integer .*got 9.0"),
        ({"baseline_m": 0.0}, r"baseline_m must be finite and > 0, got 0.0"),
        ({"baseline_m": -0.075}, r"baseline_m must be finite and > 0, got -0.075"),
        ({"min_dot_fraction": 0.0}, r"min_dot_fraction must be in \(0, 1\], got 0.0"),
        ({"mixed_depth_ratio": 1.0}, r"mixed_depth_ratio must be in \(0, 1\), got 1.0"),
    ],
)
def test_out_of_range_sensor_parameters_are_refused(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        KinectV1Params(**kwargs)


def test_grazing_pixels_read_through_their_window_but_are_not_its_dots():
    from him.depth.disparity import window_keep

    h = w = 15
    reading = np.full((h, w), 1000.0, np.float32)
    disp = np.full((h, w), 50.0, np.float32)
    min_count = np.full((h, w), 0.5 * 9 * 9)  # windows wholly inside the image (rows and columns 4-10)
    grazing = np.zeros((h, w), bool)
    grazing[:, 7] = True  # a one-pixel grazing line across a plane: the sensor reads it from its window
    keep = window_keep(reading, disp, 9, min_count, 0.02, grazing=grazing)
    assert keep[4:11, 7].all()
    # a grazing band wider than half a window leaves its centre without enough dots
    grazing[:, 5:10] = True
    keep = window_keep(reading, disp, 9, min_count, 0.02, grazing=grazing)
    assert not keep[7, 7] and keep[7, 2]
    # without the mask, every reading pixel counts as a dot
    assert window_keep(reading, disp, 9, min_count, 0.02)[4:11, 4:11].all()
