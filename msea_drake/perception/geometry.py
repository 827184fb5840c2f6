"""Pure numpy for the depth camera: look-at poses, depth noise, deprojection,
point-to-capsule distances (no Drake import; reusable on a real camera).

Conventions: the camera frame C looks along +z, with +x right and +y down
in the image (Drake's ``CameraInfo``); a depth image holds z_C (m) per
pixel. A capsule is a segment of half length h along its frame's z axis,
centred at its origin, swept by a sphere of radius r (a sphere: h = 0).
"""

import numpy as np


def look_at_rotation(position_m, target_m) -> np.ndarray:
    """R_WC (3x3): the camera at ``position_m`` looking at ``target_m``.

    z_C points at the target; y_C (image down) is world -z projected off
    the axis, so the image is upright; looking straight down, y_C is world
    -x (the image's top is the world's +x side).

    Args:
        position_m: the optical centre (m), world.
        target_m: a point on the optical axis (m), world, distinct from it.
    """
    z_axis = np.subtract(target_m, position_m).astype(float)
    z_axis /= np.linalg.norm(z_axis)
    down = np.array([0.0, 0.0, -1.0])
    y_axis = down - z_axis * float(down @ z_axis)
    if np.linalg.norm(y_axis) < 1e-6:
        y_axis = np.array([-1.0, 0.0, 0.0]) - z_axis * float(-z_axis[0])
    y_axis /= np.linalg.norm(y_axis)
    x_axis = np.cross(y_axis, z_axis)
    return np.column_stack((x_axis, y_axis, z_axis))


def deproject(rows, cols, depth_m, focal_px, center_px) -> np.ndarray:
    """Pixels with depths to points in the camera frame (M, 3) (m).

    p_C = ((c - c_x) z / f_x, (r - c_y) z / f_y, z), the pinhole model.

    Args:
        rows, cols: pixel indices (M,).
        depth_m: z_C per pixel (M,) (m).
        focal_px: (f_x, f_y) (pixels).
        center_px: (c_x, c_y) (pixels).
    """
    z = np.asarray(depth_m, dtype=float)
    x = (np.asarray(cols, dtype=float) - center_px[0]) * z / focal_px[0]
    y = (np.asarray(rows, dtype=float) - center_px[1]) * z / focal_px[1]
    return np.column_stack((x, y, z))


def points_to_capsules(points_W, rotations_WG, origins_W, half_lengths_m, radii_m):
    """Signed distances from points to K capsules, with the closest points.

    For a point p in capsule frame G, q = (0, 0, clamp(p_z, -h, h)) is the
    closest point of the axis segment; the signed distance to the surface
    is |p - q| - r (< 0 inside) and the surface point nearest p is
    q + r (p - q) / |p - q|.

    Args:
        points_W: (M, 3) points (m), world.
        rotations_WG: (K, 3, 3) capsule orientations R_WG.
        origins_W: (K, 3) capsule centres (m), world.
        half_lengths_m: (K,) h (m), 0 for a sphere.
        radii_m: (K,) r (m).

    Returns:
        (distance (K, M) (m), surface point in G (K, M, 3) (m), the
        capsule's outward unit normal there, in world (K, M, 3): towards
        the point, and out of the capsule for a point inside it); a point
        on the axis gets the capsule's +x axis.
    """
    points_W = np.asarray(points_W, dtype=float).reshape(-1, 3)
    relative = points_W[None, :, :] - np.asarray(origins_W)[:, None, :]
    # p_G = R_WG^T (p_W - o_W), for every capsule and point.
    points_G = np.einsum("kji,kmj->kmi", rotations_WG, relative)
    half = np.asarray(half_lengths_m, dtype=float)[:, None]
    axis_z = np.clip(points_G[:, :, 2], -half, half)
    offset = points_G.copy()
    offset[:, :, 2] -= axis_z
    norm = np.linalg.norm(offset, axis=2)
    on_axis = norm < 1e-12
    safe = np.where(on_axis, 1.0, norm)
    direction_G = offset / safe[:, :, None]
    direction_G[on_axis] = (1.0, 0.0, 0.0)
    radii = np.asarray(radii_m, dtype=float)[:, None]
    surface_G = direction_G * radii[:, :, None]
    surface_G[:, :, 2] += axis_z
    direction_W = np.einsum("kij,kmj->kmi", rotations_WG, direction_G)
    return norm - radii, surface_G, direction_W


def closest_to_capsules(points_W, rotations_WG, origins_W, half_lengths_m, radii_m):
    """The point and the capsule of least signed distance.

    Returns:
        (distance (m), capsule index, point index, the capsule's surface
        point in its frame G (3,), in world (3,), unit direction u from it
        towards the point, world (3,)); None without points.
    """
    points_W = np.asarray(points_W, dtype=float).reshape(-1, 3)
    if points_W.shape[0] == 0:
        return None
    distance, surface_G, direction_W = points_to_capsules(
        points_W, rotations_WG, origins_W, half_lengths_m, radii_m
    )
    capsule, point = np.unravel_index(int(np.argmin(distance)), distance.shape)
    surface_W = rotations_WG[capsule] @ surface_G[capsule, point] + origins_W[capsule]
    return (
        float(distance[capsule, point]),
        int(capsule),
        int(point),
        surface_G[capsule, point].copy(),
        surface_W,
        direction_W[capsule, point].copy(),
    )


def min_distance_to_capsules(points_W, rotations_WG, origins_W, half_lengths_m, radii_m):
    """Per point, the least signed distance to any of the capsules (M,) (m)."""
    distance, _, _ = points_to_capsules(points_W, rotations_WG, origins_W, half_lengths_m, radii_m)
    return distance.min(axis=0)


def principal_axes(points_W):
    """The cluster's centroid (3,), principal axes (3x3, columns, largest
    spread first) and standard deviations along them (3,) (m).

    For the bubble's shape and meeting-angle inputs (docs/perception.md).
    """
    points_W = np.asarray(points_W, dtype=float).reshape(-1, 3)
    centroid = points_W.mean(axis=0)
    covariance = np.cov((points_W - centroid).T) if points_W.shape[0] > 1 else np.zeros((3, 3))
    values, vectors = np.linalg.eigh(covariance)
    order = np.argsort(values)[::-1]
    return centroid, vectors[:, order], np.sqrt(np.maximum(values[order], 0.0))
