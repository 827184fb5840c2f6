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
- Visual meshes that a Meshcat replay cannot draw (STL) or hold (DAE and
  OBJ over ``VISUAL_TRIANGLE_BUDGET`` triangles) are converted to OBJ and
  simplified once, and cached likewise (:mod:`msea_drake.robots.visual_meshes`).
- Drake's parser warnings and errors name the copy it parses; they are said
  again naming the model file and the element, the expected harmless ones
  once, in plain words (:mod:`msea_drake.robots.parser_messages`).
- A URDF that welds itself to a ``world`` link (many published ones do)
  is unwelded, so that ``base_position_m`` and ``base_rpy_rad`` place it;
  the file's own world joint pose is kept as the base's offset.
- Every movable joint is accounted for (:func:`joint_plan`). The joints on
  the chain from the root link to ``tcp_frame`` are the arm's: they make q.
  Every other movable joint (a gripper's, a finger's: the task does not use
  them) is locked, welded where it stands: at the value that
  ``locked_joints_rad`` gives it, else at ``LOCKED_JOINT_DEFAULT`` (0, the
  posture the model is drawn in) clipped to its limits. ``locked_joints_rad``
  may lock a joint of the chain too. A ``<mimic>`` joint is kept only when it
  and the joint it follows are both locked (then the coupling goes with
  them); otherwise the model is refused, naming both joints: the
  controller's model would not couple them.
- Every joint of q gets an actuator: the model's own transmissions where
  it has them, otherwise one added here with the joint's URDF ``effort``
  limit (or ``torque_limits_N_m``).
"""

import dataclasses
import functools
import importlib.metadata
import math
import os
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from msea_drake.config import ScenarioError
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_in_range,
    require_vector,
)
from msea_drake.models import urdf_directory
from msea_drake.robots.parser_messages import ParserMessages

#: ``robot.collision`` choices (see :mod:`msea_drake.robots.collision`).
COLLISION_CHOICES = ("convex_hull", "capsules", "as_is")

#: The package name under which this library's own models are found.
OWN_PACKAGE = "msea_drake"
#: The optional model collection (the ``robots`` extra) and its share folder.
ROBOT_DATA_DISTRIBUTION = "example-robot-data"
_ROBOT_DATA_FOLDER = "cmeel.prefix/share/example-robot-data"
#: The TCP frame added when ``tcp_offset_m`` is not zero.
TCP_FRAME_NAME = "msea_tcp"

#: Where a joint the task does not use is locked when ``locked_joints_rad``
#: does not name it (rad or m), clipped to its limits: 0 is the posture the
#: model's author drew the link in (a gripper closed or open, per model).
LOCKED_JOINT_DEFAULT = 0.0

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
        home_position_rad: q_home (rad), one value per joint of q (the
            chain to ``tcp_frame``, without the locked joints), within the
            model's position limits: the IK seed and the posture term's
            preferred posture.
        locked_joints_rad: joint name -> the value (rad, or m for a
            prismatic joint) it is locked (welded) at; YAML a mapping,
            ``{jointGripper: -0.5}``. A joint off the chain to ``tcp_frame``
            that is not named is locked at ``LOCKED_JOINT_DEFAULT``
            clipped to its limits (:func:`joint_plan`). Stored as sorted
            (name, value) pairs.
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
    locked_joints_rad: tuple[tuple[str, float], ...] = ()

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
        object.__setattr__(self, "locked_joints_rad", _locked_pairs(self.locked_joints_rad))

    @property
    def base_pose(self):
        """X_WB, the root link's pose in world (a RigidTransform)."""
        from pydrake.math import RigidTransform, RollPitchYaw

        return RigidTransform(RollPitchYaw(self.base_rpy_rad), self.base_position_m)


