"""A person's parts in a MultibodyPlant: bodies, contact properties, motion sources.

Drake code for ``msea_drake.humans.parts``; the arm scene
(``msea_drake.scenes.arm.world``) calls, in order:

1. :func:`add_human_models` before ``plant.Finalize()``: one model instance
   per part, ``human_<name>``, a body of the part's shape and mass on x/y/z
   prismatic joints whose zero is the part's reference point, each joint a
   PD actuator (``<drake:controller_gains>``, the plant's implicit PD: the
   soft hold), gravity off; a part that ``rests_on_table`` has gravity on
   and no z actuator (the table carries it);
2. :func:`human_contact_properties` per part when assigning proximity
   properties (compliant hydroelastic, calibrated per region; the point
   stiffness that in series with the robot's is the region's k);
3. :func:`connect_human_motion` after ``Finalize``: the desired states from
   C++ ``Sine`` sources (one per distinct path gain) and one constant source
   for the fixed parts, and each part's world state port.

The hand and forearm of the default scene are two ``path`` parts of gain 1:
the URDF text, the references and the sources are the same as before parts
were data (``tests/test_humans.py`` checks the default run is unchanged).
"""

import dataclasses
import math

import numpy as np
from pydrake.geometry import AddCompliantHydroelasticProperties, ProximityProperties
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import ConstantVectorSource

from msea_drake.diagrams.sources import add_sinusoid_state, add_vector_offset
from msea_drake.humans.parts import BODY_PREFIX, HumanPart, path_part_reference_m
from msea_drake.humans.regions import calibration_force_N

_DRAKE_NAMESPACE = "http://drake.mit.edu"


@dataclasses.dataclass(frozen=True)
class HumanPathGeometry:
    """The hand path's numbers a scene needs (m, rad/s, rad).

    Attributes:
        midpoint_m: (p_r + p_e) / 2 (m).
        extended_m: p_e (m).
        half_stroke_m: (p_e - p_r) / 2 (m).
        reach_direction: unit (p_e - p_r).
        angular_frequency_rad_per_s: 2 pi / T.
        phase_rad: phi.
        initial_offset_m: p(0) - p_mid (m).
        initial_velocity_m_per_s: dp/dt at t = 0 (m/s).
    """

    midpoint_m: np.ndarray
    extended_m: np.ndarray
    half_stroke_m: np.ndarray
    reach_direction: np.ndarray
    angular_frequency_rad_per_s: float
    phase_rad: float
    initial_offset_m: np.ndarray
    initial_velocity_m_per_s: np.ndarray

    @classmethod
    def of(cls, path) -> "HumanPathGeometry":
        """From a ``HumanPathConfig`` (the scene's path)."""
        return cls(
            midpoint_m=path.midpoint_m,
            extended_m=np.array(path.hand_extended_position_m),
            half_stroke_m=path.half_stroke_m,
            reach_direction=path.reach_direction,
            angular_frequency_rad_per_s=path.angular_frequency_rad_per_s,
            phase_rad=path.phase_rad,
            initial_offset_m=path.hand_position_m(0.0) - path.midpoint_m,
            initial_velocity_m_per_s=path.hand_velocity_m_per_s(0.0),
        )


@dataclasses.dataclass(frozen=True)
class HumanModel:
    """One part in the plant.

    Attributes:
        name: the body's and model instance's name (``human_<part name>``).
        part: the part.
        model_instance: its model instance.
        reference_m: the world point (m) its joint coordinates are relative to.
    """

    name: str
    part: HumanPart
    model_instance: ModelInstanceIndex
    reference_m: np.ndarray


def part_axis(part: HumanPart, path: HumanPathGeometry) -> np.ndarray:
    """The part's shape axis in world (unit): ``axis``, or its default."""
    if part.axis is not None:
        axis = np.array(part.axis)
        return axis / np.linalg.norm(axis)
    if part.motion == "path":
        return path.reach_direction
    return np.array([0.0, 0.0, 1.0])


