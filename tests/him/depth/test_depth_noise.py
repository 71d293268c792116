"""Tests of the Kinect v1 depth sensor model (him.depth.noise, .shadow, .incidence)."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from him.depth import _kernels
from him.depth.camera import KINECT_V1, CameraIntrinsics
from him.depth.incidence import incidence_cos
from him.depth.noise import (
    KINECT_V1_PARAMS,
    KinectDepthSimulator,
    KinectV1Params,
    depth_step,
    quantize_depth,
    sigma_z,
    simulate_kinect_depth,
)
from him.depth.shadow import projector_shadow_mask
from him.errors import InvalidInputError

FB = 580.0 * 0.075  # f·b of the Kinect v1, px·m
NO_LATERAL = KinectV1Params(lateral_sigma_px=0.0)
HAVE_NUMBA = importlib.util.find_spec("numba") is not None
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")


@pytest.fixture(
    autouse=True, params=["numpy", pytest.param("numba", marks=needs_numba)], ids=lambda b: f"env-{b}"
)
def env_backend(request, monkeypatch):
    """Every test runs with each backend as the default (tests naming a backend override it)."""
    monkeypatch.setenv("HIM_DEPTH_BACKEND", request.param)
    return request.param


def _step_scene(z_near: float = 0.8, z_far: float = 1.6) -> np.ndarray:
    z = np.full(KINECT_V1.shape, z_far, np.float32)
    z[200:300, 300:400] = z_near
    return z


def test_sigma_z_hand_values():
    assert sigma_z(1.0) == pytest.approx(0.0012 + 0.0019 * 0.36)
    assert sigma_z(0.4) == pytest.approx(0.0012)
    # θ = π/4: θ²/(π/2 − θ)² = 1, so the angle term is 0.0001/√2.
    assert sigma_z(2.0, math.pi / 4) == pytest.approx(0.0012 + 0.0019 * 2.56 + 0.0001 / math.sqrt(2))
    assert sigma_z(1.0, math.radians(60)) == pytest.approx(0.001884 + 0.0004)


def test_depth_step_and_quantisation_hand_values():
    assert depth_step(1.0, 580.0) == pytest.approx(1 / 348)  # z²/(8 f b)
    assert depth_step(3.0, 580.0) == pytest.approx(9 / 348)
    # d = 43.5 px = 348 steps: already on the grid; 1.002 m → 347.3 steps → 347.
    assert quantize_depth(1.0, 580.0) == pytest.approx(1.0)
    assert quantize_depth(1.002, 580.0) == pytest.approx(43.5 / 43.375)
    with pytest.raises(InvalidInputError, match="focal_px must be finite and > 0"):
        depth_step(1.0, 0.0)


def test_readings_lie_on_the_disparity_grid_in_mm():
    rng = np.random.default_rng(1)
    z = np.linspace(0.5, 3.5, 640, dtype=np.float32)[None, :].repeat(40, axis=0)
    cam = KINECT_V1.cropped((220, 0), (40, 640))
    out = simulate_kinect_depth(z, cam, rng, params=NO_LATERAL)
    assert out.dtype == np.uint16 and out.shape == (40, 640)
    mm = out[out > 0].astype(np.float64)
    level = np.rint(8 * FB * 1000 / mm)  # nearest disparity level, 1/8 px
    # Each reading is a grid depth f·b/(k/8) rounded to the millimetre.
    assert np.all(np.abs(8 * FB * 1000 / level - mm) <= 0.5 + 1e-9)
    far = mm > 2500  # where levels are > 10 mm apart, readings are few and distinct
    assert len(np.unique(mm[far])) < 0.02 * far.sum()
    # mm units: readings follow the ideal depth within a few σ.
    rel = np.abs(out.astype(np.float64) / 1000 - z) / z
    assert np.median(rel[out > 0]) < 0.01


def test_float_output_is_the_mm_output_before_rounding():
    z = _step_scene()
    sim = KinectDepthSimulator(KINECT_V1)
    mm = sim(z, np.random.default_rng(11))
    m = sim.measure_m(z, np.random.default_rng(11))
    assert m.dtype == np.float32
    assert np.array_equal(np.rint(m.astype(np.float64) * 1000).astype(np.uint16), mm)


def test_plane_std_matches_nguyen_at_1m():
    sim = KinectDepthSimulator(KINECT_V1.cropped((200, 280), (80, 80)))
    z = np.ones((80, 80), np.float32)
    rng = np.random.default_rng(2)
    frames = np.stack([sim(z, rng) for _ in range(20)]).astype(np.float64) / 1000
    assert np.all(frames[:, 30:50, 30:50] > 0)
    std = frames[:, 30:50, 30:50].std()
    assert std == pytest.approx(sigma_z(1.0), rel=0.1)
    assert frames.mean() == pytest.approx(1.0, abs=0.001)


def test_shadow_band_width_and_side():
    z = _step_scene()
    width = FB * (1 / 0.8 - 1 / 1.6)  # 27.19 px
    right = projector_shadow_mask(z, KINECT_V1, projector_side="right")
    row = np.flatnonzero(right[250])
    assert row.min() == 300 - math.floor(width) and row.max() == 299  # left of the box
    assert not right[:200].any() and not right[300:].any()
    left = projector_shadow_mask(z, KINECT_V1, projector_side="left")
    row = np.flatnonzero(left[250])
    assert row.min() == 400 and row.max() == 399 + math.floor(width)  # right of the box
    # The sensor model reports no reading exactly there.
    out = simulate_kinect_depth(z, KINECT_V1, np.random.default_rng(3), params=NO_LATERAL)
    zero = np.flatnonzero(out[250] == 0)
    assert np.array_equal(zero, np.arange(273, 300))


def test_no_reading_out_of_range_no_hit_and_far_plane():
    z = np.ones((10, 80), np.float32)
    z[:, 0:10] = 0.3
    z[:, 10:20] = 4.5
    z[:, 20:30] = np.nan
    z[:, 30:40] = np.inf
    z[:, 40:50] = -1.0
    z[:, 50:60] = 0.0
    cam = KINECT_V1.cropped((235, 280), (10, 80))
    out = simulate_kinect_depth(z, cam, np.random.default_rng(4), params=NO_LATERAL)
    assert not out[:, :60].any()
    assert np.all(out[:, 61:] > 0)
    # With a long range, the renderer's far plane (20 m) is still no hit while 4.5 m reads.
    z[:, 20:60] = 20.0
    params = KinectV1Params(lateral_sigma_px=0.0, z_max_m=30.0)
    out = simulate_kinect_depth(z, cam, np.random.default_rng(4), params=params, far=20.0)
    assert not out[:, 22:59].any()
    assert np.all(np.abs(out[:, 11:19].astype(float) - 4500) < 200)


def test_grazing_surfaces_read_nothing():
    cam = KINECT_V1.cropped((200, 280), (80, 80))
    _, u = np.indices(cam.shape, dtype=np.float64)
    x = (u - cam.cx) / cam.fx
    out = {}
    for deg in (70.0, 85.0):
        a = math.radians(deg)  # plane with normal (sin a, 0, −cos a) · P = −cos a · 1 m
        z = (math.cos(a) / (math.cos(a) - math.sin(a) * x)).astype(np.float32)
        np.testing.assert_allclose(incidence_cos(z, cam)[40, 40], math.cos(a), atol=2e-3)
        out[deg] = simulate_kinect_depth(z, cam, np.random.default_rng(5), params=NO_LATERAL)
    assert np.all(out[70.0][35:45, 35:45] > 0)
    assert not out[85.0][35:45, 35:45].any()


def test_incidence_of_a_fronto_parallel_plane_is_the_ray_angle():
    c = incidence_cos(np.full(KINECT_V1.shape, 1.5), KINECT_V1)
    q = math.hypot(319.5 / 580, 239.5 / 580)
    assert c[0, 0] == pytest.approx(1 / math.sqrt(1 + q**2), rel=1e-4)
    assert c[240, 320] == pytest.approx(1.0, abs=1e-5)


def test_lateral_jitter_frays_edges_with_the_expected_probability():
    cam = KINECT_V1.cropped((0, 280), (480, 40))
    z = np.ones(cam.shape, np.float32)
    z[:, 20:] = np.inf  # nothing to the right of column 19
    rng = np.random.default_rng(6)
    jitter = KinectV1Params(lateral_sigma_px=0.8)  # off by default: the correlation window models edges
    frames = np.stack([simulate_kinect_depth(z, cam, rng, params=jitter) for _ in range(4)])
    # Column 19 reads the no-hit side when the rounded offset is ≥ 1: P(N(0, 0.8) > 0.5) = 0.266.
    assert np.mean(frames[:, 10:-10, 19] == 0) == pytest.approx(0.266, abs=0.03)
    assert np.mean(frames[:, 10:-10, 18] == 0) == pytest.approx(0.030, abs=0.012)
    assert np.mean(frames[:, 10:-10, 20] > 0) == pytest.approx(0.266, abs=0.03)


def test_deterministic_for_a_seed_and_global_state_untouched():
    z = _step_scene()
    state = np.random.get_state()[1].copy()  # noqa: NPY002 (checks the legacy global state)
    a = simulate_kinect_depth(z, KINECT_V1, np.random.default_rng(7))
    b = simulate_kinect_depth(z.astype(np.float64), KINECT_V1, np.random.default_rng(7))
    c = simulate_kinect_depth(z, KINECT_V1, np.random.default_rng(8))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.array_equal(np.random.get_state()[1], state)  # noqa: NPY002


def test_crop_matches_full_frame_statistics():
    z = np.full(KINECT_V1.shape, 1.2, np.float32)
    crop_cam = KINECT_V1.cropped((140, 220), (200, 200))
    rng = np.random.default_rng(9)
    crop = simulate_kinect_depth(z[140:340, 220:420], crop_cam, rng)
    full = simulate_kinect_depth(z, KINECT_V1, rng)[140:340, 220:420]
    assert crop.shape == (200, 200)
    assert crop.astype(float).std() == pytest.approx(full.astype(float).std(), rel=0.1)


def test_default_params_are_the_kinect_v1():
    p = KINECT_V1_PARAMS
    assert (p.baseline_m, p.disparity_step_px, p.lateral_sigma_px) == (0.075, 0.125, 0.0)
    assert (p.window_px, p.min_dot_fraction, p.mixed_depth_ratio) == (9, 0.5, 0.02)
    assert (p.z_min_m, p.z_max_m, p.max_incidence_deg, p.projector_side) == (0.4, 4.0, 80.0, "right")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"baseline_m": 0.0}, "baseline_m must be finite and > 0"),
        ({"disparity_step_px": -1.0}, "disparity_step_px must be finite and > 0"),
        ({"z_min_m": 4.0, "z_max_m": 1.0}, "need z_min_m < z_max_m"),
        ({"z_max_m": 70.0}, "z_max_m ≤ 65.535"),
        ({"sigma_quad_m": -0.1}, "sigma_quad_m must be a finite number ≥ 0"),
        ({"lateral_sigma_px": 6.0}, "lateral_sigma_px must be ≤ 5"),
        ({"max_incidence_deg": 90.0}, r"max_incidence_deg must be in \(0, 90\)"),
        ({"projector_side": "top"}, "unknown projector_side 'top'; expected one of: right, left"),
    ],
)
def test_invalid_params(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        KinectV1Params(**kwargs)


def test_invalid_inputs():
    rng = np.random.default_rng(0)
    z = np.ones((480, 640), np.float32)
    with pytest.raises(InvalidInputError, match=r"shape \(480, 639\), the intrinsics expect \(480, 640\)"):
        simulate_kinect_depth(z[:, :-1], KINECT_V1, rng)
    with pytest.raises(InvalidInputError, match=r"shape \(480, 640, 1\)"):
        simulate_kinect_depth(z[..., None], KINECT_V1, rng)
    with pytest.raises(InvalidInputError, match="must be a float array in metres, got dtype uint16"):
        simulate_kinect_depth(z.astype(np.uint16), KINECT_V1, rng)
    with pytest.raises(InvalidInputError, match=r"rng must be a numpy\.random\.Generator"):
        simulate_kinect_depth(z, KINECT_V1, 0)
    with pytest.raises(InvalidInputError, match="far must be finite and > 0"):
        simulate_kinect_depth(z, KINECT_V1, rng, far=0.0)
    with pytest.raises(InvalidInputError, match="intrinsics must be a CameraIntrinsics"):
        KinectDepthSimulator((640, 480))
    with pytest.raises(InvalidInputError, match="params must be a KinectV1Params"):
        KinectDepthSimulator(KINECT_V1, params={"baseline_m": 0.075})
    with pytest.raises(InvalidInputError, match="band_rows must be a positive integer"):
        KinectDepthSimulator(KINECT_V1, band_rows=0)
    with pytest.raises(InvalidInputError, match="at least 2 × 2 pixels, got 1 × 5"):
        KinectDepthSimulator(CameraIntrinsics(5, 1, 580.0, 580.0, 2.0, 0.0))
    with pytest.raises(InvalidInputError, match=r"depth_m has shape \(3, 3\)"):
        projector_shadow_mask(np.ones((3, 3)), KINECT_V1)
    with pytest.raises(InvalidInputError, match="at least 2 × 2 to estimate normals"):
        incidence_cos(np.ones((1, 5)), CameraIntrinsics(5, 1, 580.0, 580.0, 2.0, 0.0))


# ---- backends: the compiled path against the numpy reference ----


def _mixed_scene() -> np.ndarray:
    """Step edge, a plane slanted towards grazing, out-of-range and no-hit patches, 480 × 640."""
    z = _step_scene()
    u = np.arange(640)
    z[:, :160] = (1.0 / (1 + 0.0025 * (u[:160] - 80))).astype(np.float32)
    z[400:, 500:] = np.inf
    z[:30, 600:] = 5.0
    z[440:, :40] = 0.3
    return z


def _levels(m: np.ndarray, fx: float = 580.0) -> np.ndarray:
    """Disparity level (1/8 px steps) of float readings in metres, 0 where there is no reading."""
    with np.errstate(divide="ignore"):
        return np.where(m > 0, np.rint(fx * 0.075 * 8 / m.astype(np.float64)), 0)


@needs_numba
@pytest.mark.parametrize(
    ("params", "origin", "size"),
    [
        (KINECT_V1_PARAMS, (0, 0), (480, 640)),
        (KinectV1Params(projector_side="left"), (0, 0), (480, 640)),
        (NO_LATERAL, (140, 220), (200, 200)),
        (KINECT_V1_PARAMS, (190, 270), (100, 120)),
    ],
)
def test_backends_agree_for_a_seed(params, origin, size):
    cam = KINECT_V1.cropped(origin, size)
    z = _mixed_scene()[origin[0] : origin[0] + size[0], origin[1] : origin[1] + size[1]]
    ref = KinectDepthSimulator(cam, params, backend="numpy")
    fast = KinectDepthSimulator(cam, params, backend="numba")
    assert (ref.backend, fast.backend) == ("numpy", "numba")
    a, b = ref.measure_m(z, np.random.default_rng(21)), fast.measure_m(z, np.random.default_rng(21))
    assert a.dtype == b.dtype == np.float32 and a.shape == b.shape == size
    va, vb = a > 0, b > 0
    assert va.mean() > 0.5 and np.mean(va != vb) <= 0.002
    both = va & vb
    assert np.mean(np.abs(_levels(a) - _levels(b))[both] <= 1) >= 0.99
    assert np.mean(a[both] == b[both]) >= 0.99
    mm_a, mm_b = ref(z, np.random.default_rng(22)), fast(z, np.random.default_rng(22))
    assert mm_b.dtype == np.uint16 and np.mean(mm_a == mm_b) >= 0.99


@needs_numba
def test_fast_path_float_and_mm_outputs_and_float64_input_agree():
    z = _mixed_scene()
    sim = KinectDepthSimulator(KINECT_V1, backend="numba")
    mm = sim(z, np.random.default_rng(11))
    m = sim.measure_m(z, np.random.default_rng(11))
    diff = np.abs(np.rint(m.astype(np.float64) * 1000) - mm)  # float32 metres put ties a hair off .5 mm
    assert diff.max() <= 1 and np.mean(diff == 0) > 0.99
    assert np.array_equal(sim(z.astype(np.float64), np.random.default_rng(11)), mm)
    assert not np.array_equal(sim(z, np.random.default_rng(12)), mm)


@needs_numba
@pytest.mark.parametrize("z0", [0.5, 1.0, 2.0, 3.0])
def test_fast_path_plane_std_matches_nguyen(z0):
    cam = KINECT_V1.cropped((210, 290), (60, 60))
    sim = KinectDepthSimulator(cam, backend="numba")
    z = np.full(cam.shape, z0, np.float32)
    rng = np.random.default_rng(30)
    frames = np.stack([sim.measure_m(z, rng) for _ in range(10)])[:, 10:-10, 10:-10].astype(np.float64)
    assert np.all(frames > 0)
    assert frames.std() == pytest.approx(float(sigma_z(z0)), rel=0.25)
    assert frames.mean() == pytest.approx(z0, abs=0.2 * float(sigma_z(z0)))


@needs_numba
@pytest.mark.parametrize(
    ("side", "expected"), [("right", np.arange(273, 300)), ("left", np.arange(400, 427))]
)
def test_fast_path_shadow_band_width(side, expected):
    z = _step_scene()
    params = KinectV1Params(lateral_sigma_px=0.0, projector_side=side)
    out = simulate_kinect_depth(z, KINECT_V1, np.random.default_rng(3), params=params, backend="numba")
    zero = np.flatnonzero(out[250] == 0)
    assert np.array_equal(zero, expected)
    # Exactly the shadow, but for the square's corners, which the correlation window cuts (the pixel's
    # surface is the minority of its window there).
    diff = (out == 0) != projector_shadow_mask(z, KINECT_V1, projector_side=side)
    corners = np.zeros_like(diff)
    for r in (200, 299):
        for c in (300, 399):
            corners[r - 4 : r + 5, c - 4 : c + 5] = True
    assert diff.any() and not (diff & ~corners).any()
    assert np.all(out[diff] == 0)


@needs_numba
def test_fast_path_no_reading_out_of_range_no_hit_and_far_plane():
    z = np.ones((10, 80), np.float32)
    z[:, 0:10], z[:, 10:20], z[:, 20:30] = 0.3, 4.5, np.nan
    z[:, 30:40], z[:, 40:50], z[:, 50:60] = np.inf, -1.0, 0.0
    cam = KINECT_V1.cropped((235, 280), (10, 80))
    out = simulate_kinect_depth(z, cam, np.random.default_rng(4), params=NO_LATERAL, backend="numba")
    assert not out[:, :60].any()
    assert np.all(out[:, 61:] > 0)
    z[:, 20:60] = 20.0
    params = KinectV1Params(lateral_sigma_px=0.0, z_max_m=30.0)
    out = simulate_kinect_depth(z, cam, np.random.default_rng(4), params=params, far=20.0, backend="numba")
    assert not out[:, 22:59].any()
    assert np.all(np.abs(out[:, 11:19].astype(float) - 4500) < 200)


def test_backend_choice_and_errors(monkeypatch):
    assert KinectDepthSimulator(KINECT_V1, backend="numpy").backend == "numpy"
    auto = KinectDepthSimulator(KINECT_V1, backend="auto").backend
    assert auto == ("numba" if HAVE_NUMBA else "numpy")
    monkeypatch.setenv("HIM_DEPTH_BACKEND", "numpy")
    assert KinectDepthSimulator(KINECT_V1).backend == "numpy"
    choices = "expected one of: auto, numpy, numba"
    with pytest.raises(InvalidInputError, match=f"unknown backend 'cuda'; {choices}"):
        KinectDepthSimulator(KINECT_V1, backend="cuda")
    monkeypatch.setenv("HIM_DEPTH_BACKEND", "fast")
    with pytest.raises(InvalidInputError, match="unknown HIM_DEPTH_BACKEND 'fast'; expected one of: auto"):
        simulate_kinect_depth(np.ones(KINECT_V1.shape), KINECT_V1, np.random.default_rng(0))
    monkeypatch.delenv("HIM_DEPTH_BACKEND")
    monkeypatch.setattr(_kernels, "load_kernels", lambda: None)  # as without numba
    assert KinectDepthSimulator(KINECT_V1).backend == "numpy"
    with pytest.raises(InvalidInputError, match=r"backend 'numba' needs numba.*pip install numba"):
        KinectDepthSimulator(KINECT_V1, backend="numba")


@needs_numba
def test_kernels_compile_without_a_writable_cache(monkeypatch):
    import numba

    njit = numba.njit

    def no_cache(*args, cache=False, **kwargs):
        if cache:
            raise RuntimeError("cannot cache function: no locator available")
        return njit(*args, **kwargs)

    monkeypatch.setattr(numba, "njit", no_cache)
    kernels = _kernels.load_kernels.__wrapped__()
    assert callable(kernels.quantise_frame) and callable(kernels.resample_frame)
    assert not kernels.quantise_frame._cache_hits  # a dispatcher of its own, not the cached one
