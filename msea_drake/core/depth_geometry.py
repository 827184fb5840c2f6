"""Pure numpy for the depth camera: look-at poses, depth noise, deprojection,
point-to-capsule distances (no Drake import; reusable on a real camera).

Conventions: the camera frame C looks along +z, with +x right and +y down
in the image (Drake's ``CameraInfo``); a depth image holds z_C (m) per
pixel. A capsule is a segment of half length h along its frame's z axis,
centred at its origin, swept by a sphere of radius r (a sphere: h = 0).
"""

import dataclasses
import math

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


@dataclasses.dataclass(frozen=True)
class CapsuleFit:
    """A capsule fitted to one side of a part's visible points.

    Attributes:
        center_m: the axis segment's centre (3,) (m), world.
        axis: its unit direction (3,), world.
        half_length_m: h, the segment's half length (m), >= 0.
        radius_m: r (m).
        axial_min_m, axial_max_m: the visible points' extent along the axis,
            relative to ``center_m`` (m).
        residual_m: RMS distance of the points to the fitted capsule's
            surface (m).
    """

    center_m: np.ndarray
    axis: np.ndarray
    half_length_m: float
    radius_m: float
    axial_min_m: float
    axial_max_m: float
    residual_m: float


def _view_frame(axis, view_direction):
    """(e_lateral, e_depth): unit vectors across the axis, e_depth the view
    direction off the axis (away from the camera); None when the axis points
    at the camera (within ~11 degrees)."""
    depth = view_direction - axis * float(view_direction @ axis)
    norm = float(np.linalg.norm(depth))
    if norm < 0.2:
        return None
    depth /= norm
    return np.cross(axis, depth), depth


