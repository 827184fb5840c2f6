"""A robot arm from its model file: the ``robot`` section of an arm scenario.

A robot is data: a URDF or SDFormat file plus a few YAML keys
(:class:`RobotModelConfig`). Everything else comes from the model itself:
the joint count, the mass matrix, the position, velocity and effort limits
and the collision geometry. :func:`add_robot_model` puts the arm into a
MultibodyPlant (the simulated plant and the controller's robot-only plant
are built by the same call, so they cannot disagree), and
:func:`robot_model_info` reads back, after ``Finalize``, what the controller
and the validation need.

Loading a third-party model:

- ``package://NAME/...`` URLs are resolved with the packages this library
  knows (``msea_drake``: its own ``urdf/`` folder; ``example-robot-data``
  when the optional ``robots`` extra is installed) and with the folders of
  ``ROS_PACKAGE_PATH``, as Drake's ``PackageMap`` does.
- Collision meshes that Drake refuses (STL, DAE) are converted once, to
  their convex hulls or to one fitted capsule per link
  (``robot.collision``, :mod:`msea_drake.robots.collision`), and cached
  outside the repository.
- A URDF that welds itself to a ``world`` link (many published ones do)
  is unwelded, so that ``base_position_m`` and ``base_rpy_rad`` place it;
  the file's own world joint pose is kept as the base's offset.
- Every movable joint gets an actuator: the model's own transmissions where
  it has them, otherwise one added here with the joint's URDF ``effort``
  limit (or ``torque_limits_N_m``).
"""

import dataclasses
import importlib.metadata
import math
import os
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from msea_drake.core.validation import (
    require_choice,
    require_in_range,
    require_vector,
)
from msea_drake.models import urdf_directory

#: ``robot.collision`` choices (see :mod:`msea_drake.robots.collision`).
COLLISION_CHOICES = ("convex_hull", "capsules", "as_is")

#: The package name under which this library's own models are found.
OWN_PACKAGE = "msea_drake"
#: The optional model collection (the ``robots`` extra) and its share folder.
ROBOT_DATA_DISTRIBUTION = "example-robot-data"
_ROBOT_DATA_FOLDER = "cmeel.prefix/share/example-robot-data"
#: The TCP frame added when ``tcp_offset_m`` is not zero.
TCP_FRAME_NAME = "msea_tcp"

#: Franka's "ready" posture (rad), the default robot's home.
DEFAULT_HOME_POSITION_RAD = (
    0.0,
    -math.pi / 4,
    0.0,
    -3 * math.pi / 4,
    0.0,
    math.pi / 2,
    math.pi / 4,
)


