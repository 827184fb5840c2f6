"""Clean-up of a per-pixel person segmentation before deprojection (pure numpy).

A segmentation that errs pixel by pixel (``sensor.camera.mislabel_probability``:
a robot or table pixel given a random person part) scatters single points of a
part across the scene, and the range is the *least* distance to a part's
points: one stray point near the robot reads the part as there. A true part
is a connected region of the image, a stray label an isolated pixel, so a
pixel whose 8 neighbours hold fewer than ``min_neighbors`` of its own part is
dropped (a counting form of a morphological opening); with a depth image, a
neighbour counts only at a similar depth, so a stray label on the robot or
the table beside a part's silhouette, which has the part's pixels as
neighbours but lies at another depth, is dropped too. With i.i.d. errors at
rate p, a stray pixel keeps k same-part neighbours with probability of order
C(8, k) (p / N)^k for N parts: for p = 1 %, N = 2 and k = 3, ~1e-6 a pixel.
"""

import numpy as np


def same_label_neighbors(
    parts: np.ndarray, depth_m: np.ndarray | None = None, max_depth_step_m: float = np.inf
) -> np.ndarray:
    """For each pixel, how many of its 8 neighbours carry the same part (H, W).

    Args:
        parts: per pixel the part index, -1 where no person part (H, W).
        depth_m: optional depth image z_C (m) (H, W): then a neighbour counts
            only if its depth is within ``max_depth_step_m`` of the pixel's
            (a stray label on the robot or the table at a part's silhouette
            lies at another depth than the part).
        max_depth_step_m: the largest depth step (m) between neighbours of
            one surface.

    Returns:
        Counts in [0, 8] (int); outside the image counts as no part.
    """
    height, width = parts.shape
    padded = np.pad(parts, 1, constant_values=-1)
    padded_depth = None
    if depth_m is not None:
        padded_depth = np.pad(np.asarray(depth_m, dtype=float), 1, constant_values=np.nan)
    count = np.zeros(parts.shape, dtype=np.int64)
    for row in (0, 1, 2):
        for col in (0, 1, 2):
            if row == 1 and col == 1:
                continue
            same = padded[row : row + height, col : col + width] == parts
            if padded_depth is not None:
                step = np.abs(padded_depth[row : row + height, col : col + width] - depth_m)
                # NaN (no return, outside the image) is no neighbour either.
                same &= step <= max_depth_step_m
            count += same
    return count


def drop_isolated_labels(
    parts: np.ndarray,
    min_neighbors: int,
    depth_m: np.ndarray | None = None,
    max_depth_step_m: float = np.inf,
) -> np.ndarray:
    """The segmentation with every part pixel of too few same-part neighbours dropped.

    Args:
        parts: per pixel the part index, -1 where no person part (H, W).
        min_neighbors: keep a part pixel only if at least this many of its 8
            neighbours carry its part; 0 keeps every pixel.
        depth_m, max_depth_step_m: optional, the neighbours counted only
            within this depth step (:func:`same_label_neighbors`).

    Returns:
        A new (H, W) array, -1 where dropped.
    """
    if min_neighbors <= 0:
        return parts.copy()
    count = same_label_neighbors(parts, depth_m, max_depth_step_m)
    keep = (parts >= 0) & (count >= min_neighbors)
    return np.where(keep, parts, -1)
