"""Collision geometry of third-party robot models (msea_drake.robots.collision).

The example-robot-data tests skip without that optional package, except under
``CI=true`` where its absence fails (as the browser tests do for Chromium).
"""

import importlib.metadata
import math
import os
import threading
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st
from pydrake.geometry import Box, Capsule, Convex, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import DiagramBuilder

from msea_drake.robots import collision as collision_module
from msea_drake.robots.collision import (
    COLLISION_CHOICES,
    DRAKE_MESH_EXTENSIONS,
    capsule_fit,
    default_cache_directory,
    prepare_model_file,
)

PACKAGE = "test_pkg"
BOX_EXTENTS_M = (0.1, 0.2, 0.3)
BOX_XYZ, BOX_RPY = (0.01, -0.02, 0.05), (0.3, -0.2, 0.7)
CYLINDER_RADIUS_M, CYLINDER_HEIGHT_M = 0.04, 0.25
CYLINDER_SCALE = (1.0, 1.0, 1.5)
CYLINDER_XYZ, CYLINDER_RPY = (0.0, 0.0, 0.2), (math.pi / 2, 0.0, 0.1)


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------


def segment_distances(points, center, axis, length):
    """Distance of each point to the segment center +- axis * length / 2."""
    relative = np.asarray(points, float) - center
    t = np.clip(relative @ axis, -0.5 * length, 0.5 * length)
    return np.linalg.norm(relative - np.outer(t, axis), axis=1)


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def cylinder_surface_points(radius, length, n_around=64, n_along=21):
    angles = np.linspace(0.0, 2 * math.pi, n_around, endpoint=False)
    heights = np.linspace(-0.5 * length, 0.5 * length, n_along)
    ring = np.column_stack((radius * np.cos(angles), radius * np.sin(angles)))
    return np.vstack([np.column_stack((ring, np.full(n_around, z))) for z in heights])


def parse(path, package_paths=None):
    """Parses ``path`` into a plant with a SceneGraph (as the scenes do) and finalizes it."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    parser = Parser(plant)
    for name, folder in (package_paths or {}).items():
        parser.package_map().Add(name, str(folder))
    parser.AddModels(str(path))
    plant.Finalize()
    return plant, scene_graph


def collision_shapes(plant, scene_graph, body_name):
    """[(shape, X_BG)] of the body's collision geometries."""
    inspector = scene_graph.model_inspector()
    body = plant.GetBodyByName(body_name)
    return [
        (inspector.GetShape(geometry_id), inspector.GetPoseInFrame(geometry_id))
        for geometry_id in plant.GetCollisionGeometriesForBody(body)
    ]


def transform(xyz, rpy):
    return RigidTransform(RollPitchYaw(rpy), np.array(xyz))


def hull_contains(convex, points, tolerance=1e-9):
    surface = convex.GetConvexHull()
    for face in range(surface.num_elements()):
        normal = surface.face_normal(face)
        on_face = surface.vertex(surface.element(face).vertex(0))
        if np.max((points - on_face) @ normal) > tolerance:
            return False
    return True


def hull_vertices(convex):
    surface = convex.GetConvexHull()
    return np.array([surface.vertex(i) for i in range(surface.num_vertices())])


# --------------------------------------------------------------------------
# capsule_fit
# --------------------------------------------------------------------------


def test_capsule_fit_of_a_sampled_cylinder_is_tight():
    rng = np.random.default_rng(1)
    radius, length = 0.05, 0.3
    for _ in range(5):
        rotation, offset = random_rotation(rng), rng.normal(size=3)
        points = cylinder_surface_points(radius, length) @ rotation.T + offset
        center, axis, fit_radius, fit_length = capsule_fit(points)
        assert np.max(segment_distances(points, center, axis, fit_length)) <= fit_radius + 1e-9
        assert fit_radius == pytest.approx(radius, rel=0.02)
        assert fit_length == pytest.approx(length, rel=0.02)
        assert abs(axis @ rotation[:, 2]) == pytest.approx(1.0, abs=1e-9)
        assert np.linalg.norm(center - offset) < 1e-7