@dataclasses.dataclass(frozen=True)
class RobotModelConfig:
    """Which arm, where, and how its model is read (YAML section ``robot``).

    Attributes:
        model: a path (absolute, or relative to the scenario file's folder)
            or a ``package://`` URL to a URDF (.urdf) or SDFormat (.sdf)
            file.
        tcp_frame: the frame (of the model) the task reference is for.
        tcp_offset_m: the TCP's position (m) in ``tcp_frame``; not zero for
            a model whose last frame is the flange.
        base_position_m: where the model's root link is welded (m), world.
            The table's top is at its z.
        base_rpy_rad: the root link's orientation (roll, pitch, yaw, rad).
        home_position_rad: q_home (rad), one value per joint, within the
            model's position limits: the IK seed and the posture term's
            preferred posture.
        torque_limits_N_m: tau_max (N m) per joint, each in (0, the model's
            effort limit]; None: the model's limits.
        velocity_limits_rad_per_s: qdot_max (rad/s) per joint, each in
            (0, the model's limit]; None: the model's limits.
        collision: what to do with collision meshes Drake refuses:
            "convex_hull", "capsules" or "as_is" (``COLLISION_CHOICES``).
    """

    model: str = f"package://{OWN_PACKAGE}/panda.urdf"
    tcp_frame: str = "panda_tcp"
    tcp_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    home_position_rad: tuple[float, ...] = DEFAULT_HOME_POSITION_RAD
    torque_limits_N_m: tuple[float, ...] | None = None
    velocity_limits_rad_per_s: tuple[float, ...] | None = None
    collision: str = "convex_hull"

    def __post_init__(self) -> None:
        if not isinstance(self.model, str) or not self.model.strip():
            raise ValueError(
                f"robot.model = {self.model!r} is not allowed: it must be a path or a "
                "package:// URL to a .urdf or .sdf file"
            )
        if Path(_strip_url(self.model)).suffix.lower() not in (".urdf", ".sdf"):
            raise ValueError(
                f"robot.model = {self.model!r} is not allowed: it must name a .urdf or .sdf file"
            )
        if not isinstance(self.tcp_frame, str) or not self.tcp_frame:
            raise ValueError(
                f"robot.tcp_frame = {self.tcp_frame!r} is not allowed: it must be a frame name"
            )
        for name in ("tcp_offset_m", "base_position_m", "base_rpy_rad"):
            object.__setattr__(self, name, require_vector(f"robot.{name}", getattr(self, name), 3))
        for index, value in enumerate(self.tcp_offset_m):
            require_in_range(f"robot.tcp_offset_m[{index}]", value, -1.0, 1.0)
        home = require_vector("robot.home_position_rad", self.home_position_rad)
        if not 1 <= len(home) <= 20:
            raise ValueError(
                f"robot.home_position_rad = {self.home_position_rad!r} is not allowed: it "
                "must have one value per joint (1 to 20)"
            )
        object.__setattr__(self, "home_position_rad", home)
        for name in ("torque_limits_N_m", "velocity_limits_rad_per_s"):
            value = getattr(self, name)
            if value is None:
                continue
            limits = require_vector(f"robot.{name}", value, len(home))
            for index, limit in enumerate(limits):
                require_in_range(f"robot.{name}[{index}]", limit, 0.0, 1e6, low_inclusive=False)
            object.__setattr__(self, name, limits)
        require_choice("robot.collision", self.collision, COLLISION_CHOICES)

    @property
    def base_pose(self):
        """X_WB, the root link's pose in world (a RigidTransform)."""
        from pydrake.math import RigidTransform, RollPitchYaw

        return RigidTransform(RollPitchYaw(self.base_rpy_rad), self.base_position_m)


def _strip_url(model: str) -> str:
    for scheme in ("package://", "file://"):
        if model.startswith(scheme):
            return model[len(scheme) :]
    return model