def _locked_pairs(value) -> tuple[tuple[str, float], ...]:
    """``robot.locked_joints_rad`` as sorted (name, value) pairs.

    Accepts a mapping (the YAML form) or (name, value) pairs (what
    ``describe`` writes back and the frozen section stores, hashable).
    """
    key = "robot.locked_joints_rad"
    if isinstance(value, dict):
        pairs = list(value.items())
    else:
        try:
            pairs = [tuple(pair) for pair in value]
        except TypeError:
            pairs = None
        if pairs is None or any(len(pair) != 2 for pair in pairs):
            raise ScenarioError(
                key, repr(value), "must be a mapping of joint names to values, {name: value}"
            )
    names = [name for name, _ in pairs]
    for name, item in pairs:
        if not isinstance(name, str) or not name:
            raise ScenarioError(key, repr(name), "its keys must be joint names")
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise ScenarioError(f"{key}.{name}", repr(item), "must be a number (rad, or m)")
        require_finite(f"{key}.{name}", item)
    if len(set(names)) != len(names):
        raise ScenarioError(key, repr(names), "must name each joint once")
    return tuple(sorted((name, float(item)) for name, item in pairs))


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


def _distinct_materials(root) -> bool:
    """Renames a visual's material that redefines an earlier one differently.

    URDF materials are global by name, and Drake refuses a name defined twice
    with different colours or textures (one of example-robot-data's arms defines
    ``carbon_fiber`` in two colours). A definition inside a ``<visual>`` is
    used by that visual only, so it is renamed (``carbon_fiber__2``, ...);
    the colours stay as the file gives them. A reference (a material with no
    colour or texture) is left alone.

    Returns:
        Whether anything was renamed.
    """
    definitions = {}
    renamed = False
    for visual in root.iter("visual"):
        for material in visual.findall("material"):
            name = material.get("name")
            body = tuple((child.tag, tuple(sorted(child.attrib.items()))) for child in material)
            if not name or not body:
                continue
            if definitions.setdefault(name, body) == body:
                continue
            count = 2
            while f"{name}__{count}" in definitions:
                count += 1
            material.set("name", f"{name}__{count}")
            definitions[f"{name}__{count}"] = body
            renamed = True
    return renamed


def _urdf_text_for_drake(path: Path, model: str):
    """(URDF text Drake accepts, X_W_root of the removed world joint or None), or None.

    The text is the file's without its ``world`` link and joint, with
    redefined materials renamed (:func:`_distinct_materials`); None when
    neither applies (the file is parsed as it is).
    """
    from pydrake.math import RigidTransform

    root = ElementTree.parse(path).getroot()
    renamed = _distinct_materials(root)
    world_links = [link for link in root.findall("link") if link.get("name") == "world"]
    if not world_links:
        if not renamed:
            return None
        _absolute_mesh_references(root, path.parent)
        ElementTree.register_namespace("drake", "http://drake.mit.edu")
        return ElementTree.tostring(root, encoding="unicode"), None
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


def model_file_for_drake(config: RobotModelConfig, *, visuals: bool = True) -> Path:
    """The model file with its meshes prepared (converted and cached).

    Args:
        config: the ``robot`` section.
        visuals: also rewrite its STL and heavy visual meshes
            (:mod:`msea_drake.robots.visual_meshes`); False for a plant
            without a SceneGraph, which registers no geometry.
    """
    from msea_drake.robots.collision import prepare_model_file
    from msea_drake.robots.visual_meshes import prepare_visual_meshes

    path = resolve_model_path(config.model)
    packages = all_package_paths()
    try:
        prepared = Path(prepare_model_file(path, packages, config.collision))
        return Path(prepare_visual_meshes(prepared, packages)) if visuals else prepared
    except ValueError:
        raise
    except Exception as error:  # trimesh's and the XML parser's own errors
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: its meshes could "
            f"not be prepared ({type(error).__name__}: {error})"
        ) from error


