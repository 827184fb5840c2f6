"""Collision geometry Drake can use, made from a robot model file as published.

Drake 1.51 computes the convex hull of every mesh collision geometry it
registers with a SceneGraph, and only reads ``.obj``, ``.vtk`` and ``.gltf``
files for that: ``Parser.AddModels`` on a plant connected to a SceneGraph
refuses many published arm models, whose collision meshes are ``.stl`` or
``.dae``, with "MakeConvexHull only applies to .obj, .vtk, and
.gltf meshes". (A plant without a SceneGraph parses them, because nothing
needs the hull then.) :func:`prepare_model_file` writes a copy of the model
file whose refused collision meshes are replaced, per the ``collision``
choice:

- ``"convex_hull"``: each refused mesh becomes its convex hull (the mesh's
  ``scale`` applied), written as ``.obj`` into the cache and declared convex
  (``<drake:declare_convex/>``), i.e. the same geometry Drake would use for
  point contact had it been able to read the file.
- ``"capsules"``: the refused meshes of a link become ONE capsule
  (``<drake:capsule>``, URDF only) that contains all of their vertices in the
  link frame (:func:`capsule_fit`); primitives and meshes Drake reads on that
  link are kept as they are. A capsule of length 0 (below 1e-9 of its
  radius) is written as a sphere (Drake's capsule needs a length > 0). The
  new collision element keeps the name and the non-geometry children (e.g.
  ``<drake:proximity_properties>``) of the link's first replaced collision.
- ``"as_is"``: nothing is changed; the model path is returned and Drake
  refuses what it refuses.

Everything else is left as it is: primitives, meshes Drake reads, and all
visual geometry. Because the written file lives in the cache, every relative
file reference (URDF ``filename`` attributes, SDFormat ``<uri>`` texts) is
rewritten as an absolute path; ``package://`` and ``model://`` references
stay, and the caller registers those packages with its parser.

Mesh references are resolved with ``package_paths`` (``package://name/rel``
and, for SDFormat, ``model://name/rel``), ``file://`` URIs, absolute paths and
paths relative to the model file's folder. SDFormat models support
``"convex_hull"`` (``<collision><geometry><mesh><uri>``, with ``<scale>``);
``"capsules"`` raises a ValueError for them (collision poses may be relative
to other frames, and nested or included models would have to be followed).
``<include>``d SDFormat models are not followed.

Cache: the file name is a hash of the model file's path and content, the
choice, the path, content and scale of every refused mesh, the trimesh,
numpy and drake versions, the content of this module's source (the code that
writes the files) and :data:`CACHE_FORMAT_VERSION`, so a stale file (made by
other code or other libraries) is never read back, and a second call with the same
inputs only reads and hashes the files (no mesh is loaded). Files are written
to a temporary file and moved into place with ``os.replace``, so processes
(e.g. Dask workers) may prepare the same model at the same time. Hull files
are named by their own hash and shared between models.

Reading meshes needs ``trimesh`` (and ``pycollada`` for ``.dae``); the convex
hulls are computed by Drake (trimesh's hull needs scipy, which msea_drake
does not depend on).
"""

import hashlib
import importlib.metadata
import math
import os
import tempfile
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np

from msea_drake.core.validation import require_choice

COLLISION_CHOICES = ("convex_hull", "capsules", "as_is")
DRAKE_MESH_EXTENSIONS = (".obj", ".vtk", ".gltf")
#: Model file formats prepare_model_file reads.
MODEL_SUFFIXES = (".urdf", ".sdf")
#: Environment variable naming the cache folder (see default_cache_directory).
CACHE_DIRECTORY_ENV = "MSEA_DRAKE_CACHE"
#: Part of every cache key: raise it when the written files change.
CACHE_FORMAT_VERSION = 1

_DRAKE_NAMESPACE = "http://drake.mit.edu"
_DRAKE = "{" + _DRAKE_NAMESPACE + "}"
HASH_PREFIX_CHARS = 20
#: The code that writes the cached files: part of every key, so an edited
#: converter never reads back what an older one wrote.
_CODE_DIGEST = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()


