"""Visual meshes a replay can hold (msea_drake.robots.visual_meshes; issue 27, section 5).

Heavy visual meshes are simplified to the triangle budget and STL ones
converted to OBJ, once, into a cache keyed by every input; the rest is kept.
Then the issue's case: a Unitree z1 (21 MB of DAE visuals, a 30.7 MB replay
before) records a replay under the limit.
"""

import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest
import trimesh
from test_robots import require_robot_data

from msea_drake.robots import visual_meshes
from msea_drake.robots.visual_meshes import VISUAL_TRIANGLE_BUDGET, prepare_visual_meshes

#: A budget the test meshes exceed: an icosphere of 4 subdivisions has 5120.
BUDGET = 1000

URDF = """<?xml version="1.0"?>
<robot name="meshy">
  <material name="blue"><color rgba="0.1 0.2 0.9 1"/></material>
  <link name="base">
    <visual><geometry><mesh filename="meshes/heavy.obj" scale="2 2 2"/></geometry>
      <material name="blue"/></visual>
    <visual><geometry><mesh filename="meshes/light.obj"/></geometry></visual>
    <visual><geometry><mesh filename="meshes/part.stl"/></geometry></visual>
    <visual><geometry><mesh filename="meshes/own_colours.obj"/></geometry></visual>
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
</robot>
"""


def _obj(mesh: trimesh.Trimesh, header: str = "") -> str:
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    normals = visual_meshes.vertex_normals(vertices, faces)
    return header + visual_meshes.obj_text(vertices, faces, normals)


@pytest.fixture
def model(tmp_path):
    """A URDF with a heavy OBJ, a light OBJ, an STL and an OBJ with its own .mtl."""
    meshes = tmp_path / "model" / "meshes"
    meshes.mkdir(parents=True)
    heavy = trimesh.creation.icosphere(subdivisions=4, radius=0.05)
    (meshes / "heavy.obj").write_text(_obj(heavy))
    (meshes / "light.obj").write_text(_obj(trimesh.creation.box((0.1, 0.1, 0.1))))
    (meshes / "part.stl").write_bytes(
        trimesh.creation.icosphere(subdivisions=2).export(file_type="stl")
    )
    (meshes / "own_colours.obj").write_text(_obj(heavy, "mtllib own_colours.mtl\n"))
    path = tmp_path / "model" / "meshy.urdf"
    path.write_text(URDF)
    return path


def _visual_meshes(path) -> list:
    """The prepared file's visual <mesh> elements, in order."""
    root = ElementTree.parse(path).getroot()
    return [visual.find("geometry/mesh") for visual in root.iter("visual")]


def _faces(path) -> int:
    return len(trimesh.load(str(path), force="mesh").faces)


def test_heavy_and_stl_meshes_are_rewritten_and_the_rest_kept(model, tmp_path):
    prepared = prepare_visual_meshes(model, {}, BUDGET, tmp_path / "cache")
    assert prepared.parent == tmp_path / "cache" / "models"
    heavy, light, part, own, box = _visual_meshes(prepared)
    meshes = model.parent / "meshes"
    # Over the budget: simplified to it, in the cache; scale and material kept.
    assert heavy.get("filename").startswith(str(tmp_path / "cache" / "visual_meshes"))
    assert 0.9 * BUDGET <= _faces(heavy.get("filename")) <= BUDGET
    assert heavy.get("scale") == "2 2 2"
    assert ElementTree.parse(prepared).getroot().find("link/visual/material").get("name") == "blue"
    # The shape is kept: the simplified sphere's extent within 2 % of the original's.
    original = trimesh.load(str(meshes / "heavy.obj"), force="mesh")
    simplified = trimesh.load(heavy.get("filename"), force="mesh")
    np.testing.assert_allclose(simplified.extents, original.extents, rtol=0.02)
    # Within the budget: kept (as an absolute path: the copy is in the cache).
    assert light.get("filename") == str((meshes / "light.obj").resolve())
    # An STL within the budget: converted, every triangle kept.
    assert part.get("filename").endswith(".obj")
    assert _faces(part.get("filename")) == _faces(meshes / "part.stl")
    # Its own materials: kept, though over the budget.
    assert own.get("filename") == str((meshes / "own_colours.obj").resolve())
    assert box is None


def test_the_written_meshes_have_outward_normals_a_depth_renderer_accepts(model, tmp_path):
    """RenderEngineVtk (a depth camera's renderer) refuses an OBJ without normals."""
    from pydrake.geometry import (
        GeometryInstance,
        MakeRenderEngineVtk,
        Mesh,
        PerceptionProperties,
        RenderEngineVtkParams,
        RenderLabel,
        SceneGraph,
    )
    from pydrake.math import RigidTransform

    prepared = prepare_visual_meshes(model, {}, BUDGET, tmp_path / "cache")
    heavy = trimesh.load(_visual_meshes(prepared)[0].get("filename"), force="mesh", process=False)
    normals = np.asarray(heavy.vertex_normals)  # as read from the file's vn lines
    radial = heavy.vertices / np.linalg.norm(heavy.vertices, axis=1)[:, None]
    assert np.min(np.einsum("ij,ij->i", normals, radial)) > 0.9  # a sphere's: outward
    scene_graph = SceneGraph()
    scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    source = scene_graph.RegisterSource("test")
    for index, mesh in enumerate(_visual_meshes(prepared)[:3]):
        instance = GeometryInstance(RigidTransform(), Mesh(mesh.get("filename")), f"g{index}")
        properties = PerceptionProperties()
        properties.AddProperty("label", "id", RenderLabel(5))
        instance.set_perception_properties(properties)
        scene_graph.RegisterAnchoredGeometry(source, instance)  # raises if refused


