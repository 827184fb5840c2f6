"""What a remote controller must know of the arm station, from the scenario alone.

The station's port contract (``msea_drake.scenes.arm.station``) carries
numbers; reading them needs a little data that is not a port: the robot
geometries the sensor's ``closest_pairs`` index (each one's body and pose on
it), the obstacles' names and body regions, and whether a bubble shape is
sent. In process the station hands them over; a controller in another
process derives them here from the same scenario and the robot's own model
file, without building the world (no table, no person, no sensor). A test
checks that both give the same for every shipped scenario.
"""

import dataclasses

from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from msea_drake.humans.parts import BODY_PREFIX
from msea_drake.robots.model import add_robot_model
from msea_drake.scenes.arm.scenario import ArmScenario


@dataclasses.dataclass(frozen=True)
class StationContract:
    """The station's non-port data (module doc).

    Attributes:
        robot_geometries: per robot collision geometry, in the sensor's index
            order: (robot body name, X_BG its pose in that body's frame).
        obstacle_names: the person's parts, in the sensor's order.
        body_regions: their ISO/TS 15066 body regions, in that order.
        bubble_shape: whether the sensor sends a perceived bubble shape (a
            depth camera).
    """

    robot_geometries: tuple
    obstacle_names: tuple
    body_regions: tuple
    bubble_shape: bool


def robot_sensor_geometries(scenario: ArmScenario) -> tuple:
    """(body name, X_BG) per robot collision geometry, in the station's order.

    The station lists the robot's collision geometries body by body, in the
    model's body order, each body's in registration order; a robot-only plant
    built from the same model lists the same geometries in the same order.
    """
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    robot_model = add_robot_model(plant, scenario.robot)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    geometries = []
    for body_index in plant.GetBodyIndices(robot_model):
        body = plant.get_body(body_index)
        for geometry_id in plant.GetCollisionGeometriesForBody(body):
            geometries.append((body.name(), inspector.GetPoseInFrame(geometry_id)))
    return tuple(geometries)


def station_contract(scenario: ArmScenario) -> StationContract:
    """The station's non-port data of a scenario (module doc)."""
    parts = scenario.scene.parts
    return StationContract(
        robot_geometries=robot_sensor_geometries(scenario),
        # The station's obstacles are the parts' bodies (humans.scene).
        obstacle_names=tuple(f"{BODY_PREFIX}{part.name}" for part in parts),
        body_regions=tuple(part.body_region for part in parts),
        bubble_shape=scenario.sensor.kind == "depth_camera",
    )