def test_capsule_fit_of_a_box_and_a_sphere_contains_them():
    rng = np.random.default_rng(2)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    box = rng.uniform(-1, 1, size=(500, 3))
    box = np.vstack((box, corners)) * np.array([0.05, 0.1, 0.4])
    center, axis, radius, length = capsule_fit(box)
    assert np.max(segment_distances(box, center, axis, length)) <= radius + 1e-9
    assert abs(axis[2]) == pytest.approx(1.0, abs=1e-3)  # along the long side (PCA of samples)
    # The 8 corners (a box's hull vertices, what prepare_model_file passes):
    # the principal axes are exact and the capsule is the tightest along z.
    corners = corners * np.array([0.05, 0.1, 0.4])
    center, axis, radius, length = capsule_fit(corners)
    assert np.max(segment_distances(corners, center, axis, length)) <= radius + 1e-9
    assert abs(axis[2]) == pytest.approx(1.0, abs=1e-12)
    assert radius == pytest.approx(math.hypot(0.05, 0.1), rel=1e-6)
    assert length == pytest.approx(0.8, rel=1e-6)

    directions = rng.normal(size=(2000, 3))
    sphere = 0.2 * directions / np.linalg.norm(directions, axis=1, keepdims=True) + 1.0
    center, axis, radius, length = capsule_fit(sphere)
    assert np.max(segment_distances(sphere, center, axis, length)) <= radius + 1e-9
    volume = math.pi * radius**2 * length + 4 / 3 * math.pi * radius**3
    assert volume <= 1.1 * 4 / 3 * math.pi * 0.2**3


def test_capsule_fit_of_degenerate_point_sets():
    center, _, radius, length = capsule_fit(np.array([[1.0, 2.0, 3.0]]))
    assert (radius, length) == (0.0, 0.0) and np.allclose(center, [1, 2, 3])
    line = np.outer(np.linspace(0, 1, 7), [1.0, 1.0, 0.0])
    center, axis, radius, length = capsule_fit(line)
    assert radius == pytest.approx(0.0, abs=1e-12)
    assert length == pytest.approx(math.sqrt(2))
    assert np.max(segment_distances(line, center, axis, length)) <= radius + 1e-9


@pytest.mark.parametrize(
    "points", [np.zeros((0, 3)), np.zeros((4, 2)), np.array([[0.0, math.nan, 0.0]])]
)
def test_capsule_fit_refuses_bad_points(points):
    with pytest.raises(ValueError, match="points_m"):
        capsule_fit(points)


@given(
    seed=st.integers(0, 2**32 - 1),
    count=st.integers(1, 60),
    stretch=st.tuples(*[st.floats(1e-3, 10.0)] * 3),
)
def test_capsule_fit_contains_every_point(seed, count, stretch):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(count, 3)) * np.array(stretch)
    points = points @ random_rotation(rng).T + rng.normal(size=3)
    center, axis, radius, length = capsule_fit(points)
    assert np.linalg.norm(axis) == pytest.approx(1.0)
    assert radius >= 0.0 and length >= 0.0
    scale = 1.0 + float(np.abs(points).max())
    distances = segment_distances(points, center, axis, length)
    assert np.max(distances) <= radius + 1e-9 * scale


# --------------------------------------------------------------------------
# prepare_model_file on a small URDF
# --------------------------------------------------------------------------


def write_box_stl(path, extents=BOX_EXTENTS_M):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(trimesh.creation.box(extents=extents).export(file_type="stl"))


INERTIAL = (
    '<inertial><mass value="1"/>'
    '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
)
URDF_TEMPLATE = """<?xml version="1.0"?>
<robot name="two_links">
  <link name="base">
    {inertial}
    <visual><geometry><mesh filename="../meshes/box.stl"/></geometry></visual>
    <collision name="base_box">
      <origin xyz="{box_xyz}" rpy="{box_rpy}"/>
      <geometry><mesh filename="package://{package}/meshes/box.stl"/></geometry>
    </collision>
  </link>
  <link name="arm">
    {inertial}
    <visual><geometry><mesh filename="package://{package}/meshes/cylinder.stl"/></geometry></visual>
    <collision>
      <origin xyz="{cylinder_xyz}" rpy="{cylinder_rpy}"/>
      <geometry><mesh filename="../meshes/cylinder.STL" scale="{scale}"/></geometry>
    </collision>
    <collision name="arm_block">
      <origin xyz="0 0 -0.1"/>
      <geometry><box size="0.02 0.03 0.04"/></geometry>
    </collision>
  </link>
  <joint name="joint" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
</robot>
"""


