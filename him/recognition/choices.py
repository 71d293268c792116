"""The modalities, modes and trial sources the recogniser accepts.

A module without imports, so that the ``him`` command lists the choices without loading scikit-learn.
"""

__all__ = ["MODALITIES", "MODES", "TRIAL_SOURCES"]

MODALITIES: tuple[str, ...] = ("hybrid", "semg", "kinect")
"""Valid ``modality`` names: both sensors fused (Eq. 26), sEMG alone, Kinect alone."""
MODES: tuple[str, ...] = ("trial", "window")
"""Valid ``mode`` names."""
TRIAL_SOURCES: tuple[str, ...] = ("trials", "segmentation")
"""Where :func:`trials_from_recording` takes trial boundaries from."""