def test_a_model_without_such_meshes_is_returned_as_it_is(tmp_path):
    path = tmp_path / "boxes.urdf"
    path.write_text(
        '<robot name="boxes"><link name="a"><visual><geometry><box size="1 1 1"/></geometry>'
        "</visual></link></robot>"
    )
    assert prepare_visual_meshes(path, {}, BUDGET, tmp_path / "cache") == path.resolve()
    assert not (tmp_path / "cache").exists()


def test_the_cache_is_keyed_by_every_input(model, tmp_path, monkeypatch):
    cold = prepare_visual_meshes(model, {}, BUDGET, tmp_path / "a")
    other = prepare_visual_meshes(model, {}, BUDGET, tmp_path / "b")
    # Two empty caches give the same files, byte for byte.
    assert cold.name == other.name
    names = [Path(mesh.get("filename")).name for mesh in _visual_meshes(cold)[:4]]
    assert names == [Path(mesh.get("filename")).name for mesh in _visual_meshes(other)[:4]]
    written = sorted((tmp_path / "a" / "visual_meshes").iterdir())
    assert len(written) == 2  # the heavy OBJ and the STL
    for path in written:
        assert path.read_bytes() == (tmp_path / "b" / "visual_meshes" / path.name).read_bytes()

    # A warm cache loads no mesh and gives the same file.
    def no_loading(*args, **kwargs):
        raise AssertionError("a mesh was loaded from a warm cache")

    with monkeypatch.context() as patch:
        patch.setattr(trimesh, "load", no_loading)
        assert prepare_visual_meshes(model, {}, BUDGET, tmp_path / "a") == cold

    # Another budget: other files, with fewer triangles.
    smaller = prepare_visual_meshes(model, {}, BUDGET // 2, tmp_path / "a")
    assert smaller != cold
    heavy = _visual_meshes(smaller)[0].get("filename")
    assert heavy != _visual_meshes(cold)[0].get("filename")
    assert _faces(heavy) <= BUDGET // 2
    # A changed mesh: another file.
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.07)
    (model.parent / "meshes" / "heavy.obj").write_text(_obj(sphere))
    changed = prepare_visual_meshes(model, {}, BUDGET, tmp_path / "a")
    assert _visual_meshes(changed)[0].get("filename") != _visual_meshes(cold)[0].get("filename")


def test_a_bad_budget_is_refused(model, tmp_path):
    for budget in (0, -5, 2.5, True):
        with pytest.raises(ValueError, match="triangle_budget"):
            prepare_visual_meshes(model, {}, budget, tmp_path / "cache")


def test_without_fast_simplification_a_heavy_mesh_is_kept_and_said_once(
    model, tmp_path, monkeypatch, caplog
):
    def missing(self, *args, **kwargs):
        raise ImportError("No module named 'fast_simplification'")

    monkeypatch.setattr(trimesh.Trimesh, "simplify_quadric_decimation", missing)
    monkeypatch.setattr(visual_meshes, "_WARNED", set())
    caplog.set_level("WARNING", logger=visual_meshes.__name__)
    prepared = prepare_visual_meshes(model, {}, BUDGET, tmp_path / "cache")
    heavy, _, part, _, _ = _visual_meshes(prepared)
    assert heavy.get("filename") == str((model.parent / "meshes" / "heavy.obj").resolve())
    assert part.get("filename").endswith(".obj")  # STL is converted all the same
    prepare_visual_meshes(model, {}, BUDGET - 1, tmp_path / "cache")
    warned = [record.getMessage() for record in caplog.records]
    assert len(warned) == 1 and "'fast_simplification'" in warned[0]


def test_the_default_budget_is_what_the_docs_state():
    docs = (Path(__file__).resolve().parents[1] / "docs" / "robot_checks.md").read_text()
    assert f"{VISUAL_TRIANGLE_BUDGET:,} triangles" in docs


@pytest.mark.slow
def test_the_z1_records_a_replay_under_the_limit(tmp_path, monkeypatch):
    """The issue's case: 21 MB of DAE visuals made a 30.7 MB replay, refused."""
    require_robot_data()
    from msea_drake.cli import main
    from msea_drake.robots.model import package_paths
    from msea_drake.scenes.arm.replay import MAX_REPLAY_BYTES

    cache = tmp_path / "cache"
    monkeypatch.setenv("MSEA_DRAKE_CACHE", str(cache))
    meshes = package_paths()["example-robot-data"] / "robots/z1_description/meshes/visual"
    heavy = [path for path in sorted(meshes.glob("*.dae")) if _faces(path) > VISUAL_TRIANGLE_BUDGET]
    assert len(heavy) >= 5  # so the replay below is small because of them
    file = tmp_path / "z1.yaml"
    file.write_text(
        "extends: arm.yaml\nname: z1\nrobot:\n"
        "  model: package://example-robot-data/robots/z1_description/urdf/z1.urdf\n"
        "  tcp_frame: gripperStator\n"
        "  home_position_rad: [0.0, 1.5, -1.0, -0.5, 0.0, 0.0]\n"
        "reference:\n  orientation_rpy_rad: [0.0, 0.0, 0.0]\n"
    )
    out = tmp_path / "out"
    arguments = ["--controllers", "MSEA", "--duration", "1", "--no-figures", "--out", str(out)]
    code = main(["arm", "--scenario", str(file), *arguments])
    assert code in (0, 3)  # written either way; 3: an unhealthy run (docs/robots.md)
    replay = out / "replay.html"
    assert 1_000_000 < replay.stat().st_size <= MAX_REPLAY_BYTES
    written = sorted((cache / "visual_meshes").glob("*.obj"))
    assert sorted(path.name.split("-")[0] for path in written) == [path.stem for path in heavy]
    for path in written:
        assert _faces(path) <= VISUAL_TRIANGLE_BUDGET