def numbers(values):
    return " ".join(repr(v) for v in values)


@pytest.fixture
def robot(tmp_path):
    """(model path, package paths, cache folder) of a two-link URDF with STL meshes."""
    package = tmp_path / "pkg"
    write_box_stl(package / "meshes" / "box.stl")
    cylinder = trimesh.creation.cylinder(
        radius=CYLINDER_RADIUS_M, height=CYLINDER_HEIGHT_M, sections=32
    )
    (package / "meshes" / "cylinder.STL").write_bytes(cylinder.export(file_type="stl"))
    (package / "meshes" / "cylinder.stl").write_bytes(cylinder.export(file_type="stl"))
    model = package / "urdf" / "robot.urdf"
    model.parent.mkdir()
    model.write_text(
        URDF_TEMPLATE.format(
            package=PACKAGE,
            inertial=INERTIAL,
            box_xyz=numbers(BOX_XYZ),
            box_rpy=numbers(BOX_RPY),
            cylinder_xyz=numbers(CYLINDER_XYZ),
            cylinder_rpy=numbers(CYLINDER_RPY),
            scale=numbers(CYLINDER_SCALE),
        )
    )
    return model, {PACKAGE: package}, tmp_path / "cache"


def stl_vertices(path, scale=(1.0, 1.0, 1.0)):
    return np.asarray(trimesh.load(str(path), force="mesh").vertices) * np.array(scale)


def test_choices_are_as_published():
    assert COLLISION_CHOICES == ("convex_hull", "capsules", "as_is")
    assert DRAKE_MESH_EXTENSIONS == (".obj", ".vtk", ".gltf")


def test_as_is_returns_the_model_and_drake_refuses_it(robot):
    model, packages, cache = robot
    assert prepare_model_file(model, packages, "as_is", cache) == model
    assert not cache.exists()
    with pytest.raises(RuntimeError, match=r"\.stl"):
        parse(model, packages)


def test_convex_hull_contains_the_meshes(robot):
    model, packages, cache = robot
    path = prepare_model_file(model, packages, "convex_hull", cache)
    assert path.parent == cache / "models" and path.suffix == ".urdf"
    text = path.read_text()
    assert "../meshes" not in text  # the relative visual path became absolute
    assert f"package://{PACKAGE}/meshes/cylinder.stl" in text  # package:// stays
    plant, scene_graph = parse(path, packages)

    ((shape, X_BG),) = collision_shapes(plant, scene_graph, "base")
    assert isinstance(shape, Convex) and shape.extension() == ".obj"
    assert X_BG.IsNearlyEqualTo(transform(BOX_XYZ, BOX_RPY), 1e-12)
    box = stl_vertices(packages[PACKAGE] / "meshes" / "box.stl")
    assert hull_contains(shape, box)
    assert np.allclose(np.sort(hull_vertices(shape), axis=0), np.sort(box, axis=0))

    shapes = collision_shapes(plant, scene_graph, "arm")
    assert sorted(type(s).__name__ for s, _ in shapes) == ["Box", "Convex"]
    shape, X_BG = next((s, X) for s, X in shapes if isinstance(s, Convex))
    assert X_BG.IsNearlyEqualTo(transform(CYLINDER_XYZ, CYLINDER_RPY), 1e-12)
    cylinder = stl_vertices(packages[PACKAGE] / "meshes" / "cylinder.STL", CYLINDER_SCALE)
    assert hull_contains(shape, cylinder)
    extent = hull_vertices(shape).max(axis=0) - hull_vertices(shape).min(axis=0)
    assert extent[2] == pytest.approx(CYLINDER_HEIGHT_M * CYLINDER_SCALE[2])


