"""Our Panda: its URDF, its published values and its optional real-mesh visuals.

The default robot of the arm scene (``msea_drake.scenes.arm.world``):
``urdf/panda.urdf``, its home posture and its joint position and torque
limits, and the URDF with the real Panda meshes of the optional
``example-robot-data`` package as visuals (:func:`panda_urdf_text`). Moved
from ``msea_drake.scenes.arm.world``, which re-exports them.
"""

import importlib.metadata
import math
import xml.etree.ElementTree as ElementTree
from pathlib import Path

from msea_drake.models import urdf_directory
from msea_drake.robots.model import RobotModelConfig

#: Folder holding the default URDFs (the repository's ``urdf/``).
DEFAULT_URDF_DIRECTORY = urdf_directory()
PANDA_URDF_FILENAME = "panda.urdf"

#: The default robot (``robot.model``), our own Panda; the figures below are
#: its published values, which the tests compare with what the model says.
PANDA_MODEL = RobotModelConfig().model
#: Franka's "ready" posture (rad): TCP at (0.307, 0, 0.487) m, pointing down.
PANDA_HOME_POSITION_RAD = RobotModelConfig().home_position_rad
#: Joint position limits (rad) of urdf/panda.urdf (Franka's published values).
PANDA_POSITION_LIMITS_RAD = (
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
)
#: Joint torque limits (N m) of urdf/panda.urdf.
PANDA_TORQUE_LIMITS_N_M = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
#: Links whose visuals ``mesh_visuals`` swaps for the real meshes.
PANDA_MESH_LINKS = (*(f"panda_link{index}" for index in range(8)), "panda_hand")

MESH_VISUAL_CHOICES = ("capsules", "meshes", "auto")

#: Distribution and folder of the optional real Panda meshes (``[meshes]`` extra).
_MESH_DISTRIBUTION = "example-robot-data"
_MESH_FOLDER = "cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual"
_DRAKE_NAMESPACE = "http://drake.mit.edu"


def panda_mesh_directory() -> Path | None:
    """Folder of the real Panda visual meshes, or None if not installed.

    They come with the optional ``example-robot-data`` package
    (``pip install msea_drake[meshes]``); nothing but the visuals uses them.
    """
    try:
        distribution = importlib.metadata.distribution(_MESH_DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return None
    folder = Path(str(distribution.locate_file(_MESH_FOLDER)))
    if not (folder / "link0.dae").is_file():
        return None
    return folder


def panda_urdf_text(
    mesh_directory: Path | None = None, urdf_directory: Path = DEFAULT_URDF_DIRECTORY
) -> str:
    """The Panda URDF, optionally with the real meshes as visuals.

    Args:
        mesh_directory: None: keep the capsule visuals. Otherwise a folder
            with ``link0.dae`` ... ``link7.dae`` and ``hand.dae`` (see
            :func:`panda_mesh_directory`); each link's visuals are replaced
            by its mesh (the meshes are drawn in the link frames; the fixed
            fingers are drawn closed). Collision geometry is
            unchanged.
        urdf_directory: Folder holding ``panda.urdf``.

    Returns:
        URDF text for ``Parser.AddModelsFromString(text, "urdf")``.
    """
    path = urdf_directory / PANDA_URDF_FILENAME
    if mesh_directory is None:
        return path.read_text()
    ElementTree.register_namespace("drake", _DRAKE_NAMESPACE)
    root = ElementTree.parse(path).getroot()
    for link in root.findall("link"):
        name = link.get("name")
        if name not in PANDA_MESH_LINKS:
            continue
        for visual in link.findall("visual"):
            link.remove(visual)
        mesh_name = "hand.dae" if name == "panda_hand" else f"{name.removeprefix('panda_')}.dae"
        visual = ElementTree.SubElement(link, "visual", name=f"{name}_mesh")
        geometry = ElementTree.SubElement(visual, "geometry")
        mesh_path = (Path(mesh_directory) / mesh_name).resolve()
        ElementTree.SubElement(geometry, "mesh", filename=mesh_path.as_uri())
        if name == "panda_hand":
            # The fixed fingers, closed, where Franka's finger joints sit.
            finger_uri = (Path(mesh_directory) / "finger.dae").resolve().as_uri()
            for side, yaw in (("left", "0"), ("right", repr(math.pi))):
                finger = ElementTree.SubElement(link, "visual", name=f"{name}_{side}_finger")
                ElementTree.SubElement(finger, "origin", xyz="0 0 0.0584", rpy=f"0 0 {yaw}")
                finger_geometry = ElementTree.SubElement(finger, "geometry")
                ElementTree.SubElement(finger_geometry, "mesh", filename=finger_uri)
    return ElementTree.tostring(root, encoding="unicode")


def _resolve_mesh_directory(choice: str) -> Path | None:
    if choice == "capsules":
        return None
    directory = panda_mesh_directory()
    if directory is None and choice == "meshes":
        raise ValueError(
            "mesh_visuals = 'meshes' is not allowed: the optional package "
            f"{_MESH_DISTRIBUTION!r} is not installed (pip install msea_drake[meshes])"
        )
    return directory
