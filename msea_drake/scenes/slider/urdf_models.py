"""The slider scene's URDFs: the robot and obstacle models with the config's numbers written in.

:func:`robot_urdf_text` and :func:`obstacle_urdf_text` parse
``urdf/slider_robot.urdf`` and ``urdf/obstacle.urdf`` and write in the
config's mass, inertia, effort limit, joint origin and PD gains. Moved from
``msea_drake.scenes.slider.world``, which re-exports them.
"""

import xml.etree.ElementTree as ElementTree
from pathlib import Path

from msea_drake.models import urdf_directory
from msea_drake.scenes.slider.world_config import (
    OBSTACLE_CUBE_EDGE_M,
    ROBOT_SPHERE_RADIUS_M,
    SliderSceneConfig,
)

#: Folder holding the default URDFs (the repository's ``urdf/``).
DEFAULT_URDF_DIRECTORY = urdf_directory()
ROBOT_URDF_FILENAME = "slider_robot.urdf"
OBSTACLE_URDF_FILENAME = "obstacle.urdf"


_DRAKE_NAMESPACE = "http://drake.mit.edu"
ElementTree.register_namespace("drake", _DRAKE_NAMESPACE)


def _drake_tag(name: str) -> str:
    return f"{{{_DRAKE_NAMESPACE}}}{name}"


def _set_value(element: ElementTree.Element, path: str, value: float) -> None:
    found = element.find(path)
    if found is None:
        raise ValueError(f"URDF element {path!r} not found")
    found.set("value", repr(float(value)))


def _rewrite_inertia(root: ElementTree.Element, *, mass_kg: float, inertia_per_kg_m2: float):
    inertial = root.find("link/inertial")
    if inertial is None:
        raise ValueError("URDF link/inertial not found")
    _set_value(inertial, "mass", mass_kg)
    inertia = inertial.find("inertia")
    if inertia is None:
        raise ValueError("URDF link/inertial/inertia not found")
    moment_kg_m2 = repr(mass_kg * inertia_per_kg_m2)
    for axis in ("ixx", "iyy", "izz"):
        inertia.set(axis, moment_kg_m2)


def robot_urdf_text(
    config: SliderSceneConfig, urdf_directory: Path = DEFAULT_URDF_DIRECTORY
) -> str:
    """The robot URDF with the config's mass and effort limit written in.

    Args:
        config: Scene parameters.
        urdf_directory: Folder holding ``slider_robot.urdf``.

    Returns:
        URDF text for ``Parser.AddModelsFromString(text, "urdf")``.
    """
    root = ElementTree.parse(urdf_directory / ROBOT_URDF_FILENAME).getroot()
    _rewrite_inertia(
        root, mass_kg=config.robot_mass_kg, inertia_per_kg_m2=0.4 * ROBOT_SPHERE_RADIUS_M**2
    )
    limit = root.find("joint/limit")
    if limit is None:
        raise ValueError("URDF robot joint/limit not found")
    limit.set("effort", repr(config.max_force_N))
    return ElementTree.tostring(root, encoding="unicode")


def obstacle_urdf_text(
    config: SliderSceneConfig,
    urdf_directory: Path = DEFAULT_URDF_DIRECTORY,
    *,
    index: int = 0,
) -> str:
    """An obstacle URDF with the config's mass, joint origin and PD gains.

    Args:
        config: Scene parameters.
        urdf_directory: Folder holding ``obstacle.urdf``.
        index: which obstacle (0: the first, ``config.obstacle_path``).

    Returns:
        URDF text for ``Parser.AddModelsFromString(text, "urdf")``.
    """
    root = ElementTree.parse(urdf_directory / OBSTACLE_URDF_FILENAME).getroot()
    if index > 0:
        root.set("name", f"obstacle_{index}")
    _rewrite_inertia(
        root,
        mass_kg=config.obstacle_masses_kg[index],
        inertia_per_kg_m2=OBSTACLE_CUBE_EDGE_M**2 / 6.0,
    )
    origin = root.find("joint/origin")
    if origin is None:
        raise ValueError("URDF obstacle joint/origin not found")
    origin.set("xyz", f"{config.obstacle_paths[index].offset_m!r} 0 0")
    gains = root.find(f"transmission/actuator/{_drake_tag('controller_gains')}")
    if gains is None:
        raise ValueError("URDF obstacle drake:controller_gains not found")
    gains.set("p", repr(config.obstacle_position_gain_N_per_m))
    gains.set("d", repr(config.obstacle_velocity_gain_N_s_per_m))
    return ElementTree.tostring(root, encoding="unicode")