def test_capsules_contain_the_meshes_in_the_link_frame(robot):
    model, packages, cache = robot
    path = prepare_model_file(model, packages, "capsules", cache)
    assert 'xmlns:drake="http://drake.mit.edu"' in path.read_text()
    plant, scene_graph = parse(path, packages)
    meshes = packages[PACKAGE] / "meshes"
    cases = {
        "base": (stl_vertices(meshes / "box.stl"), transform(BOX_XYZ, BOX_RPY)),
        "arm": (
            stl_vertices(meshes / "cylinder.STL", CYLINDER_SCALE),
            transform(CYLINDER_XYZ, CYLINDER_RPY),
        ),
    }
    for link, (vertices, X_BM) in cases.items():
        shapes = collision_shapes(plant, scene_graph, link)
        capsules = [(s, X) for s, X in shapes if isinstance(s, Capsule)]
        assert len(capsules) == 1
        shape, X_BG = capsules[0]
        p_GV = (X_BG.inverse() @ X_BM).multiply(vertices.T).T
        distances = segment_distances(p_GV, np.zeros(3), np.array([0, 0, 1.0]), shape.length())
        assert np.max(distances) <= shape.radius() + 1e-9
        if link == "arm":  # the scaled cylinder: a tight fit, the box primitive kept
            assert shape.radius() == pytest.approx(CYLINDER_RADIUS_M, rel=0.02)
            assert shape.length() == pytest.approx(CYLINDER_HEIGHT_M * 1.5, rel=0.02)
            (block, X_BB) = next((s, X) for s, X in shapes if isinstance(s, Box))
            assert np.allclose(block.size(), [0.02, 0.03, 0.04])
            assert np.allclose(X_BB.translation(), [0, 0, -0.1])
            assert len(shapes) == 2


def test_several_meshes_on_one_link_become_one_capsule(tmp_path):
    meshes = tmp_path / "meshes"
    write_box_stl(meshes / "a.stl", (0.05, 0.05, 0.05))
    model = tmp_path / "robot.urdf"
    model.write_text(
        """<robot name="r"><link name="l">
        <collision name="c1"><origin xyz="0 0 -0.2"/>
          <geometry><mesh filename="meshes/a.stl"/></geometry></collision>
        <collision name="c2"><origin xyz="0 0 0.2"/>
          <geometry><mesh filename="meshes/a.stl"/></geometry></collision>
        <collision name="c3"><geometry><sphere radius="0.01"/></geometry></collision>
        </link></robot>"""
    )
    path = prepare_model_file(model, {}, "capsules", tmp_path / "cache")
    plant, scene_graph = parse(path)
    shapes = collision_shapes(plant, scene_graph, "l")
    assert sorted(type(s).__name__ for s, _ in shapes) == ["Capsule", "Sphere"]
    capsule, X_BG = next((s, X) for s, X in shapes if isinstance(s, Capsule))
    assert abs(X_BG.rotation().col(2)[2]) == pytest.approx(1.0)
    assert capsule.length() == pytest.approx(0.4 + 0.05, rel=1e-6)  # corners touch the caps
    assert capsule.radius() == pytest.approx(0.025 * math.sqrt(2), rel=1e-6)


@pytest.mark.parametrize("zero_length", [False, True])
def test_a_compact_mesh_is_contained_and_length_zero_is_a_sphere(
    monkeypatch, tmp_path, zero_length
):
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    (tmp_path / "ball.stl").write_bytes(sphere.export(file_type="stl"))
    model = tmp_path / "robot.urdf"
    model.write_text(
        '<robot name="r"><link name="l"><collision><origin xyz="0.1 0 0"/><geometry>'
        '<mesh filename="ball.stl"/></geometry></collision></link></robot>'
    )
    if zero_length:  # capsule_fit's a > b case: Drake's capsule needs a length > 0

        def fit_without_length(points):
            center, axis, radius, _ = capsule_fit(points)
            return center, axis, radius + 1e-3, 0.0

        monkeypatch.setattr(collision_module, "capsule_fit", fit_without_length)
    path = prepare_model_file(model, {}, "capsules", tmp_path / f"cache{zero_length}")
    plant, scene_graph = parse(path)
    ((shape, X_BG),) = collision_shapes(plant, scene_graph, "l")
    p_BV = stl_vertices(tmp_path / "ball.stl") + np.array([0.1, 0.0, 0.0])
    p_GV = X_BG.inverse().multiply(p_BV.T).T
    assert shape.radius() <= 0.05 + 1e-3 + 1e-9
    if isinstance(shape, Sphere):  # the fit of a ball may already have length 0
        assert np.max(np.linalg.norm(p_GV, axis=1)) <= shape.radius() + 1e-9
    else:
        assert not zero_length and isinstance(shape, Capsule)
        distances = segment_distances(p_GV, np.zeros(3), np.array([0, 0, 1.0]), shape.length())
        assert np.max(distances) <= shape.radius() + 1e-9