def part_reference_m(part: HumanPart, path: HumanPathGeometry) -> np.ndarray:
    """The point (m) the part's joint coordinates are relative to.

    A path part: its centre when the hand is at the path's midpoint (the
    coordinates stay small, see ``urdf/obstacle.urdf`` on SAP); a fixed part:
    its centre.
    """
    if part.motion == "fixed":
        return np.array(part.position_m)
    return np.array(path_part_reference_m(part, path.midpoint_m, path.extended_m))


def _shape_text(part: HumanPart) -> str:
    if part.shape == "sphere":
        return f'<sphere radius="{part.radius_m!r}"/>'
    if part.shape == "box":
        return f'<box size="{" ".join(repr(edge) for edge in part.box_size_m)}"/>'
    return f'<drake:capsule radius="{part.radius_m!r}" length="{part.length_m!r}"/>'


def _moments_kg_m2(part: HumanPart, mass_kg: float) -> tuple[float, float, float]:
    """Principal moments (kg m^2); the body never rotates, so they do not matter."""
    if part.shape == "sphere":
        moment = 0.4 * mass_kg * part.radius_m**2
        return moment, moment, moment
    if part.shape == "box":
        x, y, z = part.box_size_m
        return (
            mass_kg * (y * y + z * z) / 12.0,
            mass_kg * (x * x + z * z) / 12.0,
            mass_kg * (x * x + y * y) / 12.0,
        )
    # Solid-cylinder moments (the capsule scene's since its first version).
    moment = mass_kg * (3 * part.radius_m**2 + part.length_m**2) / 12.0
    return moment, moment, moment


def human_part_urdf_text(
    name: str,
    part: HumanPart,
    axis_W: np.ndarray,
    reference_m: np.ndarray,
    hold_stiffness_N_per_m: float,
    hold_damping_N_s_per_m: float,
) -> str:
    """A shape on x/y/z prismatic joints (zero at reference_m) with PD actuators.

    A part that ``rests_on_table`` has no actuator on z: the table carries
    its weight, and a vertical hold would share it (measured with a z hold
    of 1e3 N/m: the hand sank 0.34 mm into the table and the hold carried
    0.34 N of its 5.89 N) and pull it back up against a press.

    Args:
        name: the model's and body's name.
        part: the part (shape, mass).
        axis_W: the shape's axis in world (unit; the capsule's or the box's z).
        reference_m: the joints' zero (m), world.
        hold_stiffness_N_per_m: the PD's p gain (N/m).
        hold_damping_N_s_per_m: the PD's d gain (N s/m).

    Returns:
        URDF text for ``Parser.AddModelsFromString(text, "urdf")``.
    """
    rpy = RollPitchYaw(RotationMatrix.MakeFromOneVector(axis_W, 2)).vector()
    origin = f'<origin xyz="0 0 0" rpy="{" ".join(repr(float(a)) for a in rpy)}"/>'
    mass_kg = part.effective_mass_kg
    ixx, iyy, izz = _moments_kg_m2(part, mass_kg)
    shape = _shape_text(part)
    links = [f'<link name="{name}_x"/>', f'<link name="{name}_y"/>']
    links.append(
        f'<link name="{name}"><inertial><mass value="{mass_kg!r}"/>'
        f'<inertia ixx="{ixx!r}" iyy="{iyy!r}" izz="{izz!r}" '
        'ixy="0" ixz="0" iyz="0"/></inertial>'
        f'<visual name="{name}_visual">{origin}<geometry>{shape}</geometry>'
        '<material name="skin"><color rgba="0.93 0.72 0.6 1"/></material></visual>'
        f'<collision name="{name}_collision">{origin}<geometry>{shape}</geometry>'
        "</collision></link>"
    )
    joints = []
    transmissions = []
    chain = ("world", f"{name}_x", f"{name}_y", name)
    for index, axis in enumerate(("1 0 0", "0 1 0", "0 0 1")):
        joint = f"{name}_{'xyz'[index]}"
        offset = " ".join(repr(float(value)) for value in reference_m) if index == 0 else "0 0 0"
        joints.append(
            f'<joint name="{joint}" type="prismatic"><parent link="{chain[index]}"/>'
            f'<child link="{chain[index + 1]}"/><origin xyz="{offset}"/><axis xyz="{axis}"/>'
            '<limit effort="10000"/></joint>'
        )
        if index == 2 and part.rests_on_table:
            continue
        transmissions.append(
            f'<transmission name="{joint}_transmission">'
            "<type>transmission_interface/SimpleTransmission</type>"
            f'<joint name="{joint}"><hardwareInterface>EffortJointInterface'
            f'</hardwareInterface></joint><actuator name="{joint}_actuator">'
            f'<drake:controller_gains p="{hold_stiffness_N_per_m!r}" '
            f'd="{hold_damping_N_s_per_m!r}"/></actuator></transmission>'
        )
    return (
        f'<robot name="{name}" xmlns:drake="{_DRAKE_NAMESPACE}"><link name="world"/>'
        + "".join(links + joints + transmissions)
        + "</robot>"
    )