def default_cache_directory() -> Path:
    """$MSEA_DRAKE_CACHE if set, else $XDG_CACHE_HOME/msea_drake, else ~/.cache/msea_drake."""
    explicit = os.environ.get(CACHE_DIRECTORY_ENV)
    if explicit:
        return Path(explicit).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg:
        return Path(xdg).expanduser() / "msea_drake"
    return Path.home() / ".cache" / "msea_drake"


# --------------------------------------------------------------------------
# Capsule fit (numpy only)
# --------------------------------------------------------------------------


def capsule_fit(points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """A capsule that contains every point, small but not minimal.

    For each of the three principal axes of the points (PCA of their
    covariance) the axis line is placed through the centre of the smallest
    circle enclosing the points projected onto the perpendicular plane
    (Welzl's algorithm; this is never worse than the line through the
    centroid, which a lopsided vertex density pulls aside). The radius R is
    then the largest perpendicular distance to that line, and with t_i the
    axial coordinate and r_i the perpendicular distance of point i, the
    segment runs from a = min_i(t_i + sqrt(R^2 - r_i^2)) to
    b = max_i(t_i - sqrt(R^2 - r_i^2)), the shortest segment for which every
    point lies within R of it; if a > b the segment is the single point
    (a + b) / 2 (length 0, a sphere), which still contains every point. Of the
    three axes the capsule with the smallest volume is kept (the first
    principal axis on ties). This is a heuristic: the true minimum-volume
    capsule may have an axis that is no principal axis.

    Args:
        points_m: (n, 3) finite points (m), n >= 1.

    Returns:
        (center_m, axis_unit, radius_m, length_m): the segment's midpoint (3,),
        its unit direction (3,), the radius and the segment length (both >= 0).
        Every point p has distance <= radius_m to the segment
        center_m +- axis_unit * length_m / 2 (up to rounding).
    """
    points = np.asarray(points_m, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 1:
        raise ValueError(f"points_m has shape {points.shape}: it must be (n, 3) with n >= 1")
    if not np.all(np.isfinite(points)):
        raise ValueError("points_m is not allowed: every coordinate must be finite")
    centroid = points.mean(axis=0)
    centered = points - centroid
    _, eigenvectors = np.linalg.eigh(centered.T @ centered)
    best = None
    # eigh sorts ascending: try the largest principal axis first.
    for column in (2, 1, 0):
        candidate = _capsule_along(centered, eigenvectors[:, column])
        volume = _capsule_volume(candidate[2], candidate[3])
        if best is None or volume < best[0] * (1.0 - 1e-12):
            best = (volume, candidate)
    offset, axis, radius, length = best[1]
    return centroid + offset, axis, radius, length


def _capsule_volume(radius: float, length: float) -> float:
    return math.pi * radius * radius * length + 4.0 / 3.0 * math.pi * radius**3


def _capsule_along(
    centered: np.ndarray, axis: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """The tightest capsule with the given axis direction (see capsule_fit)."""
    axis = axis / np.linalg.norm(axis)
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    planar = np.column_stack((centered @ u, centered @ v))
    circle_center = _enclosing_circle_center(planar)
    line_point = circle_center[0] * u + circle_center[1] * v
    relative = centered - line_point
    t = relative @ axis
    perpendicular = relative - np.outer(t, axis)
    r = np.linalg.norm(perpendicular, axis=1)
    radius = float(r.max())
    slack = np.sqrt(np.maximum(radius * radius - r * r, 0.0))
    low = float(np.min(t + slack))
    high = float(np.max(t - slack))
    if low > high:
        low = high = 0.5 * (low + high)
    center = line_point + 0.5 * (low + high) * axis
    return center, axis, radius, high - low


def _enclosing_circle_center(points: np.ndarray) -> tuple[float, float]:
    """Centre of the smallest circle enclosing 2-D points (Welzl, iterative).

    Expected linear time on a shuffled input (the shuffle is seeded, so the
    result is deterministic). Only the centre is returned: the caller takes
    the radius as the exact largest distance, so rounding here never leaves a
    point outside.
    """
    order = np.random.default_rng(0).permutation(len(points))
    pts = [(float(x), float(y)) for x, y in points[order]]
    scale = max(1.0, float(np.abs(points).max()))
    tolerance = 1e-12 * scale * scale

    def outside(p, c, r2):
        return (p[0] - c[0]) ** 2 + (p[1] - c[1]) ** 2 > r2 + tolerance

    cx, cy, r2 = pts[0][0], pts[0][1], 0.0
    for i in range(1, len(pts)):
        p = pts[i]
        if not outside(p, (cx, cy), r2):
            continue
        cx, cy, r2 = p[0], p[1], 0.0
        for j in range(i):
            q = pts[j]
            if not outside(q, (cx, cy), r2):
                continue
            cx, cy = 0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])
            r2 = (p[0] - cx) ** 2 + (p[1] - cy) ** 2
            for k in range(j):
                s = pts[k]
                if outside(s, (cx, cy), r2):
                    cx, cy, r2 = _circle_through(p, q, s)
    return cx, cy


def _circle_through(p, q, s) -> tuple[float, float, float]:
    """Circumcircle (centre x, y, radius^2); for collinear points the widest pair."""
    ax, ay = q[0] - p[0], q[1] - p[1]
    bx, by = s[0] - p[0], s[1] - p[1]
    d = 2.0 * (ax * by - ay * bx)
    span = max(ax * ax + ay * ay, bx * bx + by * by)
    if abs(d) <= 1e-14 * max(span, 1e-300):
        pairs = ((p, q), (p, s), (q, s))
        a, b = max(pairs, key=lambda e: (e[0][0] - e[1][0]) ** 2 + (e[0][1] - e[1][1]) ** 2)
        cx, cy = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
        return cx, cy, (a[0] - cx) ** 2 + (a[1] - cy) ** 2
    a2 = ax * ax + ay * ay
    b2 = bx * bx + by * by
    ux = (by * a2 - ay * b2) / d
    uy = (ax * b2 - bx * a2) / d
    return p[0] + ux, p[1] + uy, ux * ux + uy * uy


# --------------------------------------------------------------------------
# Small geometry helpers
# --------------------------------------------------------------------------


def _rotation_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), URDF's fixed-axis roll-pitch-yaw."""
    roll, pitch, yaw = (float(a) for a in rpy)
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _rpy_with_z_along(axis: np.ndarray) -> tuple[float, float, float]:
    """Roll-pitch-yaw of a frame whose z axis is ``axis`` (x kept horizontal)."""
    z = axis / np.linalg.norm(axis)
    x = np.cross([0.0, 0.0, 1.0], z)
    if np.linalg.norm(x) < 1e-9:
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.column_stack((x, y, z))
    roll = math.atan2(R[2, 1], R[2, 2])
    pitch = math.atan2(-R[2, 0], math.hypot(R[2, 1], R[2, 2]))
    yaw = math.atan2(R[1, 0], R[0, 0])
    return roll, pitch, yaw


