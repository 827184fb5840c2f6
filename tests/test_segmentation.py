"""The label clean-up before deprojection (msea_drake/core/depth_segmentation.py)."""

import numpy as np
import pytest

from msea_drake.core.depth_camera import DepthCameraConfig
from msea_drake.core.depth_segmentation import drop_isolated_labels, same_label_neighbors


def _blob_with_strays():
    parts = np.full((20, 30), -1)
    parts[5:12, 4:14] = 0  # a part: a 7 x 10 region
    parts[3:9, 20:26] = 1  # another
    strays = [(0, 0), (15, 8), (18, 27), (2, 15)]
    for row, col in strays:
        parts[row, col] = 1  # isolated wrong labels
    parts[8, 8] = 1  # a wrong label inside part 0's region
    return parts, strays


def test_neighbour_counts_are_those_of_the_same_part():
    parts, _ = _blob_with_strays()
    count = same_label_neighbors(parts)
    assert count[8, 6] == 8  # inside part 0
    assert count[5, 4] == 3  # a corner of part 0: 3 of its 8 neighbours
    assert count[5, 8] == 5  # an edge of part 0
    assert count[0, 0] == 0  # a stray in the image's corner
    assert count[8, 8] == 0  # the wrong label inside part 0
    assert count[8, 7] == 7  # part 0's pixel beside it


def test_isolated_labels_are_dropped_and_regions_kept():
    parts, strays = _blob_with_strays()
    cleaned = drop_isolated_labels(parts, 3)
    for row, col in [*strays, (8, 8)]:
        assert cleaned[row, col] == -1
    # Every pixel of both regions, corners included (3 neighbours), is kept,
    # but the wrong label inside part 0, which is now a hole.
    region = parts.copy()
    region[8, 8] = -1
    for row, col in strays:
        region[row, col] = -1
    np.testing.assert_array_equal(cleaned, region)
    # 0 keeps everything; a copy, not the input.
    kept = drop_isolated_labels(parts, 0)
    np.testing.assert_array_equal(kept, parts)
    assert kept is not parts


def test_min_label_neighbors_is_validated():
    assert DepthCameraConfig().min_label_neighbors == 0
    with pytest.raises(ValueError, match=r"sensor\.camera\.min_label_neighbors"):
        DepthCameraConfig(min_label_neighbors=9)
    with pytest.raises(ValueError, match=r"sensor\.camera\.min_label_neighbors"):
        DepthCameraConfig(min_label_neighbors=-1)
    with pytest.raises(ValueError, match=r"sensor\.camera\.label_neighbor_depth_step_m"):
        DepthCameraConfig(label_neighbor_depth_step_m=0.0)


def test_a_stray_beside_a_part_at_another_depth_is_dropped():
    # Part 0 on a surface at 1.0 m; beside its silhouette, two pixels of the
    # robot (0.9 m, in front) wrongly given part 0: they have 3-5 part-0
    # neighbours, so the count alone keeps them, the depth step drops them.
    parts = np.full((12, 12), -1)
    parts[3:9, 3:9] = 0
    depth = np.full(parts.shape, 2.0)  # the table, far behind
    depth[3:9, 3:9] = 1.0
    strays = [(5, 9), (6, 9)]
    for row, col in strays:
        parts[row, col] = 0
        depth[row, col] = 0.9
    by_count = drop_isolated_labels(parts, 3)
    assert all(by_count[row, col] == 0 for row, col in strays)
    by_depth = drop_isolated_labels(parts, 3, depth, 0.03)
    assert all(by_depth[row, col] == -1 for row, col in strays)
    # The part itself, corners included, is kept.
    assert (by_depth[3:9, 3:9] == 0).all()
    # A neighbour without a return (NaN depth) is no neighbour.
    depth[4, 4] = np.nan
    assert same_label_neighbors(parts, depth, 0.03)[3, 3] == 2