def circle_center_known_radius(y, z, radius_m, y0, z0, iterations: int = 8, max_points=400):
    """The centre (y, z) of a circle of known radius through 2-D points (Gauss-Newton).

    Minimises sum (|p_i - c| - r)^2 from the start (y0, z0), on at most
    ``max_points`` of the points (a regular stride: the fit's cost, not its
    answer, grows with the count).
    """
    stride = max(1, -(-len(y) // max_points))
    points = np.column_stack((y[::stride], z[::stride]))
    center = np.array([y0, z0], dtype=float)
    for _ in range(iterations):
        offset = points - center
        distance = np.sqrt(np.einsum("ij,ij->i", offset, offset))
        distance = np.where(distance < 1e-9, 1e-9, distance)
        residual = distance - radius_m
        jacobian = -offset / distance[:, None]
        normal = jacobian.T @ jacobian
        gradient = jacobian.T @ residual
        determinant = normal[0, 0] * normal[1, 1] - normal[0, 1] * normal[1, 0]
        if abs(determinant) < 1e-18:
            break
        step = (
            -np.array(
                [
                    normal[1, 1] * gradient[0] - normal[0, 1] * gradient[1],
                    normal[0, 0] * gradient[1] - normal[1, 0] * gradient[0],
                ]
            )
            / determinant
        )
        center += step
        if float(np.hypot(*step)) < 1e-7:
            break
    return center


def _section_axis(points_W, centroid, axes, bins: int = 8, iterations: int = 2):
    """The long axis from the centroids of slices across the cylindrical section.

    The whole cluster's first principal axis is tilted from an oblique view
    (the near cap's face is seen, the far cap's rim; measured: 5 degrees
    from the tripod). Away from the caps the visible band is bounded by two
    lines parallel to the axis, so the centroids of slices across it lie on
    a line parallel to the axis: their drift across the first guess, fitted
    against the position along it, corrects it.
    """
    a = axes[:, 0]
    relative = points_W - centroid
    radius = 0.5 * float(np.ptp(relative @ axes[:, 1]))
    for _ in range(iterations):
        t = relative @ a
        middle = np.abs(t - 0.5 * (t.max() + t.min())) <= 0.5 * float(np.ptp(t)) - radius
        if np.count_nonzero(middle) < 3 * bins:
            break
        t_band, band = t[middle], relative[middle]
        edges = np.linspace(t_band.min(), t_band.max(), bins + 1)
        slot = np.clip(np.searchsorted(edges, t_band, side="right") - 1, 0, bins - 1)
        counts = np.bincount(slot, minlength=bins)
        full = counts >= 3
        if np.count_nonzero(full) < 3:
            break
        sums = np.stack([np.bincount(slot, band[:, k], minlength=bins) for k in range(3)], 1)
        centres = sums[full] / counts[full][:, None]
        along = centres @ a
        across = centres - along[:, None] * a
        along = along - along.mean()
        slope = (along @ (across - across.mean(axis=0))) / float(along @ along)
        a = a + slope
        a /= np.linalg.norm(a)
    return a


def fit_capsule(points_W, camera_position_m, *, axis=None, radius_m=None):
    """Fits a capsule to a part's visible points, seen from one camera.

    The camera sees the side of a limb facing it. With the axis a (the
    cluster's first principal axis, corrected by the slices of its
    cylindrical section, or ``axis``) and e_depth the view
    direction off the axis, e_lateral = a x e_depth:

    - r is half the points' width along e_lateral over the cylindrical
      section (the silhouette of a cylinder is 2 r wide from any direction
      off its axis), or ``radius_m``;
    - the axis passes through the centre of the circle of radius r that
      best fits the points in the plane across a (Gauss-Newton, from the
      silhouette's middle r behind the nearest point): the hidden far side
      follows from the visible near side;
    - along a, the visible points span [t_min, t_max], extended at an end
      that faces away from the camera by the part of its cap's tip that the
      limb hides; the segment is that span less r at each end (caps).

    Args:
        points_W: (M, 3) a part's points (m), world, M >= 3.
        camera_position_m: the camera's optical centre (3,) (m), world.
        axis: a unit axis to use (e.g. a remembered one); None: the first
            principal axis.
        radius_m: a radius to use (m); None: from the width.

    Returns:
        A :class:`CapsuleFit`, or None when the axis points at the camera
        or there are fewer than 3 points.
    """
    points_W = np.asarray(points_W, dtype=float).reshape(-1, 3)
    if points_W.shape[0] < 3:
        return None
    centroid, axes, _ = principal_axes(points_W)
    if axis is None:
        a = _section_axis(points_W, centroid, axes)
    else:
        a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    view = centroid - np.asarray(camera_position_m, dtype=float)
    frame = _view_frame(a, view / np.linalg.norm(view))
    if frame is None:
        return None
    lateral, depth = frame
    relative = points_W - centroid
    t = relative @ a
    y = relative @ lateral
    z = relative @ depth
    if radius_m is None:
        span = t.max() - t.min()
        width = y.max() - y.min()
        # The cylinder's section: away from the caps (the ends' r, first
        # estimated from the whole width).
        middle = np.abs(t - 0.5 * (t.max() + t.min())) <= max(0.5 * span - 0.5 * width, 0.0)
        if np.count_nonzero(middle) >= 3:
            width = y[middle].max() - y[middle].min()
        radius_m = 0.5 * float(width)
    radius_m = max(float(radius_m), 1e-4)
    y_mid = 0.5 * (y.max() + y.min())
    z_front = float(z.min())
    center_yz = circle_center_known_radius(y, z, radius_m, y_mid, z_front + radius_m)
    t_min, t_max = float(t.min()), float(t.max())
    # An end that faces away from the camera hides its cap's tip behind the
    # limb: of a cap whose outward axis makes the angle theta with the line
    # of sight, the visible part reaches r sin(theta) beyond the segment's
    # end, not r; the span is extended by the rest.
    axis_point = centroid + center_yz[0] * lateral + center_yz[1] * depth
    camera = np.asarray(camera_position_m, dtype=float)
    ends = []
    for sign, end_t in ((-1.0, t_min), (1.0, t_max)):
        sight = axis_point + end_t * a - camera
        cosine = sign * float(sight @ a) / float(np.linalg.norm(sight))
        hidden = radius_m * (1.0 - math.sqrt(1.0 - cosine * cosine)) if cosine > 0.0 else 0.0
        ends.append(end_t + sign * hidden)
    t_min, t_max = ends
    center_t = 0.5 * (t_min + t_max)
    half_length = max(0.5 * (t_max - t_min) - radius_m, 0.0)
    center = centroid + center_t * a + center_yz[0] * lateral + center_yz[1] * depth
    # RMS distance to the fitted capsule's surface (caps included).
    along = np.clip(t - center_t, -half_length, half_length)
    to_axis = points_W - (center + along[:, None] * a)
    surface = np.sqrt(np.einsum("ij,ij->i", to_axis, to_axis)) - radius_m
    residual = float(np.sqrt(np.mean(surface**2)))
    return CapsuleFit(
        center_m=center,
        axis=a,
        half_length_m=half_length,
        radius_m=radius_m,
        axial_min_m=t_min - center_t,
        axial_max_m=t_max - center_t,
        residual_m=residual,
    )


def segments_closest(center_a, axis_a, half_a, center_b, axis_b, half_b):
    """Closest points of K segment pairs (vectorised; Ericson's clamped solution).

    Segment A_k = center_a[k] + s axis_a[k], |s| <= half_a[k], likewise B.

    Args:
        center_a, axis_a: (K, 3) centres (m) and unit axes; half_a (K,) (m).
        center_b, axis_b: (K, 3) or (3,); half_b (K,) or scalar (m).

    Returns:
        (points on A (K, 3), points on B (K, 3)) (m).
    """
    center_a = np.asarray(center_a, dtype=float)
    axis_a = np.asarray(axis_a, dtype=float)
    count = center_a.shape[0]
    center_b = np.broadcast_to(np.asarray(center_b, dtype=float), (count, 3))
    axis_b = np.broadcast_to(np.asarray(axis_b, dtype=float), (count, 3))
    half_a = np.broadcast_to(np.asarray(half_a, dtype=float), (count,))
    half_b = np.broadcast_to(np.asarray(half_b, dtype=float), (count,))
    offset = center_a - center_b
    cosine = np.einsum("ki,ki->k", axis_a, axis_b)
    d = np.einsum("ki,ki->k", axis_a, offset)
    e = np.einsum("ki,ki->k", axis_b, offset)
    denominator = 1.0 - cosine * cosine
    parallel = denominator < 1e-12
    s = np.where(parallel, 0.0, (cosine * e - d) / np.where(parallel, 1.0, denominator))
    s = np.clip(s, -half_a, half_a)
    t = np.clip(cosine * s + e, -half_b, half_b)
    s = np.clip(cosine * t - d, -half_a, half_a)
    return center_a + s[:, None] * axis_a, center_b + t[:, None] * axis_b


#: Layout of a part's shape memory (:func:`update_shape_memory`): the axis
#: (3), the cross-section's radius (m) and the visible length along the axis
#: (m); NaN before the part was fitted.
SHAPE_MEMORY_SIZE = 5


#: The weight of a frame in the remembered shape while the part is fully seen
#: (an exponential average over ~10 frames, 0.3 s at 30 Hz).
MEMORY_GAIN = 0.1


def empty_shape_memory() -> np.ndarray:
    """A shape memory with nothing remembered (all NaN)."""
    return np.full(SHAPE_MEMORY_SIZE, np.nan)


def update_shape_memory(memory, fit: CapsuleFit | None, pixel_m: float) -> np.ndarray:
    """The part's remembered shape after one frame's fit (a rigid part's shape).

    A body part does not change its size, but the robot hides some of it
    near contact. The memory starts from the first fit and jumps to any fit
    that is longer by more than two pixel footprints (a better view); while
    the part is seen as long as the memory within two footprints, its axis,
    radius and length follow the frames' (an exponential average of weight
    :data:`MEMORY_GAIN`); a shorter view (the part partly hidden) holds it.

    Args:
        memory: (5,) the previous memory (NaN: none).
        fit: this frame's :func:`fit_capsule` of the part, or None.
        pixel_m: a pixel's footprint at the part's depth (m): the silhouette's
            width and length read short by about one (the outermost pixels'
            rays hit inside it), so half of one is added to the radius and
            one to the length.

    Returns:
        The new memory (5,).
    """
    memory = np.asarray(memory, dtype=float)
    if fit is None:
        return memory.copy()
    length = fit.axial_max_m - fit.axial_min_m + pixel_m
    radius = fit.radius_m + 0.5 * pixel_m
    remembered = memory[4]
    if not np.isfinite(remembered) or length > remembered + 2.0 * pixel_m:
        return np.array([*fit.axis, radius, length])  # the first or a longer view
    if length < remembered - 2.0 * pixel_m:
        return memory.copy()  # partly hidden: held
    # As long as ever within the pixel quantisation: average (a running
    # maximum would keep the frames' largest noise).
    gain = MEMORY_GAIN
    axis = memory[:3] + gain * (np.sign(float(fit.axis @ memory[:3])) * fit.axis - memory[:3])
    axis /= np.linalg.norm(axis)
    return np.array(
        [*axis, memory[3] + gain * (radius - memory[3]), remembered + gain * (length - remembered)]
    )


def meeting_angle_rad(axis, direction) -> float:
    """phi of eq. (10) from a part's long axis and the contact direction u (rad).

    A limb that reaches moves along its long axis: phi = pi (frontal) when
    the axis lies along u, pi / 2 (shear) when across it; the axis's sign is
    unknown, so the frontal sense is taken (the worst case):
    phi = pi - arccos(|a . u|), in [pi / 2, pi].
    """
    cosine = abs(float(np.dot(axis, direction)))
    return float(np.pi - np.arccos(min(cosine, 1.0)))


def place_remembered_capsule(
    points_W,
    memory,
    camera_position_m,
    rotations_WG,
    origins_W,
    half_lengths_m,
    radii_m,
    *,
    candidates: int = 17,
    max_residual_fraction: float = 0.3,
):
    """The remembered capsule placed on this frame's points; the range to it.

    The axis and radius are the memory's; the axis's position across it is
    the centre of the circle of that radius fitted to the points
    (:func:`fit_capsule`); along it, the capsule of the remembered visible
    length must cover the points' span, and where it is longer (the robot
    hides the end it touches) it is placed, among ``candidates`` positions
    from one end to the other, where the range to the robot is least: the
    hidden end is assumed as near the robot as the visible points allow
    (the safe side).

    Args:
        points_W: (M, 3) the part's points (m).
        memory: (5,) its shape memory (:func:`update_shape_memory`).
        camera_position_m: (3,) the camera (m).
        rotations_WG, origins_W, half_lengths_m, radii_m: the robot's K
            capsules (as :func:`points_to_capsules`).
        candidates: >= 2, the axial positions tried.
        max_residual_fraction: the circle fit's RMS residual, as a fraction
            of the radius, above which the placement is refused.

    Returns:
        None (no memory, an axis that points at the camera, or a poor fit),
        or (distance (m), capsule index, the robot's surface point in its
        frame G (3,), in world (3,), u from it towards the person (3,), the
        person's surface point (3,), the placed capsule (centre (3,), half
        length (m))).
    """
    memory = np.asarray(memory, dtype=float)
    if not np.all(np.isfinite(memory)):
        return None
    axis, radius, length = memory[:3], float(memory[3]), float(memory[4])
    fit = fit_capsule(points_W, camera_position_m, axis=axis, radius_m=radius)
    if fit is None or fit.residual_m > max_residual_fraction * radius:
        return None
    span = fit.axial_max_m - fit.axial_min_m
    half = max(0.5 * length - radius, 0.0)
    # The covering segment [start, start + length] of the visible span.
    starts = np.linspace(
        min(fit.axial_max_m - length, fit.axial_min_m), fit.axial_min_m, max(candidates, 2)
    )
    if length <= span:
        starts = np.array([fit.axial_min_m - 0.5 * (length - span)])
    centres = fit.center_m + (starts + 0.5 * length)[:, None] * axis  # (C, 3)
    rotations_WG = np.asarray(rotations_WG, dtype=float)
    origins_W = np.asarray(origins_W, dtype=float)
    count_c, count_k = centres.shape[0], origins_W.shape[0]
    robot_axes = np.tile(rotations_WG[:, :, 2], (count_c, 1))
    robot_centres = np.tile(origins_W, (count_c, 1))
    robot_half = np.tile(np.asarray(half_lengths_m, dtype=float), count_c)
    robot_radii = np.tile(np.asarray(radii_m, dtype=float), count_c)
    person_centres = np.repeat(centres, count_k, axis=0)
    on_robot, on_person = segments_closest(
        robot_centres, robot_axes, robot_half, person_centres, axis, half
    )
    offset = on_person - on_robot
    norm = np.linalg.norm(offset, axis=1)
    distance = norm - robot_radii - radius
    best = int(np.argmin(distance))
    capsule = best % count_k
    if norm[best] < 1e-9:
        return None  # the axes cross: no direction to report
    u = offset[best] / norm[best]
    robot_point_W = on_robot[best] + robot_radii[best] * u
    person_point_W = on_person[best] - radius * u
    robot_point_G = rotations_WG[capsule].T @ (robot_point_W - origins_W[capsule])
    return (
        float(distance[best]),
        capsule,
        robot_point_G,
        robot_point_W,
        u,
        person_point_W,
        (person_centres[best].copy(), half),
    )