def _parse_model(plant, config: RobotModelConfig, model_text: str | None):
    """Parses the arm into a plant as the file has it (nothing locked, nothing welded).

    Returns:
        (the model instance, X_W_root of the file's removed world joint or
        None, the ids of the constraints the parse added: its ``<mimic>``
        couplers).
    """
    from pydrake.multibody.parsing import Parser

    parser = Parser(plant)
    for name, folder in all_package_paths().items():
        if not parser.package_map().Contains(name):
            parser.package_map().Add(name, str(folder))
    if model_text is not None:
        text, offset, file_type = model_text, None, "urdf"
    else:
        # Visual geometry is registered only with a SceneGraph.
        prepared = model_file_for_drake(config, visuals=plant.geometry_source_is_registered())
        file_type = prepared.suffix.lower().lstrip(".")
        rewritten = _urdf_text_for_drake(prepared, config.model) if file_type == "urdf" else None
        text, offset = rewritten if rewritten is not None else (None, None)
    constraints_before = set(plant.GetConstraintIds())
    # Drake names the copy it parses; its messages are said again naming
    # the user's file (msea_drake.robots.parser_messages).
    messages = ParserMessages(
        resolve_model_path(config.model), text if text is not None else prepared.read_text()
    )
    try:
        with messages:
            if text is None:
                models = parser.AddModels(str(prepared))
            else:
                models = parser.AddModelsFromString(text, file_type)
    except RuntimeError as error:
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: Drake refuses it "
            f"({messages.located(str(error))}); robot.collision = 'convex_hull' or "
            "'capsules' converts meshes Drake cannot read"
        ) from error
    if len(models) != 1:
        raise ValueError(
            f"robot.model = {config.model!r} is not allowed: it holds {len(models)} models, "
            "it must hold exactly one arm"
        )
    added = [item for item in plant.GetConstraintIds() if item not in constraints_before]
    return models[0], offset, added


def add_robot_model(plant, config: RobotModelConfig, *, model_text: str | None = None):
    """Adds the arm to a plant (before ``Finalize``) and welds its root link.

    The joints the task does not use are locked (:func:`joint_plan`).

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
            frame, a joint that cannot be locked or a model Drake refuses.
    """
    model, offset, constraints = _parse_model(plant, config, model_text)
    source = resolve_model_path(config.model)
    plan = _joint_plan(plant, model, config, source)
    _lock_joints(plant, model, config, plan, constraints)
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


@dataclasses.dataclass(frozen=True)
class JointPlan:
    """What becomes of each movable joint of a model (the module doc's joints).

    Attributes:
        task_joints: the joints of q, in the model's order: the chain from
            the root link to ``tcp_frame``, less those ``locked_joints_rad``
            names.
        locked_joints_rad: (name, value) of every locked joint, in the
            model's order; the value in rad (m for a prismatic joint).
        defaulted: the locked joints that ``locked_joints_rad`` does not
            name (locked at :data:`LOCKED_JOINT_DEFAULT`, clipped, or where
            the joint they mimic puts them).
    """

    task_joints: tuple[str, ...]
    locked_joints_rad: tuple[tuple[str, float], ...]
    defaulted: tuple[str, ...]


@functools.lru_cache(maxsize=32)
def joint_plan(config: RobotModelConfig) -> JointPlan:
    """Which joints of the section's model make q and which are locked, at what.

    The same plan :func:`add_robot_model` applies, read from the model as
    the file has it (parsed once more, without geometry; cached).

    Args:
        config: the ``robot`` section.

    Raises:
        ValueError: as :func:`add_robot_model` does, for the joints.
    """
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(time_step=0.0)
    as_is = dataclasses.replace(config, collision="as_is")
    model, _, _ = _parse_model(plant, as_is, None)
    return _joint_plan(plant, model, config, resolve_model_path(config.model))


def _local_tag(tag: str) -> str:
    """An XML tag without its namespace (``{uri}mimic`` -> ``mimic``)."""
    return tag.rsplit("}", 1)[-1]


def _mimic_tags(path: Path) -> dict[str, tuple[str, float, float]]:
    """follower joint -> (leader joint, multiplier, offset) of the file's ``<mimic>`` tags.

    URDF's ``<mimic joint= multiplier= offset=/>``, Drake's ``<drake:mimic>``
    and SDFormat's ``<mimic joint=...>`` (under ``<axis>``, with child
    elements): any ``mimic`` element inside a ``<joint>``.
    """
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError:
        return {}
    found = {}
    for joint in root.iter():
        if _local_tag(joint.tag) != "joint" or not joint.get("name"):
            continue
        for element in joint.iter():
            if _local_tag(element.tag) == "mimic" and element.get("joint"):
                found[joint.get("name")] = (
                    element.get("joint"),
                    _mimic_number(element, "multiplier", 1.0),
                    _mimic_number(element, "offset", 0.0),
                )
    return found


