"""Clean-up of a per-pixel person segmentation before deprojection (pure numpy).

A segmentation that errs pixel by pixel (``sensor.camera.mislabel_probability``:
a robot or table pixel given a random person part) scatters single points of a
part across the scene, and the range is the *least* distance to a part's
points: one stray point near the robot reads the part as there. A true part
is a connected region of the image, a stray label an isolated pixel, so a
pixel whose 8 neighbours hold fewer than ``min_neighbors`` of its own part is
dropped (a counting form of a morphological opening). With i.i.d. errors at
rate p, a stray pixel keeps k same-part neighbours with probability of order
C(8, k) (p / N)^k for N parts: for p = 1 %, N = 2 and k = 3, ~1e-6 a pixel.
"""

import numpy as np


def same_label_neighbors(parts: np.ndarray) -> np.ndarray:
    """For each pixel, how many of its 8 neighbours carry the same part (H, W).

    Args:
        parts: per pixel the part index, -1 where no person part (H, W).

    Returns:
        Counts in [0, 8] (int); outside the image counts as no part.
    """
    height, width = parts.shape
    padded = np.pad(parts, 1, constant_values=-1)
    count = np.zeros(parts.shape, dtype=np.int64)
    for row in (0, 1, 2):
        for col in (0, 1, 2):
            if row == 1 and col == 1:
                continue
            count += padded[row : row + height, col : col + width] == parts
    return count


def drop_isolated_labels(parts: np.ndarray, min_neighbors: int) -> np.ndarray:
    """The segmentation with every part pixel of too few same-part neighbours dropped.

    Args:
        parts: per pixel the part index, -1 where no person part (H, W).
        min_neighbors: keep a part pixel only if at least this many of its 8
            neighbours carry its part; 0 keeps every pixel.

    Returns:
        A new (H, W) array, -1 where dropped.
    """
    if min_neighbors <= 0:
        return parts.copy()
    keep = (parts >= 0) & (same_label_neighbors(parts) >= min_neighbors)
    return np.where(keep, parts, -1)