def package_paths() -> dict[str, Path]:
    """The model packages this library resolves ``package://`` URLs with.

    Returns:
        ``{"msea_drake": <its urdf folder>}`` plus ``example-robot-data``
        when that optional distribution is installed.
    """
    paths = {OWN_PACKAGE: urdf_directory()}
    try:
        distribution = importlib.metadata.distribution(ROBOT_DATA_DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return paths
    folder = Path(str(distribution.locate_file(_ROBOT_DATA_FOLDER)))
    if folder.is_dir():
        paths[ROBOT_DATA_DISTRIBUTION] = folder
    return paths


def _ros_package_paths() -> dict[str, Path]:
    """Packages found on ROS_PACKAGE_PATH (a folder with a package.xml)."""
    found = {}
    for root in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if not root or not Path(root).is_dir():
            continue
        for manifest in sorted(Path(root).rglob("package.xml")):
            try:
                name = ElementTree.parse(manifest).getroot().findtext("name")
            except ElementTree.ParseError:
                continue
            if name and name.strip() not in found:
                found[name.strip()] = manifest.parent
    return found


def all_package_paths() -> dict[str, Path]:
    """:func:`package_paths` plus the packages on ROS_PACKAGE_PATH."""
    return {**_ros_package_paths(), **package_paths()}


def resolve_model_path(model: str, packages: dict[str, Path] | None = None) -> Path:
    """The file a ``robot.model`` value names.

    Args:
        model: a path or a ``package://`` / ``file://`` URL.
        packages: package name -> folder (default :func:`all_package_paths`).

    Returns:
        The model file's absolute path.

    Raises:
        ValueError: naming ``robot.model`` and the file or package, when
            the package is unknown (with the extra that provides it) or the
            file does not exist.
    """
    if model.startswith("package://"):
        packages = all_package_paths() if packages is None else packages
        name, _, relative = model[len("package://") :].partition("/")
        if name not in packages:
            hint = (
                " (install the optional models: pip install 'msea_drake[robots]')"
                if name == ROBOT_DATA_DISTRIBUTION
                else " (add its folder to ROS_PACKAGE_PATH)"
            )
            raise ValueError(
                f"robot.model = {model!r} is not allowed: the package {name!r} is not "
                f"installed{hint}"
            )
        path = packages[name] / relative
    else:
        path = Path(_strip_url(model)).expanduser()
    path = path.resolve()
    if not path.is_file():
        raise ValueError(
            f"robot.model = {model!r} is not allowed: the file {str(path)!r} does not exist"
        )
    return path


def _absolute_mesh_references(root, source_folder: Path) -> None:
    """Mesh file names (URDF ``filename``, SDFormat ``uri``) as ``file://`` URIs.

    Drake parses model text without a folder to resolve relative names
    against, and refuses plain absolute paths there.
    """
    for element in root.iter():
        if element.tag == "mesh" and element.get("filename"):
            value = element.get("filename")
            if "://" not in value:
                element.set("filename", (source_folder / value).resolve().as_uri())
        if element.tag == "uri" and element.text:
            value = element.text.strip()
            if "://" not in value:
                element.text = (source_folder / value).resolve().as_uri()


def _pose_from_origin(origin):
    from pydrake.math import RigidTransform, RollPitchYaw

    if origin is None:
        return RigidTransform()
    xyz = [float(item) for item in origin.get("xyz", "0 0 0").split()]
    rpy = [float(item) for item in origin.get("rpy", "0 0 0").split()]
    return RigidTransform(RollPitchYaw(rpy), xyz)


def _unwelded_urdf(path: Path, model: str):
    """(URDF text without its ``world`` link, X_W_root of the removed joint) or None."""
    from pydrake.math import RigidTransform

    root = ElementTree.parse(path).getroot()
    world_links = [link for link in root.findall("link") if link.get("name") == "world"]
    if not world_links:
        return None
    world_joints = [
        joint
        for joint in root.findall("joint")
        if joint.find("parent") is not None and joint.find("parent").get("link") == "world"
    ]
    if len(world_joints) > 1 or any(joint.get("type") != "fixed" for joint in world_joints):
        raise ValueError(
            f"robot.model = {model!r} is not allowed: it attaches to its 'world' link by "
            "more than one joint, or by a joint that is not fixed (an arm has one fixed base)"
        )
    offset = _pose_from_origin(world_joints[0].find("origin")) if world_joints else RigidTransform()
    for element in world_links + world_joints:
        root.remove(element)
    _absolute_mesh_references(root, path.parent)
    ElementTree.register_namespace("drake", "http://drake.mit.edu")
    return ElementTree.tostring(root, encoding="unicode"), offset


def _urdf_effort_limits(path: Path) -> dict[str, float]:
    """joint name -> the URDF ``<limit effort>`` (N m or N), where given."""
    if path.suffix.lower() != ".urdf":
        return {}
    limits = {}
    for joint in ElementTree.parse(path).getroot().findall("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            limits[joint.get("name")] = float(limit.get("effort"))
    return limits


def model_file_for_drake(config: RobotModelConfig) -> Path:
    """The model file with its collision meshes prepared (converted and cached)."""
    from msea_drake.robots.collision import prepare_model_file

    path = resolve_model_path(config.model)
    try:
        return Path(prepare_model_file(path, all_package_paths(), config.collision))
    except ValueError:
        raise
    except Exception as error:  # trimesh's and the XML parser's own errors
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: its collision geometry could "
            f"not be prepared ({type(error).__name__}: {error})"
        ) from error


def add_robot_model(plant, config: RobotModelConfig, *, model_text: str | None = None):
    """Adds the arm to a plant (before ``Finalize``) and welds its root link.

    Args:
        plant: a MultibodyPlant, not finalized.
        config: the ``robot`` section.
        model_text: URDF text to parse instead of the model file (e.g. the
            default Panda with its real meshes as visuals); its collision
            geometry must be Drake-loadable as it is.

    Returns:
        The model instance (ModelInstanceIndex).

    Raises:
        ValueError: naming the ``robot.*`` key for a missing model, package,
            frame or a model Drake refuses.
    """
    from pydrake.multibody.parsing import Parser

    parser = Parser(plant)
    for name, folder in all_package_paths().items():
        if not parser.package_map().Contains(name):
            parser.package_map().Add(name, str(folder))
    source = resolve_model_path(config.model)
    if model_text is not None:
        text, offset, file_type = model_text, None, "urdf"
    else:
        prepared = model_file_for_drake(config)
        file_type = prepared.suffix.lower().lstrip(".")
        unwelded = _unwelded_urdf(prepared, config.model) if file_type == "urdf" else None
        text, offset = unwelded if unwelded is not None else (None, None)
    try:
        if text is None:
            models = parser.AddModels(str(prepared))
        else:
            models = parser.AddModelsFromString(text, file_type)
    except RuntimeError as error:
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: Drake refuses it ({error}); "
            f"robot.collision = 'convex_hull' or 'capsules' converts meshes Drake cannot read"
        ) from error
    if len(models) != 1:
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: it holds {len(models)} models, "
            "it must hold exactly one arm"
        )
    (model,) = models
    root = _root_body(plant, model, config.model)
    pose = config.base_pose if offset is None else config.base_pose @ offset
    try:
        plant.WeldFrames(plant.world_frame(), root.body_frame(), pose)
    except RuntimeError as error:
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: its root link {root.name()!r} "
            f"cannot be welded to the world ({error})"
        ) from error
    _add_missing_actuators(plant, model, config, _urdf_effort_limits(source))
    if not plant.HasFrameNamed(config.tcp_frame, model):
        frames = sorted(plant.get_frame(index).name() for index in plant.GetFrameIndices(model))
        raise ValueError(
            f"robot.tcp_frame = {config.tcp_frame!r} is not allowed: the model has no such "
            f"frame; it has {', '.join(frames)}"
        )
    if any(config.tcp_offset_m):
        from pydrake.math import RigidTransform
        from pydrake.multibody.tree import FixedOffsetFrame

        plant.AddFrame(
            FixedOffsetFrame(
                TCP_FRAME_NAME,
                plant.GetFrameByName(config.tcp_frame, model),
                RigidTransform(config.tcp_offset_m),
            )
        )
    return model