def test_accepted_meshes_and_primitives_are_left_alone(tmp_path):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n")
    model = tmp_path / "robot.urdf"
    model.write_text(
        '<robot name="r"><link name="l"><collision><geometry><mesh filename="m.OBJ"/>'
        '</geometry></collision><collision><geometry><box size="1 1 1"/></geometry>'
        "</collision></link></robot>"
    )
    for choice in COLLISION_CHOICES:
        assert prepare_model_file(model, {}, choice, tmp_path / "cache") == model
    assert not (tmp_path / "cache").exists()


def test_sdformat_convex_hull(tmp_path):
    write_box_stl(tmp_path / "meshes" / "box.stl")
    model = tmp_path / "robot.sdf"
    model.write_text(
        """<?xml version="1.0"?>
<sdf version="1.7"><model name="m"><link name="l">
  <visual name="v"><geometry><mesh><uri>meshes/box.stl</uri></mesh></geometry></visual>
  <collision name="c"><pose>0.1 0 0 0 0 0</pose>
    <geometry><mesh><uri>meshes/box.stl</uri><scale>2 1 1</scale></mesh></geometry>
  </collision>
</link></model></sdf>
"""
    )
    with pytest.raises(RuntimeError, match=r"\.stl"):
        parse(model)
    path = prepare_model_file(model, {}, "convex_hull", tmp_path / "cache")
    plant, scene_graph = parse(path)
    ((shape, X_BG),) = collision_shapes(plant, scene_graph, "l")
    assert isinstance(shape, Convex)
    assert np.allclose(X_BG.translation(), [0.1, 0, 0])
    assert hull_contains(shape, stl_vertices(tmp_path / "meshes" / "box.stl", (2, 1, 1)))
    with pytest.raises(ValueError, match=r"robot\.collision = 'capsules' is not allowed"):
        prepare_model_file(model, {}, "capsules", tmp_path / "cache")


# --------------------------------------------------------------------------
# errors
# --------------------------------------------------------------------------


def test_bad_choice_and_missing_model(robot, tmp_path):
    model, packages, cache = robot
    with pytest.raises(ValueError, match=r"robot.collision = 'x' is not allowed: it must be one"):
        prepare_model_file(model, packages, "x", cache)
    with pytest.raises(ValueError, match=r"robot.model = '.*nothing.urdf' is not allowed"):
        prepare_model_file(tmp_path / "nothing.urdf", packages, "convex_hull", cache)
    (tmp_path / "robot.xml").write_text("<robot/>")
    with pytest.raises(ValueError, match=r"robot.model = .* must be one of"):
        prepare_model_file(tmp_path / "robot.xml", packages, "convex_hull", cache)


def test_unknown_package_and_missing_mesh(robot):
    model, packages, cache = robot
    with pytest.raises(ValueError, match=r"package 'test_pkg' is not in robot\.package_paths"):
        prepare_model_file(model, {}, "convex_hull", cache)
    (packages[PACKAGE] / "meshes" / "box.stl").unlink()
    with pytest.raises(ValueError, match=r"link 'base'.*box\.stl.*no such file"):
        prepare_model_file(model, packages, "capsules", cache)


