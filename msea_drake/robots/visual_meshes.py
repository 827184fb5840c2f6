"""Visual meshes a Meshcat replay can hold, made once from a robot model file and cached.

A recorded replay (``replay.html``, Meshcat's ``StaticHtml()``) embeds every
visual mesh file of the scene. Two kinds of published visual mesh break it:

- **Heavy meshes.** A published six-joint arm (docs/robot_checks.md names
  it) draws its links with 244,000 triangles of DAE text, 21 MB, and its
  replay would be 30.7 MB, over the replay's limit
  (``msea_drake.scenes.arm.replay.MAX_REPLAY_BYTES``).
- **STL meshes.** Drake's Meshcat sends them, but the page cannot draw them
  (three.js's STL loader is handed a typed array where it needs an
  ``ArrayBuffer``: "First argument to DataView constructor must be an
  ArrayBuffer"), so an arm whose visuals are STL was invisible.

:func:`prepare_visual_meshes` writes a copy of the model file in which those
visuals are OBJ files in the cache (the URDF ``filename`` or SDFormat
``<uri>`` replaced, the mesh's ``scale`` and ``<material>`` kept):

- every STL visual mesh, as OBJ;
- every DAE visual mesh, and every OBJ one without its own materials (no
  ``mtllib``), with more than :data:`VISUAL_TRIANGLE_BUDGET` triangles,
  simplified to that budget.

Simplified by quadric decimation (trimesh's ``simplify_quadric_decimation``,
i.e. the ``fast_simplification`` package), after merging the vertices that
share a position (a DAE splits them along normal seams, and decimating
across a seam tears the surface): it keeps each link's shape and silhouette
with a fraction of its triangles, where a convex hull or a box stand-in
would fill in the link's concave parts (an elbow's fork, a gripper's jaws)
and no longer look like the arm. The simulation does not read visual
geometry: only the picture changes, never a result.

The written OBJ has no ``.mtl``, and looks as the original did: Drake's
Meshcat draws a DAE, an STL and an OBJ without ``mtllib`` in the visual's
``<material>`` colour (its default grey without one), never in the DAE's own
materials (measured in Chromium with Drake 1.51: a published DAE with blue
caps is drawn uniformly grey). It has one normal per vertex (smooth, as the
viewer drew the merged mesh; Drake's RenderEngineVtk, a depth camera's
renderer, refuses an OBJ without normals), about 64 bytes per triangle.
glTF visuals, OBJ visuals with their own materials, and meshes within the
budget (other than STL) are kept as they are.

Cache: as for the collision hulls (:mod:`msea_drake.robots.collision`), in
``$MSEA_DRAKE_CACHE`` (``models/`` and ``visual_meshes/``). A written mesh is
named by a hash of its source mesh's path and content, the budget, the
trimesh, fast_simplification and numpy versions, this module's source and
:data:`CACHE_FORMAT_VERSION`; the model copy by a hash of the model file's
path and content, the budget and every candidate mesh's path and content.
A second call with the same inputs only reads and hashes the files (no mesh
is loaded), and a changed budget, mesh or library gives new files.

Without ``fast_simplification`` (or without ``pycollada`` for a DAE) a heavy
mesh is kept as it is, with one warning naming the package; STL meshes are
converted either way (that needs trimesh only).
"""

import hashlib
import importlib.metadata
import logging
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping
from pathlib import Path
from urllib.parse import urlparse

import numpy as np

from msea_drake.robots.collision import (
    HASH_PREFIX_CHARS,
    default_cache_directory,
    digest,
    make_references_absolute,
    register_namespaces,
    resolve_mesh_reference,
    write_atomic,
)

#: Most triangles a visual mesh keeps (per mesh file). A link of a published
#: arm has 2,000 to 56,000; at 15,000 an arm of nine links is at most about
#: 8.6 MB of OBJ text (64 bytes per triangle), 12 MB in the replay's base64,
#: which leaves a third of its 20 MiB for the scene and the recording, and a
#: link at the replay's framing (about 1.5 m away) shows no facets.
VISUAL_TRIANGLE_BUDGET = 15_000
#: Visual mesh files this module may rewrite (lower case): STL always, DAE and
#: OBJ when over the budget.
CONVERTED_SUFFIXES = (".stl",)
SIMPLIFIED_SUFFIXES = (".dae", ".obj")
#: Part of every cache key: raise it when the written files change.
CACHE_FORMAT_VERSION = 1
#: Significant digits of the written vertex coordinates: float32's (what the
#: viewer draws with), 0.1 um on a 1 m mesh.
COORDINATE_DIGITS = 7

