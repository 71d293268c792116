"""Kinect colour + depth: camera model, the Kinect v1 sensor model, hand segmentation (Eq. 16–19)
with its hand-likeness tests, and the distance and curvature features (Eq. 20–25)."""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from him.depth.camera import (
        FOCAL_RANGE_PX,
        KINECT_V1,
        MAX_IMAGE_SIZE_PX,
        MAX_PIXEL_ANGLE_DEG,
        CameraIntrinsics,
        crop_around,
    )
    from him.depth.color import (
        SKIN_CB_RANGE,
        SKIN_CR_RANGE,
        SKIN_MIN_CHROMA,
        rgb_to_cr,
        rgb_to_ycbcr,
        skin_ycbcr,
    )
    from him.depth.curvature import MAX_DISC_RADIUS_PX
    from him.depth.features import (
        KinectFeatureBatch,
        KinectFeatureParams,
        KinectFeatures,
        feature_names,
        kinect_features,
        kinect_features_batch,
    )
    from him.depth.noise import (
        KINECT_V1_PARAMS,
        KinectDepthSimulator,
        KinectV1Params,
        depth_step,
        quantize_depth,
        sigma_z,
        simulate_kinect_depth,
    )
    from him.depth.plausibility import hand_like_reason
    from him.depth.segment import HandSegmentation, SegmentationParams, segment_hand, skin_mask
    from him.depth.shadow import projector_shadow_mask

__all__ = [
    "FOCAL_RANGE_PX",
    "KINECT_V1",
    "KINECT_V1_PARAMS",
    "MAX_DISC_RADIUS_PX",
    "MAX_IMAGE_SIZE_PX",
    "MAX_PIXEL_ANGLE_DEG",
    "SKIN_CB_RANGE",
    "SKIN_CR_RANGE",
    "SKIN_MIN_CHROMA",
    "CameraIntrinsics",
    "HandSegmentation",
    "KinectDepthSimulator",
    "KinectFeatureBatch",
    "KinectFeatureParams",
    "KinectFeatures",
    "KinectV1Params",
    "SegmentationParams",
    "crop_around",
    "depth_step",
    "feature_names",
    "hand_like_reason",
    "kinect_features",
    "kinect_features_batch",
    "projector_shadow_mask",
    "quantize_depth",
    "rgb_to_cr",
    "rgb_to_ycbcr",
    "segment_hand",
    "sigma_z",
    "simulate_kinect_depth",
    "skin_mask",
    "skin_ycbcr",
]

__getattr__, __dir__ = attach(__name__, __file__)
