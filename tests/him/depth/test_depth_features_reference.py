"""Kinect features (Eq. 16–25) against a frozen reference, on both backends.

``data/kinect_features_reference.npz`` holds nine 200 × 200 crops (synthetic RGB-D hands, the same
without colour, depth-only hands, and crops of the simulated Kinect with and without colour) with the
feature vectors and segmentations that the numpy/OpenCV implementation gave for them, and the vectors of
24 real ASL Kinect crops (one per letter, read in place from ``asl_kinect_depth/A/<letter>/``). The
compiled path must give the same vectors, masks, centres and depths bit for bit. Its palm radius is the
exact Euclidean distance rounded once to float32, where OpenCV's x86 build (Intel IPP) is up to 2 float32
ulps off: the radius is compared to 3·10⁻⁷ relative.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from him.depth.camera import CameraIntrinsics
from him.depth.features import KinectFeatureParams, kinect_features

DATA = Path(__file__).parent / "data" / "kinect_features_reference.npz"
PARAMS = {
    "default": KinectFeatureParams(),
    "max24": KinectFeatureParams(n_sectors=24, alignment="max", n_bins=7),
}


@pytest.fixture(scope="module")
def ref() -> dict[str, np.ndarray]:
    with np.load(DATA, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(params=["auto", "numpy"])
def backend(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    monkeypatch.setenv("HIM_DEPTH_BACKEND", request.param)
    return request.param


def _camera(row: np.ndarray) -> CameraIntrinsics:
    return CameraIntrinsics(int(row[0]), int(row[1]), *(float(v) for v in row[2:]))


@pytest.mark.parametrize("name", list(PARAMS))
def test_crops_match_the_frozen_reference(ref: dict[str, np.ndarray], backend: str, name: str) -> None:
    for i in range(ref["depth"].shape[0]):
        rgb = ref["rgb"][i] if ref["has_rgb"][i] else None
        r = kinect_features(ref["depth"][i], rgb, _camera(ref["camera"][i]), PARAMS[name])
        s = r.segmentation
        assert r.valid == ref[f"{name}_valid"][i], i
        assert np.array_equal(r.vector, ref[f"{name}_X"][i]), i
        cu, cv, radius, z_ref, z_hand = ref[f"{name}_seg"][i]
        assert (s.center, s.depth_ref_m, s.depth_hand_m) == ((cu, cv), z_ref, z_hand), i
        np.testing.assert_allclose(s.palm_radius_px, radius, rtol=3e-7, atol=0)
    assert ref[f"{name}_valid"].sum() == ref["depth"].shape[0] - 1  # the colourless desk crop has no hand


@pytest.mark.real_data
@pytest.mark.parametrize("name", list(PARAMS))
def test_real_asl_crops_match_the_frozen_reference(
    ref: dict[str, np.ndarray], backend: str, name: str, real_data_dir: Path
) -> None:
    root = real_data_dir / "asl_kinect_depth" / "A"
    for i, rel in enumerate(ref["real_files"]):
        d = cv2.imread(str(root / str(rel)), cv2.IMREAD_UNCHANGED)
        assert d is not None, f"cannot read {root / str(rel)}"
        k = CameraIntrinsics(d.shape[1], d.shape[0], 580.0, 580.0, 0.0, 0.0)
        r = kinect_features(d, None, k, PARAMS[name])
        assert r.valid == ref[f"{name}_real_valid"][i], rel
        assert np.array_equal(r.vector, ref[f"{name}_real_X"][i]), rel