def test_unreadable_mesh_names_link_and_file(robot):
    model, packages, cache = robot
    (packages[PACKAGE] / "meshes" / "cylinder.STL").write_bytes(b"not a mesh at all")
    for choice in ("convex_hull", "capsules"):
        with pytest.raises(ValueError, match=r"link 'arm'.*cylinder\.STL"):
            prepare_model_file(model, packages, choice, cache)


# --------------------------------------------------------------------------
# cache
# --------------------------------------------------------------------------


def test_default_cache_directory(monkeypatch, tmp_path):
    monkeypatch.setenv("MSEA_DRAKE_CACHE", str(tmp_path / "explicit"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_directory() == tmp_path / "explicit"
    monkeypatch.delenv("MSEA_DRAKE_CACHE")
    assert default_cache_directory() == tmp_path / "xdg" / "msea_drake"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_directory() == Path.home() / ".cache" / "msea_drake"


def test_default_cache_directory_is_used(monkeypatch, robot, tmp_path):
    model, packages, _ = robot
    monkeypatch.setenv("MSEA_DRAKE_CACHE", str(tmp_path / "env_cache"))
    path = prepare_model_file(model, packages, "convex_hull")
    assert path.parent == tmp_path / "env_cache" / "models"


def cache_files(cache):
    return {path: path.stat().st_mtime_ns for path in cache.rglob("*") if path.is_file()}


@pytest.mark.parametrize("choice", ["convex_hull", "capsules"])
def test_second_call_converts_nothing(monkeypatch, robot, choice):
    model, packages, cache = robot
    first = prepare_model_file(model, packages, choice, cache)
    written = cache_files(cache)
    assert not any(path.name.endswith(".tmp") for path in written)

    def no_conversion(*_):
        raise AssertionError("the cached call loaded a mesh")

    monkeypatch.setattr(collision_module, "_load_hull", no_conversion)
    assert prepare_model_file(model, packages, choice, cache) == first
    assert cache_files(cache) == written


def test_changed_inputs_give_new_files(robot):
    model, packages, cache = robot
    hull = prepare_model_file(model, packages, "convex_hull", cache)
    capsules = prepare_model_file(model, packages, "capsules", cache)
    assert hull != capsules
    write_box_stl(packages[PACKAGE] / "meshes" / "box.stl", (0.1, 0.2, 0.5))
    changed = prepare_model_file(model, packages, "convex_hull", cache)
    assert changed != hull and hull.is_file()
    plant, scene_graph = parse(changed, packages)
    ((shape, _),) = collision_shapes(plant, scene_graph, "base")
    extent = hull_vertices(shape).max(axis=0) - hull_vertices(shape).min(axis=0)
    assert np.allclose(extent, [0.1, 0.2, 0.5])
    model.write_text(model.read_text().replace('name="joint"', 'name="joint_1"'))
    assert prepare_model_file(model, packages, "convex_hull", cache) != changed


def test_concurrent_calls_agree(robot):
    model, packages, cache = robot
    results, errors = [], []

    def call():
        try:
            results.append(prepare_model_file(model, packages, "convex_hull", cache))
        except Exception as error:  # pragma: no cover - reported below
            errors.append(error)

    threads = [threading.Thread(target=call) for _ in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors and len(set(results)) == 1
    parse(results[0], packages)


# --------------------------------------------------------------------------
# example-robot-data's UR5 and xArm7
# --------------------------------------------------------------------------

EXAMPLE_ROBOT_DATA = "example-robot-data"
REAL_ROBOTS = {
    "ur5": ("robots/ur_description/urdf/ur5_robot.urdf", 6),
    "xarm7": ("robots/xarm_description/urdf/xarm7.urdf", 7),
}


def example_robot_data_folder() -> Path:
    """The package folder, or skips (fails under CI=true) without the package."""
    try:
        distribution = importlib.metadata.distribution(EXAMPLE_ROBOT_DATA)
        folder = Path(str(distribution.locate_file("cmeel.prefix/share/example-robot-data")))
    except importlib.metadata.PackageNotFoundError:
        folder = None
    if folder is None or not (folder / "robots").is_dir():
        message = "optional package example-robot-data is not installed"
        if os.environ.get("CI") == "true":
            pytest.fail(message + " (CI=true: a missing optional part is an error)")
        pytest.skip(message)
    return folder


@pytest.mark.parametrize("choice", ["convex_hull", "capsules"])
@pytest.mark.parametrize("name", sorted(REAL_ROBOTS))
def test_example_robot_data_arms_parse(tmp_path, name, choice):
    folder = example_robot_data_folder()
    relative, num_joints = REAL_ROBOTS[name]
    packages = {EXAMPLE_ROBOT_DATA: folder}
    path = prepare_model_file(folder / relative, packages, choice, tmp_path)
    assert path != folder / relative
    plant, scene_graph = parse(path, packages)
    assert plant.num_positions() == num_joints
    inspector = scene_graph.model_inspector()
    shapes = [
        inspector.GetShape(geometry_id)
        for body_index in range(plant.num_bodies())
        for geometry_id in plant.GetCollisionGeometriesForBody(
            plant.get_body(BodyIndex(body_index))
        )
    ]
    assert len(shapes) >= num_joints
    kinds = (Convex, Box) if choice == "convex_hull" else (Capsule, Sphere, Box)
    assert all(isinstance(shape, kinds) for shape in shapes)
    assert prepare_model_file(folder / relative, packages, choice, tmp_path) == path


def collision_geometry(path, packages):
    """Every collision geometry of the model: [(body, kind, pose, vertices or size)]."""
    plant, scene_graph = parse(path, packages)
    inspector = scene_graph.model_inspector()
    geometry = []
    for body_index in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(body_index))
        for geometry_id in plant.GetCollisionGeometriesForBody(body):
            shape = inspector.GetShape(geometry_id)
            pose = inspector.GetPoseInFrame(geometry_id).GetAsMatrix4()
            if isinstance(shape, Convex):
                size = hull_vertices(shape)
            elif isinstance(shape, Capsule):
                size = np.array([shape.radius(), shape.length()])
            elif isinstance(shape, Sphere):
                size = np.array([shape.radius()])
            else:
                size = np.array([shape.width(), shape.depth(), shape.height()])
            geometry.append((body.name(), type(shape).__name__, pose, size))
    return geometry


@pytest.mark.parametrize("choice", ["convex_hull", "capsules"])
@pytest.mark.parametrize("name", sorted(REAL_ROBOTS))
def test_empty_and_warm_cache_give_identical_collision_geometry(
    tmp_path, monkeypatch, name, choice
):
    """The shipped arms' collision geometry does not depend on what the cache holds.

    A cold cache (a new machine), the same cache warm (the second run) and a
    cache holding files from other library versions (a stale cache) must give
    bit-identical shapes and poses: the key covers every input of the files.
    """
    folder = example_robot_data_folder()
    relative, _ = REAL_ROBOTS[name]
    packages = {EXAMPLE_ROBOT_DATA: folder}
    model = folder / relative

    cold_path = prepare_model_file(model, packages, choice, tmp_path / "cold")
    cold = collision_geometry(cold_path, packages)
    warm_path = prepare_model_file(model, packages, choice, tmp_path / "cold")
    assert warm_path == cold_path
    warm = collision_geometry(warm_path, packages)

    # A stale cache: the same model prepared under other library versions, with
    # its hull files then overwritten by garbage. A key without the versions
    # would read them back.
    stale_cache = tmp_path / "stale"
    with monkeypatch.context() as patch:
        patch.setattr(collision_module, "_version", lambda distribution: "0.0-other")
        stale_path = prepare_model_file(model, packages, choice, stale_cache)
    for mesh in (stale_cache / "meshes").glob("*.obj"):
        mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    fresh_path = prepare_model_file(model, packages, choice, stale_cache)
    assert fresh_path != stale_path
    fresh = collision_geometry(fresh_path, packages)

    assert len(cold) >= 6
    for other in (warm, fresh):
        assert len(other) == len(cold)
        for (body, kind, pose, size), (body2, kind2, pose2, size2) in zip(cold, other, strict=True):
            assert (body, kind) == (body2, kind2)
            assert np.array_equal(pose, pose2)
            assert np.array_equal(size, size2)