def _root_body(plant, model, model_name: str):
    """The model's one body that no joint of the model moves."""
    children = {
        plant.get_joint(index).child_body().index() for index in plant.GetJointIndices(model)
    }
    roots = [
        plant.get_body(index)
        for index in plant.GetBodyIndices(model)
        if plant.get_body(index).index() not in children
    ]
    if len(roots) != 1:
        names = ", ".join(body.name() for body in roots)
        raise ValueError(
            f"robot.model = {model_name!r} is not allowed: it must have one root link, it "
            f"has {len(roots)} ({names})"
        )
    return roots[0]


def _movable_joints(plant, model):
    return [
        plant.get_joint(index)
        for index in plant.GetJointIndices(model)
        if plant.get_joint(index).num_velocities() > 0
    ]


def _add_missing_actuators(plant, model, config: RobotModelConfig, efforts: dict) -> None:
    from pydrake.multibody.tree import JointActuatorIndex

    # GetJointActuatorIndices(model) is empty before Finalize: scan them all.
    actuated = set()
    for index in range(plant.num_actuators()):
        actuator = plant.get_joint_actuator(JointActuatorIndex(index))
        if actuator.model_instance() == model:
            actuated.add(actuator.joint().index())
    for joint in _movable_joints(plant, model):
        if joint.num_velocities() != 1:
            raise ValueError(
                f"robot.model = {config.model!r} is not allowed: joint {joint.name()!r} has "
                f"{joint.num_velocities()} degrees of freedom; an arm's joints have one each"
            )
        if joint.index() in actuated:
            continue
        effort = efforts.get(joint.name(), math.inf)
        plant.AddJointActuator(f"{joint.name()}_actuator", joint, effort)


@dataclasses.dataclass(frozen=True)
class RobotModel:
    """What the controller and the checks read of a finalized arm.

    Attributes:
        model_instance: the arm's ModelInstanceIndex.
        joint_names: the movable joints, in the order of q (n).
        position_limits_rad: (n, 2) lower and upper limits.
        velocity_limits_rad_per_s: (n,), the section's or the model's.
        torque_limits_N_m: (n,), the section's or the actuators' own.
        home_position_rad: (n,) q_home.
        tcp_frame: the TCP Frame (``tcp_frame`` or its offset frame).
        base_frame_name: the root link's name.
        joint_damping_N_m_s_per_rad: (n,) the model's viscous joint damping
            (URDF ``<dynamics damping>``), which the plant applies.
    """

    model_instance: object
    joint_names: tuple[str, ...]
    position_limits_rad: np.ndarray
    velocity_limits_rad_per_s: np.ndarray
    torque_limits_N_m: np.ndarray
    home_position_rad: np.ndarray
    tcp_frame: object
    base_frame_name: str
    joint_damping_N_m_s_per_rad: np.ndarray

    @property
    def num_joints(self) -> int:
        """n."""
        return len(self.joint_names)