_LOG = logging.getLogger(__name__)
_CODE_DIGEST = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()
#: Packages already warned about in this process (the warning is said once).
_WARNED: set = set()


def _version(distribution: str) -> str:
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _cache_versions() -> str:
    """The libraries and code whose output the cached meshes are (part of every key)."""
    libraries = "; ".join(
        f"{name} {_version(name)}" for name in ("trimesh", "fast_simplification", "numpy")
    )
    return f"{libraries}; code {_CODE_DIGEST}"


class _Visual:
    """A visual ``<mesh>`` element whose file this module may rewrite."""

    def __init__(self, element, is_sdf: bool, path: Path, content_digest: str):
        self.element = element
        self.is_sdf = is_sdf
        self.path = path
        self.content_digest = content_digest

    def mesh_file(self, cache: Path, budget: int, versions: str) -> Path:
        """Where its OBJ goes in the cache (named by every input)."""
        key = digest(str(CACHE_FORMAT_VERSION), versions, self.content_digest, str(budget))
        name = f"{self.path.stem}-{budget}-{key[:HASH_PREFIX_CHARS]}.obj"
        return cache / "visual_meshes" / name

    def point_to(self, obj_path: Path) -> None:
        """Makes the element name ``obj_path`` (its scale and material stay)."""
        if self.is_sdf:
            self.element.find("uri").text = obj_path.as_uri()
        else:
            self.element.set("filename", str(obj_path))


def _visual_meshes(root, is_sdf: bool, model_dir: Path, package_paths) -> list:
    """The candidate visual meshes (module doc) whose files exist."""
    found = []
    for visual in root.iter("visual"):
        element = visual.find("geometry/mesh")
        if element is None:
            continue
        if is_sdf:
            uri_element = element.find("uri")
            uri = "" if uri_element is None or uri_element.text is None else uri_element.text
        else:
            uri = element.get("filename", "")
        uri = uri.strip()
        suffix = Path(urlparse(uri).path if "://" in uri else uri).suffix.lower()
        if not uri or suffix not in CONVERTED_SUFFIXES + SIMPLIFIED_SUFFIXES:
            continue
        try:
            path = resolve_mesh_reference(uri, model_dir, package_paths, "visual mesh")
        except ValueError:
            continue  # an unknown package: Drake names it when it parses the file
        if not path.is_file():
            continue  # likewise for a missing file
        found.append(_Visual(element, is_sdf, path, digest(str(path.resolve()), path.read_bytes())))
    return found


def obj_text(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> str:
    """Wavefront OBJ text of a triangle mesh with one normal per vertex (module doc).

    Args:
        vertices: (V, 3) positions, in the mesh's units.
        faces: (F, 3) vertex indices (0-based), counter-clockwise seen from outside.
        normals: (V, 3) unit vertex normals.
    """
    digits = COORDINATE_DIGITS
    lines = [f"v {x:.{digits}g} {y:.{digits}g} {z:.{digits}g}" for x, y, z in vertices.tolist()]
    lines += [f"vn {x:.3f} {y:.3f} {z:.3f}" for x, y, z in normals.tolist()]
    lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in (faces + 1).tolist()]
    return "\n".join(lines) + "\n"


def _warn_once(package: str, path: Path, reason: str) -> None:
    if package in _WARNED:
        return
    _WARNED.add(package)
    _LOG.warning(
        "the visual mesh %s is kept as it is: %s needs the python package %r "
        "(pip install 'msea_drake[robots]'); a replay may then exceed its size limit",
        path,
        reason,
        package,
    )