def _mimic_number(element, name: str, default: float) -> float:
    """A ``<mimic>`` value: an attribute (URDF) or a child element (SDFormat)."""
    text = element.get(name)
    if text is None:
        child = next((item for item in element if _local_tag(item.tag) == name), None)
        text = None if child is None else child.text
    return default if text is None or not text.strip() else float(text)


def _chain_to(plant, model, frame_name: str) -> set:
    """The indices of the joints from the model's root link to a frame's body."""
    parent_joint = {}
    for index in plant.GetJointIndices(model):
        joint = plant.get_joint(index)
        parent_joint[joint.child_body().index()] = joint
    body = plant.GetFrameByName(frame_name, model).body()
    chain = set()
    while body.index() in parent_joint and len(chain) < len(parent_joint):
        joint = parent_joint[body.index()]
        chain.add(joint.index())
        body = joint.parent_body()
    return chain


def _joint_plan(plant, model, config: RobotModelConfig, source: Path) -> JointPlan:
    """The plan of a parsed, not finalized model (:class:`JointPlan`; module doc)."""
    movable = _movable_joints(plant, model)
    for joint in movable:
        if joint.num_velocities() != 1:
            raise ValueError(
                f"robot.model = {config.model!r} is not allowed: joint {joint.name()!r} has "
                f"{joint.num_velocities()} degrees of freedom; an arm's joints have one each"
            )
    if not plant.HasFrameNamed(config.tcp_frame, model):
        links = sorted(plant.get_body(index).name() for index in plant.GetBodyIndices(model))
        raise ScenarioError(
            "robot.tcp_frame",
            repr(config.tcp_frame),
            f"must be a frame of robot.model, which has no such frame; its links are "
            f"{', '.join(links)} (a TCP is usually a tool or flange link)",
        )
    by_name = {joint.name(): joint for joint in movable}
    given = dict(config.locked_joints_rad)
    for name, value in given.items():
        if name not in by_name:
            raise ScenarioError(
                f"robot.locked_joints_rad.{name}",
                repr(value),
                f"must name a movable joint of robot.model; its movable joints are "
                f"{', '.join(by_name)}",
            )
    chain = _chain_to(plant, model, config.tcp_frame)
    mimics = {
        follower: tag
        for follower, tag in _mimic_tags(source).items()
        if follower in by_name and tag[0] in by_name
    }
    locked = dict(given)
    off_chain = [joint for joint in movable if joint.index() not in chain]
    # Leaders first, so that a follower can sit where its leader puts it.
    for joint in sorted(off_chain, key=lambda joint: joint.name() in mimics):
        if joint.name() in locked:
            continue
        low = float(joint.position_lower_limits()[0])
        high = float(joint.position_upper_limits()[0])
        value = LOCKED_JOINT_DEFAULT
        leader = mimics.get(joint.name())
        if leader is not None and leader[0] in locked:
            value = leader[1] * locked[leader[0]] + leader[2]
        locked[joint.name()] = min(max(value, low), high)
    for name, value in given.items():
        joint = by_name[name]
        low = float(joint.position_lower_limits()[0])
        high = float(joint.position_upper_limits()[0])
        if not low <= value <= high:
            raise ScenarioError(
                f"robot.locked_joints_rad.{name}",
                repr(value),
                f"must lie in the joint's limits [{low!r}, {high!r}] (the model's)",
            )
    for follower, (leader, _, _) in mimics.items():
        if follower in locked and leader in locked:
            continue  # welded both: the coupling goes with them
        if follower in locked or leader in locked:
            free = leader if follower in locked else follower
            problem = f"{free!r} is not locked while the other one is"
        else:
            problem = (
                "the task moves both, and the controller's model cannot couple them "
                "(Drake's coupler constraint acts in the simulated plant only)"
            )
        raise ScenarioError(
            "robot.model",
            repr(config.model),
            f"its joint {follower!r} mimics joint {leader!r} (a <mimic> tag) and {problem}; "
            f"lock both with robot.locked_joints_rad ({{{follower}: value, {leader}: value}}), "
            f"or choose a robot.tcp_frame before them",
        )
    order = [joint.name() for joint in movable]
    return JointPlan(
        task_joints=tuple(name for name in order if name not in locked),
        locked_joints_rad=tuple((name, locked[name]) for name in order if name in locked),
        defaulted=tuple(name for name in order if name in locked and name not in given),
    )