def _floats(text: str | None, count: int, default: float, what: str) -> np.ndarray:
    if text is None or not text.strip():
        return np.full(count, default)
    try:
        values = np.array([float(word) for word in text.split()])
    except ValueError:
        values = np.array([])
    if values.shape != (count,) or not np.all(np.isfinite(values)):
        raise ValueError(f"{what} = {text!r} is not allowed: it must be {count} finite numbers")
    return values


def _format(values) -> str:
    return " ".join(repr(float(v)) for v in values)


# --------------------------------------------------------------------------
# File references
# --------------------------------------------------------------------------


def _is_refused(uri: str) -> bool:
    path = urlparse(uri).path if "://" in uri else uri
    return Path(path).suffix.lower() not in DRAKE_MESH_EXTENSIONS


def resolve_mesh_reference(
    uri: str, model_dir: Path, package_paths: Mapping[str, Path], what: str
) -> Path:
    """The file a mesh reference names (package://, model://, file://, paths)."""
    uri = uri.strip()
    if "://" in uri:
        parsed = urlparse(uri)
        if parsed.scheme in ("package", "model"):
            name = parsed.netloc
            if name not in package_paths:
                raise ValueError(
                    f"{what} = {uri!r} is not allowed: package {name!r} is not in "
                    f"robot.package_paths (known: {sorted(package_paths)})"
                )
            return Path(package_paths[name]) / unquote(parsed.path).lstrip("/")
        if parsed.scheme == "file":
            return Path(unquote(parsed.path))
        raise ValueError(
            f"{what} = {uri!r} is not allowed: the scheme must be package://, file://"
            " or model:// (or a path)"
        )
    path = Path(uri)
    return path if path.is_absolute() else model_dir / path