def add_human_models(
    plant,
    parser,
    parts,
    path: HumanPathGeometry,
    hold_stiffness_N_per_m: float,
    hold_damping_ratio: float,
) -> list[HumanModel]:
    """Adds every part to the (not yet finalized) plant.

    Args:
        plant: the MultibodyPlant.
        parser: a Parser of it.
        parts: the :class:`HumanPart` list.
        path: the hand path.
        hold_stiffness_N_per_m: the soft hold's stiffness k (N/m).
        hold_damping_ratio: zeta of the hold per part, b = 2 zeta sqrt(k m).

    Returns:
        The parts' :class:`HumanModel` records, in order.
    """
    models = []
    for part in parts:
        name = f"{BODY_PREFIX}{part.name}"
        mass_kg = part.effective_mass_kg
        damping = 2.0 * hold_damping_ratio * math.sqrt(hold_stiffness_N_per_m * mass_kg)
        reference_m = part_reference_m(part, path)
        (model,) = parser.AddModelsFromString(
            human_part_urdf_text(
                name,
                part,
                part_axis(part, path),
                reference_m,
                hold_stiffness_N_per_m,
                damping,
            ),
            "urdf",
        )
        # The person holds itself up: the path is where the part is meant to
        # be. A part lying on the table is carried by the table instead: its
        # weight presses it onto the table top, and the hold's set-point (the
        # resting pose) then takes none of it.
        if not part.rests_on_table:
            plant.set_gravity_enabled(model, False)
        joints = [plant.GetJointByName(f"{name}_{axis}", model) for axis in "xyz"]
        initial_m = initial_offset_m(part, path)
        for joint, value in zip(joints, initial_m, strict=True):
            joint.set_default_translation(float(value))
        models.append(HumanModel(name, part, model, reference_m))
    return models


def initial_offset_m(part: HumanPart, path: HumanPathGeometry) -> np.ndarray:
    """The part's joint coordinates at t = 0 (m)."""
    if part.motion == "fixed":
        return np.zeros(3)
    if part.path_gain == 1.0:
        return path.initial_offset_m
    return part.path_gain * path.initial_offset_m


def initial_velocity_m_per_s(part: HumanPart, path: HumanPathGeometry) -> np.ndarray:
    """The part's velocity at t = 0 (m/s)."""
    if part.motion == "fixed":
        return np.zeros(3)
    if part.path_gain == 1.0:
        return path.initial_velocity_m_per_s
    return part.path_gain * path.initial_velocity_m_per_s


def part_contact_radius_m(part: HumanPart) -> float:
    """R (m) of the part's compliant layer: the radius, or half the box's least edge."""
    if part.shape == "box":
        return 0.5 * min(part.box_size_m)
    return part.radius_m


def part_hydroelastic_modulus_Pa(part: HumanPart, robot_radius_m: float) -> float:
    """Hydroelastic modulus E (Pa) of the part (the scene's calibration).

    c = 4 k^2 / (9 F) with F the region's transient limit
    (:func:`msea_drake.humans.regions.calibration_force_N` for a region
    without one), E = c / (pi sqrt(r / R)): at F the contact has stored the
    ISO energy F^2 / (2 k) (``human_hydroelastic_modulus_Pa`` of the scene).

    Args:
        part: the part (region, radius).
        robot_radius_m: r (m), the robot capsule radius calibrated for.

    Returns:
        E (Pa).
    """
    region = part.body_region
    coefficient = 4.0 * region.stiffness_N_per_m**2 / (9.0 * calibration_force_N(region))
    radius_m = part_contact_radius_m(part)
    return coefficient / (math.pi * math.sqrt(robot_radius_m / radius_m))


