"""Kinect colour + depth: camera model, the Kinect v1 sensor model, hand segmentation (Eq. 16–19)
and the distance and curvature features (Eq. 20–25)."""

from him.depth.camera import KINECT_V1, CameraIntrinsics, crop_around
from him.depth.color import SKIN_CR_RANGE, rgb_to_cr, rgb_to_ycbcr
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
from him.depth.segment import HandSegmentation, SegmentationParams, segment_hand, skin_mask
from him.depth.shadow import projector_shadow_mask

__all__ = [
    "KINECT_V1",
    "KINECT_V1_PARAMS",
    "SKIN_CR_RANGE",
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
]