def _absolute_reference(uri: str, model_dir: Path) -> str:
    """A relative path made absolute (from the model's folder); URIs unchanged."""
    stripped = uri.strip()
    if not stripped or "://" in stripped or Path(stripped).is_absolute():
        return uri
    return str((model_dir / stripped).resolve())


# --------------------------------------------------------------------------
# Meshes
# --------------------------------------------------------------------------


def _load_hull(mesh_path: Path, scale: np.ndarray, where: str) -> tuple[np.ndarray, list]:
    """Convex hull (vertices (n, 3), faces as vertex index lists) of a scaled mesh.

    trimesh reads the file, Drake computes the hull (of an in-memory .obj).
    """
    try:
        import trimesh
    except ImportError as error:  # pragma: no cover - trimesh is in the test venv
        raise ValueError(
            f"{where}: reading {mesh_path} needs the python package 'trimesh'"
        ) from error
    from pydrake.common import MemoryFile
    from pydrake.geometry import Convex, InMemoryMesh

    try:
        mesh = trimesh.load(str(mesh_path), force="mesh")
        vertices = np.asarray(mesh.vertices, dtype=float)
        faces = np.asarray(mesh.faces, dtype=int)
    except Exception as error:
        hint = ""
        if mesh_path.suffix.lower() == ".dae":
            hint = " (trimesh reads .dae only with the python package 'pycollada')"
        raise ValueError(
            f"{where}: trimesh cannot read the mesh {mesh_path}: {error}{hint}"
        ) from error
    if vertices.ndim != 2 or len(vertices) < 4 or not np.all(np.isfinite(vertices)):
        raise ValueError(f"{where}: the mesh {mesh_path} has no usable vertices")
    vertices = vertices * scale
    if len(faces) == 0:
        faces = np.array([[0, 1, 2]])
    obj = _obj_text(vertices, faces)
    try:
        hull = Convex(InMemoryMesh(mesh_file=MemoryFile(obj, ".obj", mesh_path.name)))
        surface = hull.GetConvexHull()
    except Exception as error:
        raise ValueError(
            f"{where}: the convex hull of the mesh {mesh_path} failed: {error}"
        ) from error
    hull_vertices = np.array([surface.vertex(i) for i in range(surface.num_vertices())])
    hull_faces = [
        [surface.element(f).vertex(k) for k in range(surface.element(f).num_vertices())]
        for f in range(surface.num_elements())
    ]
    return hull_vertices, hull_faces


def _obj_text(vertices: np.ndarray, faces) -> str:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, float).tolist()]
    lines += ["f " + " ".join(str(int(i) + 1) for i in face) for face in faces]
    return "\n".join(lines) + "\n"


