"""urdf/panda.urdf: loads offline, matches the published kinematics, limits and masses."""

import math
import os
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from msea_drake.scenes.arm.world import (
    DEFAULT_URDF_DIRECTORY,
    PANDA_HOME_POSITION_RAD,
    PANDA_POSITION_LIMITS_RAD,
    PANDA_TORQUE_LIMITS_N_M,
    make_arm_control_plant,
    panda_mesh_directory,
    panda_urdf_text,
)

# Franka's published modified DH parameters (Craig): a_{i-1} (m), d_i (m),
# alpha_{i-1} (rad); the 8th row is the flange.
DH_TABLE = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
    (0.0, 0.107, 0.0),
)
HAND_YAW_RAD = -math.pi / 4
TCP_OFFSET_M = 0.1034
# Gaz et al. 2019 (links 1-7) + Franka hand 0.73 kg + base 0.629769 kg.
EXPECTED_MASS_KG = (
    4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522 + 0.73 + 0.629769
)


def dh_tcp_pose(q: np.ndarray) -> np.ndarray:
    """4 x 4 pose of the TCP from the DH table (independent of the URDF)."""

    def rot_x(angle):
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def rot_z(angle):
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def translation(x, z):
        pose = np.eye(4)
        pose[0, 3], pose[2, 3] = x, z
        return pose

    pose = np.eye(4)
    for index, (a, d, alpha) in enumerate(DH_TABLE):
        theta = q[index] if index < 7 else 0.0
        pose = pose @ rot_x(alpha) @ translation(a, 0.0) @ rot_z(theta) @ translation(0.0, d)
    return pose @ rot_z(HAND_YAW_RAD) @ translation(0.0, TCP_OFFSET_M)


@pytest.fixture(scope="module")
def control():
    return make_arm_control_plant()


def test_loads_offline_with_seven_actuated_joints(control):
    plant = control.plant
    assert plant.num_positions() == 7
    assert plant.num_velocities() == 7
    assert plant.num_actuators() == 7
    text = (DEFAULT_URDF_DIRECTORY / "panda.urdf").read_text()
    assert "package://" not in text and "<mesh" not in text


def test_limits_are_the_published_ones(control):
    plant = control.plant
    assert control.torque_limits_N_m == PANDA_TORQUE_LIMITS_N_M
    assert PANDA_TORQUE_LIMITS_N_M == (87.0,) * 4 + (12.0,) * 3
    for index in range(7):
        joint = plant.GetJointByName(f"panda_joint{index + 1}")
        low, high = PANDA_POSITION_LIMITS_RAD[index]
        assert joint.position_lower_limits()[0] == low
        assert joint.position_upper_limits()[0] == high
        expected_speed = 2.175 if index < 4 else 2.61
        assert joint.velocity_upper_limits()[0] == pytest.approx(expected_speed)
        actuator = plant.get_joint_actuator(plant.GetJointActuatorIndices()[index])
        assert actuator.joint().name() == joint.name()  # actuators in joint order


def test_total_mass(control):
    context = control.plant.CreateDefaultContext()
    # 17.42 kg: links 1-7 16.06 kg, hand 0.73 kg, base 0.63 kg.
    assert control.plant.CalcTotalMass(context) == pytest.approx(EXPECTED_MASS_KG, abs=1e-9)
    assert 17.0 < EXPECTED_MASS_KG < 18.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_forward_kinematics_matches_the_dh_table(control, seed):
    plant = control.plant
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(seed)
    low, high = np.array(PANDA_POSITION_LIMITS_RAD).T
    q = rng.uniform(low, high)
    plant.SetPositions(context, q)
    pose = control.tcp_frame.CalcPoseInWorld(context).GetAsMatrix4()
    np.testing.assert_allclose(pose, dh_tcp_pose(q), rtol=0, atol=1e-12)


def test_home_pose_tcp_and_gravity_torques(control):
    plant = control.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, PANDA_HOME_POSITION_RAD)
    tcp = control.tcp_frame.CalcPoseInWorld(context)
    # Franka's ready pose: TCP 0.307 m ahead, 0.487 m up, pointing down.
    np.testing.assert_allclose(tcp.translation(), [0.3069, 0.0, 0.4869], atol=1e-4)
    np.testing.assert_allclose(tcp.rotation().col(2), [0, 0, -1], atol=1e-12)
    gravity = plant.CalcGravityGeneralizedForces(context)
    assert np.isfinite(gravity).all()
    # Joints 1 and 7 turn about vertical axes here: no gravity torque.
    assert abs(gravity[0]) < 1e-9 and abs(gravity[6]) < 1e-9
    # The elbow carries the forearm and hand: tens of N m, within the limits.
    assert 10.0 < abs(gravity[3]) < 40.0
    assert (np.abs(gravity) < np.array(PANDA_TORQUE_LIMITS_N_M)).all()


def test_collision_capsules_and_tcp_frame():
    root = ElementTree.parse(DEFAULT_URDF_DIRECTORY / "panda.urdf").getroot()
    capsules = root.findall("link/collision/geometry/{http://drake.mit.edu}capsule")
    assert len(capsules) == 14
    assert len(root.findall("link/collision")) == 14
    assert len(root.findall("transmission")) == 7
    assert root.find("link[@name='panda_tcp']") is not None


def test_mesh_visuals_when_example_robot_data_is_installed():
    mesh_directory = panda_mesh_directory()
    if mesh_directory is None:
        message = "optional package example-robot-data is not installed"
        # As tests/browser.py's require_browser: under CI=true (whose image
        # installs the extras) a missing optional part is an error.
        if os.environ.get("CI") == "true":
            pytest.fail(message + " (CI=true: a missing optional part is an error)")
        pytest.skip(message)
    text = panda_urdf_text(mesh_directory)
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("panda_link0"))
    plant.Finalize()
    assert plant.num_positions() == 7
    assert text.count("<mesh") == 11  # 8 links, the hand and its two fingers
    assert "<collision" in text and text.count("drake:capsule") >= 14