def _locked_pose(joint, value: float):
    """X_FM of a one-degree-of-freedom joint at ``value`` (a RigidTransform)."""
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint

    if isinstance(joint, RevoluteJoint):
        return RigidTransform(RotationMatrix(AngleAxis(value, joint.revolute_axis())), [0, 0, 0])
    if isinstance(joint, PrismaticJoint):
        return RigidTransform(np.asarray(joint.translation_axis()) * value)
    return None


def _lock_joints(plant, model, config: RobotModelConfig, plan: JointPlan, constraints) -> None:
    """Welds each locked joint of the plan at its value (same name, same frames)."""
    from pydrake.multibody.tree import WeldJoint

    if not plan.locked_joints_rad:
        return
    # The parse's constraints are its <mimic> couplers, whose joints are all
    # locked here (the plan refuses the rest): they go with the joints.
    # Drake removes a joint only from a plant without constraints.
    for constraint in constraints:
        plant.RemoveConstraint(constraint)
    if plant.num_constraints():
        raise ScenarioError(
            "robot.model",
            repr(config.model),
            f"its joints {', '.join(name for name, _ in plan.locked_joints_rad)} must be "
            "locked, and the plant holds constraints that are not the model's <mimic> tags "
            "(Drake cannot remove a joint then); add the arm to a plant before any constraint",
        )
    for name, value in plan.locked_joints_rad:
        joint = plant.GetJointByName(name, model)
        pose = _locked_pose(joint, value)
        if pose is None:
            raise ScenarioError(
                f"robot.locked_joints_rad.{name}",
                repr(value),
                f"must name a revolute or prismatic joint; {name!r} is a "
                f"{type(joint).__name__}, which cannot be locked",
            )
        for index in plant.GetJointActuatorIndices():
            if plant.get_joint_actuator(index).joint().index() == joint.index():
                plant.RemoveJointActuator(plant.get_joint_actuator(index))
        parent, child = joint.frame_on_parent(), joint.frame_on_child()
        plant.RemoveJoint(joint)
        plant.AddJoint(WeldJoint(name, parent, child, pose))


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
    # GetJointActuatorIndices(model) is empty before Finalize: scan them all
    # (by index list: a locked joint's actuator left a gap).
    actuated = set()
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        if actuator.model_instance() == model:
            actuated.add(actuator.joint().index())
    for joint in _movable_joints(plant, model):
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
        locked = joint_plan(config).locked_joints_rad
        note = (
            f"; locked, not in q: {', '.join(f'{name} = {value!r}' for name, value in locked)} "
            "(robot.locked_joints_rad sets them)"
            if locked
            else ""
        )
        raise ScenarioError(
            "robot.home_position_rad",
            _shown(config.home_position_rad),
            f"must have {n} values, one per joint of q ({', '.join(names)}){note}",
        )
    for index in range(n):
        if not low[index] <= home[index] <= high[index]:
            raise ScenarioError(
                f"robot.home_position_rad[{index}]",
                _shown(home[index]),
                f"must lie in the limits of joint {names[index]}, "
                f"[{_shown(low[index])}, {_shown(high[index])}] (the model's); "
                "choose a home inside them",
            )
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


def _shown(value) -> str:
    """A number or a vector as a user writes it (no numpy reprs): 0.5, [0.0, 1.2]."""
    if np.ndim(value):
        return "[" + ", ".join(_shown(item) for item in np.ravel(value)) + "]"
    return repr(float(value))


def _limits(config, name: str, given, model_limits: np.ndarray) -> np.ndarray:
    if given is None:
        if not np.isfinite(model_limits).all() or (model_limits <= 0.0).any():
            raise ScenarioError(
                f"robot.{name}",
                "null",
                f"must be set for robot.model = {config.model!r}: the model gives no finite "
                f"positive limit for every joint ({_shown(model_limits)}); set one value per "
                "joint of q",
            )
        return np.asarray(model_limits, dtype=float)
    given = np.asarray(given, dtype=float)
    for index, (value, limit) in enumerate(zip(given, model_limits, strict=True)):
        require_in_range(f"robot.{name}[{index}]", value, 0.0, limit, low_inclusive=False)
    return given
