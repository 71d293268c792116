"""Random binary masks for the depth tests: a few filled ellipses, some cut by the frame, and speckle."""

from __future__ import annotations

import cv2
import numpy as np


def blobs(rng: np.random.Generator, shape: tuple[int, int], n: int = 4, flip: float = 0.01) -> np.ndarray:
    """(H, W) uint8 0/1 mask of ``n`` filled ellipses, with a fraction ``flip`` of its pixels inverted."""
    m = np.zeros(shape, np.uint8)
    h, w = shape
    for _ in range(n):
        centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        axes = (int(rng.integers(2, max(3, w // 3))), int(rng.integers(2, max(3, h // 3))))
        cv2.ellipse(m, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
    m[rng.random(shape) < flip] ^= 1
    return m