def write_atomic(path: Path, text: str) -> None:
    """Writes ``text`` to a temporary file next to ``path`` and renames it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def digest(*parts: bytes | str) -> str:
    sha = hashlib.sha256()
    for part in parts:
        data = part.encode("utf-8") if isinstance(part, str) else part
        sha.update(len(data).to_bytes(8, "little"))
        sha.update(data)
    return sha.hexdigest()


def _cache_versions() -> str:
    """The libraries and code whose output the cached files are (part of every key)."""
    libraries = "; ".join(f"{name} {_version(name)}" for name in ("trimesh", "numpy", "drake"))
    return f"{libraries}; code {_CODE_DIGEST}"


def _version(distribution: str) -> str:
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


# --------------------------------------------------------------------------
# The model file
# --------------------------------------------------------------------------


class _RefusedMesh:
    """A collision element whose mesh Drake refuses, with everything about it."""

    def __init__(self, link, collision, mesh, uri, path, scale, content_digest):
        self.link = link
        self.collision = collision
        self.mesh = mesh
        self.uri = uri
        self.path = path
        self.scale = scale
        self.content_digest = content_digest

    def hull_key(self, versions: str) -> str:
        return digest(str(CACHE_FORMAT_VERSION), versions, self.content_digest, _format(self.scale))


def _link_name(link) -> str:
    return link.get("name", "?")


def _find_refused_meshes(root, is_sdf: bool, model_dir: Path, package_paths) -> list:
    refused = []
    for link in root.iter("link"):
        for collision in link.findall("collision"):
            mesh = collision.find("geometry/mesh")
            if mesh is None:
                continue
            where = f"link {_link_name(link)!r}"
            if is_sdf:
                uri_element = mesh.find("uri")
                uri = "" if uri_element is None or uri_element.text is None else uri_element.text
                scale_element = mesh.find("scale")
                scale_text = None if scale_element is None else scale_element.text
            else:
                uri = mesh.get("filename", "")
                scale_text = mesh.get("scale")
            uri = uri.strip()
            if not uri:
                raise ValueError(f"{where}: a collision mesh has no file name")
            if not _is_refused(uri):
                continue
            scale = _floats(scale_text, 3, 1.0, f"{where}: collision mesh scale")
            path = resolve_mesh_reference(uri, model_dir, package_paths, f"{where}: collision mesh")
            if not path.is_file():
                raise ValueError(f"{where}: the collision mesh {uri!r} names {path}: no such file")
            content_digest = digest(str(path.resolve()), path.read_bytes())
            refused.append(_RefusedMesh(link, collision, mesh, uri, path, scale, content_digest))
    return refused


def register_namespaces(model_path: Path) -> None:
    """Keeps the file's namespace prefixes (drake:, ...) when it is written back."""
    ElementTree.register_namespace("drake", _DRAKE_NAMESPACE)
    for _, (prefix, uri) in ElementTree.iterparse(str(model_path), events=("start-ns",)):
        if prefix and prefix != "drake":
            try:
                ElementTree.register_namespace(prefix, uri)
            except ValueError:
                pass  # reserved prefixes (ns0, ...) are renumbered by ElementTree


def make_references_absolute(root, is_sdf: bool, model_dir: Path) -> None:
    if is_sdf:
        for uri_element in root.iter("uri"):
            if uri_element.text:
                uri_element.text = _absolute_reference(uri_element.text, model_dir)
        return
    for element in root.iter():
        filename = element.get("filename")
        if filename is not None:
            element.set("filename", _absolute_reference(filename, model_dir))


def _apply_convex_hulls(refused: list, hull_paths: list[Path], is_sdf: bool) -> None:
    for item, hull_path in zip(refused, hull_paths, strict=True):
        if is_sdf:
            item.mesh.find("uri").text = hull_path.as_uri()
            scale_element = item.mesh.find("scale")
            if scale_element is not None:
                item.mesh.remove(scale_element)
        else:
            item.mesh.set("filename", str(hull_path))
            item.mesh.attrib.pop("scale", None)
        if item.mesh.find(_DRAKE + "declare_convex") is None:
            ElementTree.SubElement(item.mesh, _DRAKE + "declare_convex")


def _urdf_origin(collision, where: str) -> tuple[np.ndarray, np.ndarray]:
    origin = collision.find("origin")
    if origin is None:
        return np.eye(3), np.zeros(3)
    xyz = _floats(origin.get("xyz"), 3, 0.0, f"{where}: collision origin xyz")
    rpy = _floats(origin.get("rpy"), 3, 0.0, f"{where}: collision origin rpy")
    return _rotation_from_rpy(rpy), xyz


def _apply_capsules(refused: list, hulls: list[np.ndarray]) -> None:
    by_link: dict[int, list] = {}
    for item, hull_vertices in zip(refused, hulls, strict=True):
        by_link.setdefault(id(item.link), []).append((item, hull_vertices))
    for entries in by_link.values():
        link = entries[0][0].link
        where = f"link {_link_name(link)!r}"
        points = []
        for item, hull_vertices in entries:
            R, xyz = _urdf_origin(item.collision, where)
            points.append(hull_vertices @ R.T + xyz)
        center, axis, radius, length = capsule_fit(np.vstack(points))
        if not radius > 0.0:
            raise ValueError(f"{where}: its collision meshes have no volume: no capsule fits")
        first = entries[0][0].collision
        replacement = ElementTree.Element("collision")
        replacement.set("name", first.get("name") or f"{_link_name(link)}_capsule")
        replacement.text, replacement.tail = first.text, first.tail
        origin = ElementTree.SubElement(replacement, "origin")
        origin.set("xyz", _format(center))
        origin.set("rpy", _format(_rpy_with_z_along(axis)))
        geometry = ElementTree.SubElement(replacement, "geometry")
        if length > 1e-9 * radius:
            ElementTree.SubElement(
                geometry, _DRAKE + "capsule", radius=repr(radius), length=repr(length)
            )
        else:
            ElementTree.SubElement(geometry, "sphere", radius=repr(radius))
        for child in first:
            if child.tag not in ("origin", "geometry"):
                replacement.append(child)
        children = list(link)
        link.insert(children.index(first), replacement)
        for item, _ in entries:
            link.remove(item.collision)


