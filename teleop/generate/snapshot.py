"""A picture per motion: the Kinect's colour frame, its noisy depth frame and the palm-centred crop.

For the README and for a quick look at what the demonstrator records: each motion is performed on the
reference hand, and the frame at the middle of the trial is rendered.

:func:`write_snapshot` checks its target before rendering anything: the folder must exist (it is not
created: a mistyped path is an error, not a new folder), an existing file is replaced only with
``overwrite=True``, and the name must end in ``.png`` (the only format written). The PNG is written to
a temporary file beside the target and renamed into place, so the target is never half written.
"""

from __future__ import annotations

import numbers
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from him.data import atomic_file
from him.errors import InvalidInputError
from him.motions import MOTIONS, get_motion
from him.recognition import check_output_file
from teleop.generate.demonstrator import SessionPlan, perform, pose_scene
from teleop.sim.hand import REFERENCE_HAND_LENGTH, HandModel
from teleop.sim.ik import FingertipIK
from teleop.sim.kinect import KinectCamera

__all__ = ["check_snapshot_target", "motion_snapshots", "write_snapshot"]

BODY_DISTANCE: float = SessionPlan._field_defaults["body_distance"]
"""How far the demonstrator's chest is behind the wrist in the pictures, m (the protocols' default)."""


def motion_snapshots(
    motions: tuple[int | str, ...] | None = None,
    *,
    hand_length: float = REFERENCE_HAND_LENGTH,
    seed: int = 0,
    phase: float = 0.5,
) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
    """Render each motion at ``phase`` (0–1) of its trial: ``(motion id, rgb, depth_mm, crop_depth_mm)``.

    Args:
        motions: motion ids or names (:func:`him.motions.get_motion`); None for all ten.
        hand_length: of the performing hand, metres, within the hand model's range.
        seed: of the sensor noise.
        phase: where in each trial the frame is taken, 0 (start) to 1 (end).

    Returns:
        Per motion: its id, the (480, 640, 3) uint8 colour frame, the (480, 640) uint16 depth frame in
        mm and the (200, 200) uint16 depth crop in mm.

    Raises:
        InvalidInputError: an unknown motion, no motion, ``phase`` outside [0, 1], a seed that is not
            an integer >= 0, or a hand length the hand model refuses.
    """
    ids = _motion_ids(motions)
    _check_phase(phase)
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise InvalidInputError(f"seed must be an integer >= 0, got {seed!r}")
    hand = HandModel(hand_length)
    ik = FingertipIK(hand.model, dt=0.01)
    out = []
    with KinectCamera(hand.model, rng=seed) as camera:
        for mid in ids:
            m = get_motion(mid)
            trial = perform(hand, ik, m.id)
            i = min(int(phase * (len(trial.t) - 1)), len(trial.t) - 1)
            pose = trial.primitive.object_pose(trial.t[i : i + 1])
            pose_scene(hand, trial.q[i], m.object, None if pose is None else pose[0], BODY_DISTANCE)
            frame = camera.render(hand.data, rgb=True)
            crop = camera.render_crop(hand.data, rgb=False)
            out.append((m.id, frame.rgb, frame.depth_mm, crop.depth_mm))
    return out


def _motion_ids(motions: tuple[int | str, ...] | None) -> tuple[int, ...]:
    if motions is None:
        return tuple(m.id for m in MOTIONS)
    if isinstance(motions, str | int):
        motions = (motions,)
    ids = tuple(get_motion(m).id for m in motions)  # raises on an unknown motion, naming the valid ones
    if not ids:
        raise InvalidInputError("motions is empty; give at least one motion id or name, or None for all ten")
    return ids


def _check_phase(phase: float) -> None:
    if isinstance(phase, bool) or not isinstance(phase, int | float) or not 0.0 <= phase <= 1.0:
        raise InvalidInputError(
            f"phase must be a number from 0 (trial start) to 1 (trial end), got {phase!r}"
        )


def _depth_image(depth_mm: np.ndarray, lo: float, hi: float) -> np.ndarray:
    d = depth_mm.astype(float)
    d[depth_mm == 0] = np.nan
    return np.clip((d - lo) / (hi - lo), 0, 1)


def check_snapshot_target(path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Check, before any rendering, that a snapshot can be written at ``path``.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        InvalidInputError: the name does not end in ``.png``; its folder does not exist (it is not
            created), is under a file or accepts no new file; ``path`` is a directory; ``path`` exists
            and ``overwrite`` is False.
    """
    target = Path(path)
    if target.suffix.lower() != ".png":
        raise InvalidInputError(
            f"cannot write {target}: a snapshot is a PNG image; give a name ending in .png"
        )
    return check_output_file(target, overwrite=overwrite)


def write_snapshot(
    path: str | os.PathLike[str],
    motions: tuple[int | str, ...] | None = None,
    *,
    hand_length: float = REFERENCE_HAND_LENGTH,
    seed: int = 0,
    phase: float = 0.5,
    overwrite: bool = False,
) -> Path:
    """Write the grid of pictures (one row per motion: colour, depth, crop) as a PNG, atomically.

    Args:
        path: the PNG file to write; its folder must exist.
        motions, hand_length, seed, phase: as :func:`motion_snapshots`.
        overwrite: replace an existing file at ``path``.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        InvalidInputError: as :func:`check_snapshot_target` and :func:`motion_snapshots`, before any
            rendering.
    """
    target = check_snapshot_target(path, overwrite=overwrite)
    shots = motion_snapshots(motions, hand_length=hand_length, seed=seed, phase=phase)
    fig, axes = plt.subplots(len(shots), 3, figsize=(9, 2.3 * len(shots)), squeeze=False)
    try:
        cmap = plt.get_cmap("viridis").with_extremes(bad="black")
        for row, (mid, rgb, depth, crop) in zip(axes, shots, strict=True):
            m = get_motion(mid)
            valid = crop[crop > 0]
            lo = float(np.percentile(valid, 1)) if valid.size else 500.0
            hi = lo + 150.0  # the hand's depth range
            row[0].imshow(rgb)
            row[1].imshow(_depth_image(depth, 500, 2500), cmap=cmap)
            row[2].imshow(_depth_image(crop, lo, hi), cmap=cmap)
            row[0].set_ylabel(f"{m.display_name}\n{m.name}", fontsize=9)
            for ax in row:
                ax.set_xticks([])
                ax.set_yticks([])
        titles = ("Kinect colour 640×480", "noisy depth (0.5–2.5 m)", "200×200 crop (hand)")
        for ax, title in zip(axes[0], titles, strict=True):
            ax.set_title(title, fontsize=10)
        fig.tight_layout()
        if target.exists() and not overwrite:  # appeared while rendering
            raise InvalidInputError(
                f"{target} already exists; pass overwrite=True (--overwrite) to replace it"
            )
        with atomic_file(target) as tmp:
            fig.savefig(tmp, format="png", dpi=80)
    finally:
        plt.close(fig)
    return target