def _rewritten(visual: _Visual, budget: int) -> tuple[np.ndarray, ...] | None:
    """(vertices, faces, vertex normals) to write for a candidate, or None to keep its file."""
    import trimesh

    suffix = visual.path.suffix.lower()
    if suffix == ".obj" and b"mtllib" in visual.path.read_bytes():
        return None  # its own materials: an OBJ without them would lose its colours
    try:
        mesh = trimesh.load(str(visual.path), force="mesh")
    except Exception:
        if suffix == ".dae":
            _warn_once("pycollada", visual.path, "reading a DAE file")
            return None
        raise
    if suffix not in CONVERTED_SUFFIXES and len(mesh.faces) <= budget:
        return None
    # One vertex per position: a DAE splits its vertices along normal and
    # texture seams, and decimating across such seams tears the surface
    # (flipped, dark-speckled triangles in the viewer).
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    if len(mesh.faces) > budget:
        try:
            mesh = mesh.simplify_quadric_decimation(face_count=budget)
        except ImportError:
            _warn_once("fast_simplification", visual.path, "simplifying it")
            if suffix not in CONVERTED_SUFFIXES:
                return None
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    return vertices, faces, vertex_normals(vertices, faces)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit normals (V, 3): the area-weighted mean of the faces at each vertex.

    numpy only (trimesh's own needs scipy, which msea_drake does not depend
    on, and logs a traceback without it); a vertex of no face, or of faces
    that cancel, gets +z.
    """
    corners = vertices[faces]  # (F, 3, 3)
    # |cross| is twice the face's area: the weight.
    face_normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals = np.zeros_like(vertices)
    for corner in range(3):
        np.add.at(normals, faces[:, corner], face_normals)
    length = np.linalg.norm(normals, axis=1)
    unit = np.tile([0.0, 0.0, 1.0], (len(vertices), 1))
    summed = length > 0.0
    unit[summed] = normals[summed] / length[summed, None]
    return unit


def prepare_visual_meshes(
    model_path,
    package_paths: Mapping[str, Path],
    triangle_budget: int = VISUAL_TRIANGLE_BUDGET,
    cache_directory: Path | None = None,
) -> Path:
    """A copy of a model file whose STL and heavy visual meshes are cached OBJ files.

    Args:
        model_path: an existing ``.urdf`` or ``.sdf`` file (the one Drake
            will parse: the user's, or its collision-prepared copy).
        package_paths: package name -> folder, to resolve ``package://``
            (and SDFormat ``model://``) visual meshes.
        triangle_budget: > 0, the most triangles a rewritten visual mesh has.
        cache_directory: where the files go; default
            :func:`msea_drake.robots.collision.default_cache_directory`.

    Returns:
        ``model_path`` itself when it has no STL, DAE or OBJ visual mesh;
        otherwise its copy in ``cache_directory/models`` (rewritten meshes in
        ``cache_directory/visual_meshes``), also when no mesh needed a change,
        so that the next call loads no mesh to find that out.

    Raises:
        ValueError: a budget that is not a positive integer.
    """
    if isinstance(triangle_budget, bool) or not isinstance(triangle_budget, int):
        raise ValueError(f"triangle_budget = {triangle_budget!r}: it must be an integer")
    if triangle_budget < 1:
        raise ValueError(f"triangle_budget = {triangle_budget!r}: it must be at least 1")
    model = Path(model_path).resolve()
    is_sdf = model.suffix.lower() == ".sdf"
    content = model.read_bytes()
    root = ElementTree.fromstring(content)
    visuals = _visual_meshes(root, is_sdf, model.parent, package_paths)
    if not visuals:
        return model
    cache = Path(cache_directory) if cache_directory is not None else default_cache_directory()
    versions = _cache_versions()
    key = digest(
        str(CACHE_FORMAT_VERSION),
        versions,
        str(model),
        content,
        str(triangle_budget),
        *(visual.content_digest for visual in visuals),
    )
    stem = f"{model.stem}-visuals-{triangle_budget}-{key[:HASH_PREFIX_CHARS]}"
    output = cache / "models" / f"{stem}{model.suffix}"
    if output.is_file():
        return output
    for visual in visuals:
        mesh_file = visual.mesh_file(cache, triangle_budget, versions)
        if not mesh_file.is_file():
            mesh = _rewritten(visual, triangle_budget)
            if mesh is None:
                continue
            write_atomic(mesh_file, obj_text(*mesh))
        visual.point_to(mesh_file)
    make_references_absolute(root, is_sdf, model.parent)
    register_namespaces(model)
    text = ElementTree.tostring(root, encoding="unicode", xml_declaration=False)
    write_atomic(output, '<?xml version="1.0"?>\n' + text + "\n")
    return output