def prepare_model_file(
    model_path,
    package_paths: dict[str, Path],
    collision: str,
    cache_directory: Path | None = None,
) -> Path:
    """A model file Drake can parse, built once and cached (outside the repository).

    Args:
        model_path: An existing ``.urdf`` or ``.sdf`` file.
        package_paths: Package name -> folder, to resolve ``package://name/...``
            (and SDFormat ``model://name/...``) collision meshes.
        collision: One of :data:`COLLISION_CHOICES` (see the module docstring).
        cache_directory: Where the prepared files go; default
            :func:`default_cache_directory`.

    Returns:
        ``model_path`` itself for ``"as_is"``, or when no collision mesh needs
        a change; otherwise the prepared file in ``cache_directory/models``
        (hulls in ``cache_directory/meshes``). Its ``package://`` references
        still need the packages registered with the parser.

    Raises:
        ValueError: a choice that is not allowed, a missing or unreadable model
            file, a mesh that cannot be found or read (naming link and file),
            or ``"capsules"`` for an SDFormat model.
    """
    require_choice("robot.collision", collision, COLLISION_CHOICES)
    model = Path(model_path)
    if not model.is_file():
        raise ValueError(f"robot.model = '{model}' is not allowed: no such file")
    suffix = model.suffix.lower()
    if suffix not in MODEL_SUFFIXES:
        raise ValueError(
            f"robot.model = '{model}' is not allowed: it must be one of {MODEL_SUFFIXES} files"
        )
    if collision == "as_is":
        return model
    is_sdf = suffix == ".sdf"
    if is_sdf and collision == "capsules":
        raise ValueError(
            f"robot.collision = 'capsules' is not allowed for the SDFormat model '{model}':"
            " capsules are implemented for URDF only; use 'convex_hull'"
        )
    model = model.resolve()
    model_dir = model.parent
    content = model.read_bytes()
    try:
        root = ElementTree.fromstring(content)
    except ElementTree.ParseError as error:
        raise ValueError(
            f"robot.model = '{model}' is not allowed: not valid XML ({error})"
        ) from error
    refused = _find_refused_meshes(root, is_sdf, model_dir, package_paths)
    if not refused:
        return model

    cache = Path(cache_directory) if cache_directory is not None else default_cache_directory()
    versions = _cache_versions()
    key = digest(
        str(CACHE_FORMAT_VERSION),
        versions,
        collision,
        str(model),
        content,
        *(item.content_digest + _format(item.scale) for item in refused),
    )
    output = cache / "models" / f"{model.stem}-{collision}-{key[:HASH_PREFIX_CHARS]}{suffix}"
    hull_paths = [
        cache / "meshes" / f"{item.path.stem}-{item.hull_key(versions)[:HASH_PREFIX_CHARS]}.obj"
        for item in refused
    ]
    needed = hull_paths if collision == "convex_hull" else []
    if output.is_file() and all(path.is_file() for path in needed):
        return output

    if collision == "convex_hull":
        for item, hull_path in zip(refused, hull_paths, strict=True):
            if not hull_path.is_file():
                where = f"link {_link_name(item.link)!r}"
                write_atomic(hull_path, _obj_text(*_load_hull(item.path, item.scale, where)))
        _apply_convex_hulls(refused, hull_paths, is_sdf)
    else:
        hulls = [
            _load_hull(item.path, item.scale, f"link {_link_name(item.link)!r}")[0]
            for item in refused
        ]
        _apply_capsules(refused, hulls)
    make_references_absolute(root, is_sdf, model_dir)
    register_namespaces(model)
    text = ElementTree.tostring(root, encoding="unicode", xml_declaration=False)
    write_atomic(output, '<?xml version="1.0"?>\n' + text + "\n")
    return output