def robot_model_info(plant, model, config: RobotModelConfig) -> RobotModel:
    """Reads the finalized arm's limits, checks the section against them.

    Also sets the plant's default positions of the arm to q_home.

    Args:
        plant: the finalized plant :func:`add_robot_model` added the arm to.
        model: its model instance.
        config: the ``robot`` section.

    Returns:
        A :class:`RobotModel`.

    Raises:
        ValueError: naming the key, for a q_home of the wrong size or out of
            the limits, for limits above the model's, or for actuators not
            in joint order.
    """
    joints = _movable_joints(plant, model)
    names = tuple(joint.name() for joint in joints)
    n = plant.num_positions(model)
    if plant.num_velocities(model) != n or len(joints) != n:
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: its joints must be revolute or "
            "prismatic (one position and one velocity each)"
        )
    if plant.num_actuated_dofs(model) != n:
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: {plant.num_actuated_dofs(model)} "
            f"of its {n} joints are actuated; every joint of the arm must be"
        )
    # The model's actuation input lists its actuators by index; the
    # controller's torques are in the order of v: they must coincide.
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(model)]
    first = min(joint.velocity_start() for joint in joints)
    if [actuator.joint().velocity_start() - first for actuator in actuators] != list(range(n)):
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: its actuators (transmissions) "
            "must be listed in the order of its joints"
        )
    low = plant.GetPositionsFromArray(model, plant.GetPositionLowerLimits())
    high = plant.GetPositionsFromArray(model, plant.GetPositionUpperLimits())
    speed = plant.GetVelocitiesFromArray(model, plant.GetVelocityUpperLimits())
    effort = np.array([actuator.effort_limit() for actuator in actuators])
    home = np.asarray(config.home_position_rad, dtype=float)
    if home.size != n:
        raise ValueError(
            f"robot.home_position_rad = {config.home_position_rad!r} is not allowed: the "
            f"model has {n} joints ({', '.join(names)}), it must have {n} values"
        )
    for index in range(n):
        require_in_range(f"robot.home_position_rad[{index}]", home[index], low[index], high[index])
    torque = _limits(config, "torque_limits_N_m", config.torque_limits_N_m, effort)
    velocity = _limits(config, "velocity_limits_rad_per_s", config.velocity_limits_rad_per_s, speed)
    plant.SetDefaultPositions(model, home)
    tcp = (
        plant.GetFrameByName(TCP_FRAME_NAME, model)
        if any(config.tcp_offset_m)
        else plant.GetFrameByName(config.tcp_frame, model)
    )
    return RobotModel(
        model_instance=model,
        joint_names=names,
        position_limits_rad=np.column_stack((low, high)),
        velocity_limits_rad_per_s=velocity,
        torque_limits_N_m=torque,
        home_position_rad=home,
        tcp_frame=tcp,
        joint_damping_N_m_s_per_rad=np.array(
            [float(joint.default_damping_vector()[0]) for joint in joints]
        ),
        base_frame_name=next(
            plant.get_joint(index).child_body().name()
            for index in plant.GetJointIndices(model)
            if plant.get_joint(index).parent_body().index() == plant.world_body().index()
        ),
    )


def _limits(config, name: str, given, model_limits: np.ndarray) -> np.ndarray:
    if given is None:
        if not np.isfinite(model_limits).all() or (model_limits <= 0.0).any():
            raise ValueError(
                f"robot.{name} is not allowed to be left out for robot.model = "
                f"{config.model!r}: the model gives no finite positive limit for every joint "
                f"({list(model_limits)}); set robot.{name}"
            )
        return np.asarray(model_limits, dtype=float)
    given = np.asarray(given, dtype=float)
    for index, (value, limit) in enumerate(zip(given, model_limits, strict=True)):
        require_in_range(f"robot.{name}[{index}]", value, 0.0, limit, low_inclusive=False)
    return given