def human_point_stiffness_N_per_m(part: HumanPart, robot_point_stiffness_N_per_m: float) -> float:
    """The part's point stiffness (N/m): in series with the robot's it is the region's k."""
    k_region = part.body_region.stiffness_N_per_m
    k_robot = robot_point_stiffness_N_per_m
    return k_region * k_robot / (k_robot - k_region)


def human_contact_properties(
    base_properties: ProximityProperties,
    part: HumanPart,
    resolution_hint_m: float,
    robot_radius_m: float,
) -> ProximityProperties:
    """Adds the part's compliant hydroelastic properties to a material's properties.

    Args:
        base_properties: the contact material (friction, dissipation, point
            stiffness from :func:`human_point_stiffness_N_per_m`).
        part: the part.
        resolution_hint_m: the compliant mesh's edge (m).
        robot_radius_m: r (m) of the modulus calibration.

    Returns:
        ``base_properties``, completed.
    """
    AddCompliantHydroelasticProperties(
        resolution_hint_m, part_hydroelastic_modulus_Pa(part, robot_radius_m), base_properties
    )
    return base_properties


def connect_human_motion(
    builder: DiagramBuilder, plant, models, path: HumanPathGeometry
) -> list[tuple[HumanModel, OutputPort, np.ndarray]]:
    """Desired states of every part, and each part's state in world.

    Path parts of gain g: q_d = -g A cos(omega t + phi) relative to their
    reference (C++ ``Sine``, value and derivative; one per distinct g, the
    gain-1 one named ``human_path`` as before). Fixed parts: q_d = 0.

    Args:
        builder: the builder holding the finalized plant.
        plant: the plant.
        models: :func:`add_human_models`'s records.
        path: the hand path.

    Returns:
        Per part (record, its [p, pdot] world state port (6), its initial
        velocity (m/s)).
    """
    sources = {}
    fixed_sources = {}
    result = []
    for model in models:
        part = model.part
        if part.motion == "fixed":
            # A resting part's hold has x and y only (no z actuator).
            size = 4 if part.rests_on_table else 6
            if size not in fixed_sources:
                name = "human_resting_desired_state" if size == 4 else "human_fixed_desired_state"
                fixed_sources[size] = builder.AddNamedSystem(
                    name, ConstantVectorSource(np.zeros(size))
                )
            desired_port = fixed_sources[size].get_output_port()
        else:
            gain = part.path_gain
            if gain not in sources:
                sources[gain] = _add_path_source(builder, path, gain)
            desired_port = sources[gain]
        builder.Connect(desired_port, plant.get_desired_state_input_port(model.model_instance))
        # [q, v] relative to the reference -> world [p, pdot] (stateless, C++).
        to_world = add_vector_offset(
            builder,
            f"{model.name}_state_in_world",
            np.concatenate((model.reference_m, np.zeros(3))),
        )
        builder.Connect(
            plant.get_state_output_port(model.model_instance), to_world.get_input_port()
        )
        result.append((model, to_world.get_output_port(), initial_velocity_m_per_s(part, path)))
    return result


def _add_path_source(builder: DiagramBuilder, path: HumanPathGeometry, gain: float) -> OutputPort:
    suffix = "" if gain == 1.0 else f"_gain_{gain:g}"
    amplitudes = path.half_stroke_m if gain == 1.0 else gain * path.half_stroke_m
    # q_d = -A cos(omega t + phi) = A sin(omega t + phi - pi/2), relative to
    # the joints' reference (no offset).
    return add_sinusoid_state(
        builder,
        f"human_path{suffix}",
        amplitudes,
        path.angular_frequency_rad_per_s,
        path.phase_rad - 0.5 * math.pi,
    ).get_output_port()
