"""Typed configuration of the arm experiment, loadable from YAML.

An :class:`ArmScenario` holds what the arm job needs: the generic MSEA stack's
sections (the same classes as the slider's :class:`msea_drake.scenes.slider.scenario.Scenario`:
robot timing and jerk, sensor, estimator, the obstacle's bubble model, IC,
SEA and MSEA parameters) plus three arm sections: the scene (contact model,
the person; :class:`msea_drake.scenes.arm.world_config.ArmSceneSection`,
re-exported here), the TCP's Cartesian reference and the task-space
impedance. ``msea_drake/scenarios/arm.yaml`` holds the defaults; docs/arm.md
explains every value.

The stack is built from :meth:`ArmScenario.stack_config`, which holds
exactly what the stack reads; ``robot.mass_kg`` is a representative
effective mass along u, used only for the Remark 5 check
(1/2 m max|xdot_ref|^2 < E_max). Per tick the laws use m_u of the projection.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np

from msea_drake.config import (
    config_from_yaml,
    load_config,
    packaged_scenarios,
    with_values,
)
from msea_drake.controllers.registry import CONTROLLER_NAMES, CONTROLLERS
from msea_drake.core.bubble import ObstacleBubbleParams
from msea_drake.core.camera_placement import place_camera
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.kinetic_guard import KineticGuardParams
from msea_drake.core.neighbour_guard import NeighbourGuardParams
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits
from msea_drake.core.pfl import PflParams
from msea_drake.core.ssm import SsmParams, SsmPathParams
from msea_drake.core.validation import (
    require_choice,
    require_in_range,
    require_non_negative,
    require_positive,
    require_vector,
)
from msea_drake.robots.model import RobotModelConfig
from msea_drake.scenes.arm.cases import CASE_NAMES
from msea_drake.scenes.arm.control_plant import make_arm_control_plant
from msea_drake.scenes.arm.model_gains import NOMINAL_TASK_GAINS, TaskGains, task_gains
from msea_drake.scenes.arm.world_config import ArmSceneSection
from msea_drake.stack_config import SensorConfig, StackConfig

#: The orthogonal-direction laws :class:`TaskImpedanceConfig` offers.
ORTHOGONAL_LAWS = ("nominal", "sea")


#: The controllers the arm scene runs, in table order: every row of the
#: controller table (``msea_drake.controllers.registry``; the arm offers
#: everything a row may need, ``ARM_OFFERS``).
ARM_CONTROLLER_NAMES = CONTROLLER_NAMES

#: What ``msea-drake arm`` and the arm campaign run without ``--controllers``:
#: the rows with ``default_on_arm``, the paper's comparison (IC, SEA, MSEA).
#: SSM and PFL add ~5-15 s each per 6 s run; ask for them with
#: ``--controllers IC,SEA,SSM,PFL,MSEA``.
ARM_DEFAULT_CONTROLLERS = tuple(
    spec.name for spec in CONTROLLERS if spec.default_on_arm and spec.name in ARM_CONTROLLER_NAMES
)


@dataclasses.dataclass(frozen=True)
class ArmSsmSection(SsmPathParams, SsmParams):
    """The YAML ``ssm`` section on the arm: S_p's closed form and the path's time scaling.

    Both an :class:`msea_drake.core.ssm.SsmParams` (T_r, a, C, Z_d, Z_r,
    the nominal impedance k_0, b_0 along u, the tick; the governor's
    ``max_speed_m_per_s`` caps only the logged v_allowed on the arm) and an
    :class:`msea_drake.core.ssm.SsmPathParams` (the time-scaled reference,
    ``PathTimeScaling``: ``max_rate_increase_per_s``,
    ``human_speed_margin_m_per_s``). The stack and the controller side take
    the section itself as either; nothing copies its fields.
    """

    stiffness_N_per_m: float = 1000.0
    damping_N_s_per_m: float = 100.0
    sensor_uncertainty_m: float = 0.006

    def __post_init__(self) -> None:
        SsmParams.__post_init__(self)
        SsmPathParams.__post_init__(self)


@dataclasses.dataclass(frozen=True)
class ObstacleBubbleSection:
    """The YAML ``obstacle`` section on the arm: the person's bubble model.

    The scene drives the person itself (``scene.human_path``), so only the
    eq. (10) model is read here, for every body part.

    Attributes:
        bubble: the K functions and dbar_O of eq. (10).
    """

    bubble: ObstacleBubbleParams = ObstacleBubbleParams()


@dataclasses.dataclass(frozen=True)
class ArmRobotSection(RobotLimits, RobotModelConfig):
    """The YAML ``robot`` section: which arm (the model keys) and the stack's timing.

    Both a :class:`msea_drake.robots.model.RobotModelConfig` (``model``,
    ``tcp_frame``, ``tcp_offset_m``, ``base_position_m``, ``base_rpy_rad``,
    ``home_position_rad``, ``locked_joints_rad``, ``torque_limits_N_m``,
    ``velocity_limits_rad_per_s``, ``collision``; docs/robots.md explains
    them) and the stack's :class:`msea_drake.core.params.RobotLimits`, with
    the arm's defaults below. The scene, the control plant and the stack take
    the section itself as either; nothing copies its fields.

    Attributes:
        max_jerk_m_per_s3: j_m (m/s^3) of the Stage II profile (eqs. 8-9).
        control_period_s: T_R (s), the controller's period = the plant step.
        mass_kg: a representative m_u (kg), read only by the Remark 5 check
            (1/2 m max|xdot_ref|^2 < E_max); per tick the laws use m_u of the
            projection.
        max_force_N: not read on the arm (F_m,u comes from the torque limits
            per tick); kept so that files that set it keep loading.
    """

    max_jerk_m_per_s3: float = 6500.0
    control_period_s: float = 0.001
    mass_kg: float = 3.0
    max_force_N: float = 100.0

    def __post_init__(self) -> None:
        RobotModelConfig.__post_init__(self)
        RobotLimits.__post_init__(self)


@dataclasses.dataclass(frozen=True)
class CartesianReference:
    """The TCP's periodic reference, per world axis a sinusoid.

    p_ref,j(t) = c_j + a_j sin(w_j t + phi_j); dp_ref,j/dt = a_j w_j cos(...).
    The default is a pick-and-place-like sweep: y from -A to +A and back
    (w, phase -pi/2), z lifted by h at both ends and lowest in the middle
    (2 w), where the human's hand reaches in.

    Attributes:
        center_m: c (m), world.
        amplitude_m: a (m), each |a_j| <= 1.
        angular_frequency_rad_per_s: w (rad/s), each in [0, 20].
        phase_rad: phi (rad), finite.
        orientation_rpy_rad: the TCP's constant reference orientation
            (roll, pitch, yaw, rad); (pi, 0, 0): pointing down.
        hold_after_s: None (default): the sinusoids for all t. A time t_h
            (s) in (0, 1000]: from t_h on the reference holds p_ref(t_h) at
            rest (a move that ends at a point, the clamp case's descent
            onto the table). Its velocity steps to 0 at t_h unless t_h is a
            turning point of every moving axis.
    """

    center_m: tuple[float, float, float] = (0.5, 0.0, 0.3)
    amplitude_m: tuple[float, float, float] = (0.0, 0.2, -0.03)
    angular_frequency_rad_per_s: tuple[float, float, float] = (0.0, math.pi, 2.0 * math.pi)
    phase_rad: tuple[float, float, float] = (0.0, -0.5 * math.pi, -0.5 * math.pi)
    orientation_rpy_rad: tuple[float, float, float] = (math.pi, 0.0, 0.0)
    hold_after_s: float | None = None

    def __post_init__(self) -> None:
        for name in (
            "center_m",
            "amplitude_m",
            "angular_frequency_rad_per_s",
            "phase_rad",
            "orientation_rpy_rad",
        ):
            object.__setattr__(self, name, require_vector(name, getattr(self, name), 3))
        for index, value in enumerate(self.amplitude_m):
            require_in_range(f"amplitude_m[{index}]", value, -1.0, 1.0)
        for index, value in enumerate(self.angular_frequency_rad_per_s):
            require_in_range(f"angular_frequency_rad_per_s[{index}]", value, 0.0, 20.0)
        if self.hold_after_s is not None:
            require_in_range("hold_after_s", self.hold_after_s, 0.0, 1000.0, low_inclusive=False)

    def position_m(self, time_s: float) -> np.ndarray:
        """p_ref(t) (m)."""
        if self.hold_after_s is not None:
            time_s = min(time_s, self.hold_after_s)
        angle = np.multiply(self.angular_frequency_rad_per_s, time_s) + self.phase_rad
        return np.add(self.center_m, np.multiply(self.amplitude_m, np.sin(angle)))

    def velocity_m_per_s(self, time_s: float) -> np.ndarray:
        """dp_ref/dt (m/s)."""
        if self.hold_after_s is not None and time_s >= self.hold_after_s:
            return np.zeros(3)
        omega = np.asarray(self.angular_frequency_rad_per_s)
        angle = omega * time_s + self.phase_rad
        return np.multiply(self.amplitude_m, omega * np.cos(angle))

    def sweep_box_corners_m(self) -> np.ndarray:
        """The 8 corners (8, 3) (m) of the box c +- |a| that holds the reference."""
        centre = np.asarray(self.center_m, dtype=float)
        amplitude = np.abs(np.asarray(self.amplitude_m, dtype=float))
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return centre + signs * amplitude

    @property
    def max_speed_m_per_s(self) -> float:
        """An upper bound of |dp_ref/dt| (m/s): the norm of the per-axis peaks."""
        peaks = np.abs(np.multiply(self.amplitude_m, self.angular_frequency_rad_per_s))
        return float(np.linalg.norm(peaks))


@dataclasses.dataclass(frozen=True)
class TaskImpedanceConfig:
    """The task-space impedance at the TCP and the null-space posture term.

    The six gains may be left unset (None, YAML ``null`` or absent, as in
    ``arm.yaml``): each then gets its nominal value capped for the arm's own
    inertia at q(0) (:func:`msea_drake.scenes.arm.model_gains.task_gains`,
    docs/robots.md "Gains from the model"). :meth:`ArmScenario.controller_config`
    hands the controller the values applied.

    Attributes:
        stiffness_N_per_m: k_p (N/m), the nominal translational stiffness
            orthogonal to u, in (0, 1e5]; None: from the model.
        damping_N_s_per_m: b_p (N s/m), >= 0; None: from the model.
        rotational_stiffness_N_m_per_rad: K_r (N m/rad), >= 0: holds the
            reference orientation; None: from the model.
        rotational_damping_N_m_s_per_rad: B_r (N m s/rad), >= 0; None: from
            the model.
        posture_stiffness_N_m_per_rad: k_q (N m/rad), >= 0, toward q(0),
            projected into the task's null space; None: from the model.
        posture_damping_N_m_s_per_rad: b_q (N m s/rad), >= 0, likewise.
        orthogonal_law: "nominal": (k_p, b_p) orthogonal to u for every
            controller. "sea": for the SEA baseline, the orthogonal
            impedance obeys the SEA energy and power limits too (the task-
            space energy, see docs/arm.md); IC and MSEA keep the nominal.
        neighbour_guard: MSEA's speed limit towards the obstacles other than
            the critical one, in Stages II and III
            (:class:`msea_drake.core.neighbour_guard.NeighbourGuardParams`;
            docs/interpretation.md, "Several parts in reach"). The other controllers
            never get it: they are the baselines.
        kinetic_guard: MSEA's Stage III kinetic guard: while the arm's
            kinetic energy 1/2 qdot^T M qdot exceeds E_SAFE, every joint's
            velocity is damped alike, which bounds the energy along every
            axis u can turn to
            (:class:`msea_drake.core.kinetic_guard.KineticGuardParams`;
            docs/interpretation.md, "The kinetic guard"). MSEA's only; off
            by default.
    """

    stiffness_N_per_m: float | None = None
    damping_N_s_per_m: float | None = None
    rotational_stiffness_N_m_per_rad: float | None = None
    rotational_damping_N_m_s_per_rad: float | None = None
    posture_stiffness_N_m_per_rad: float | None = None
    posture_damping_N_m_s_per_rad: float | None = None
    orthogonal_law: str = "sea"
    neighbour_guard: NeighbourGuardParams = NeighbourGuardParams()
    kinetic_guard: KineticGuardParams = KineticGuardParams()

    def __post_init__(self) -> None:
        if self.stiffness_N_per_m is not None:
            require_in_range(
                "stiffness_N_per_m", self.stiffness_N_per_m, 0.0, 1e5, low_inclusive=False
            )
        for key in NOMINAL_TASK_GAINS:
            if key != "stiffness_N_per_m" and getattr(self, key) is not None:
                require_non_negative(key, getattr(self, key))
        require_choice("orthogonal_law", self.orthogonal_law, ORTHOGONAL_LAWS)

    def given_gains(self) -> dict:
        """Gain key -> the value set, None where it comes from the model."""
        return {key: getattr(self, key) for key in NOMINAL_TASK_GAINS}


@dataclasses.dataclass(frozen=True)
class ArmControllerConfig:
    """What the arm's controller side reads: the task controller, the reference
    and SSM's time scaling (:meth:`ArmScenario.controller_config`).

    Attributes:
        control_period_s: T_R (s).
        robot: the arm's model keys (the controller's own robot-only plant).
        reference: the TCP's Cartesian reference.
        task: the task-space impedance, posture terms and MSEA's neighbour
            guard.
        estimator: eq. (11)'s estimator (SSM's time scaling reads its
            window and range).
        sea: the SEA limits (the SEA baseline's orthogonal impedance).
        ssm: SSM's S_p parameters.
        ssm_path: SSM's time scaling of the reference.
    """

    control_period_s: float
    robot: RobotModelConfig
    reference: CartesianReference
    task: TaskImpedanceConfig
    estimator: EstimatorParams
    sea: SeaLimits
    ssm: SsmParams
    ssm_path: SsmPathParams


@dataclasses.dataclass(frozen=True)
class ArmScenario:
    """One arm experiment (defaults: ``msea_drake/scenarios/arm.yaml``).

    Attributes:
        name: a label.
        duration_s: simulated time (s), > 0.
        seed: sensor-noise seed, >= 0.
        robot: the arm (its model file, TCP frame, base pose, home
            posture, limits, collision choice) and the stack's timing
            (:class:`ArmRobotSection`).
        sensor: range noise and dropout.
        estimator: eq. (11).
        obstacle: the bubble model (eq. 10) of every body part (the scene
            drives the human).
        ic, sea, msea: the three controllers' laws along u.
        ssm: SSM's S_p, its impedance along u and the time scaling of the
            TCP's reference (:class:`ArmSsmSection`, docs/arm.md).
        pfl: PFL's speed cap (its impedance is ``ic``'s).
        scene: the scene's YAML values, the person among them
            (:class:`msea_drake.scenes.arm.world_config.ArmSceneSection`, a
            :class:`msea_drake.humans.person.PersonConfig`); the built scene
            embeds it (``ArmSceneConfig.scene``).
        reference: the TCP's Cartesian reference.
        task: the task-space impedance and posture terms.
        case: which situation the scenario builds, and so which claims its
            summary.json carries (``msea_drake.scenes.arm.cases.CASE_NAMES``).
    """

    name: str = "arm"
    duration_s: float = 6.0
    seed: int = 0
    robot: ArmRobotSection = ArmRobotSection()
    sensor: SensorConfig = SensorConfig()
    estimator: EstimatorParams = EstimatorParams()
    obstacle: ObstacleBubbleSection = ObstacleBubbleSection()
    ic: ImpedanceGains = ImpedanceGains(1000.0, 100.0)
    sea: SeaLimits = SeaLimits(1000.0, 1.0, 2.0)
    msea: MseaParams = MseaParams()
    scene: ArmSceneSection = dataclasses.field(default_factory=ArmSceneSection)
    reference: CartesianReference = CartesianReference()
    task: TaskImpedanceConfig = TaskImpedanceConfig()
    ssm: ArmSsmSection = ArmSsmSection()
    pfl: PflParams = PflParams()
    case: str = "transient"

    def __post_init__(self) -> None:
        require_positive("duration_s", self.duration_s)
        require_choice("case", self.case, CASE_NAMES)
        if not math.isclose(self.ssm.control_period_s, self.robot.control_period_s, rel_tol=1e-9):
            raise ValueError(
                f"ssm.control_period_s = {self.ssm.control_period_s!r} is not allowed: it "
                f"must equal robot.control_period_s = {self.robot.control_period_s!r}"
            )
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed = {self.seed!r} is out of range: it must be an integer >= 0")
        # Remark 5: the reference must be trackable within E_max (along u,
        # with the representative m_u of robot.mass_kg).
        self.msea.check_reference_speed(self.robot.mass_kg, self.reference.max_speed_m_per_s)
        # The keys only the model can check (joint count, limits, frames).
        make_arm_control_plant(self.robot)

    def stack_config(self, body_regions: tuple = ()) -> StackConfig:
        """What the MSEA stack reads: robot timing and limits, sensor,
        estimator, the bubble model and the five controllers' parameters.

        Args:
            body_regions: the region of each of the scene's obstacles, in
                its order (``build_arm_diagram`` passes the built scene's),
                for PFL's cap; empty: PFL caps nothing.
        """
        return StackConfig(
            robot=self.robot,
            sensor=self.sensor_config(),
            estimator=self.estimator,
            bubbles=(self.obstacle.bubble,),
            ic=self.ic,
            sea=self.sea,
            msea=self.msea,
            ssm=self.ssm,
            pfl=self.pfl,
            # The arm time-scales the TCP's reference (PathTimeScaling).
            ssm_path=self.ssm,
            body_regions=tuple(body_regions),
        )

    def sensor_config(self) -> SensorConfig:
        """The ``sensor`` section, with a depth camera the file does not place
        (or aim) placed from the scene
        (:func:`msea_drake.core.camera_placement.place_camera`: across the line
        from the reference's sweep to the hand's path), and a given position
        aimed at the workspace's centre when ``target_m`` is not given."""
        camera = self.sensor.camera
        if self.sensor.kind != "depth_camera" or camera.is_placed:
            return self.sensor
        path = self.scene.human_path
        position_m, target_m = place_camera(
            self.reference.sweep_box_corners_m(),
            [path.hand_retracted_position_m, path.hand_extended_position_m],
            self.robot.base_position_m,
            fov_y_rad=camera.fov_y_rad,
            aspect=camera.width_px / camera.height_px,
            min_depth_m=camera.min_depth_m,
            target_m=camera.target_m,
        )
        if camera.position_m is not None:
            # Given: only aimed at the workspace.
            position_m = camera.position_m
        placed = dataclasses.replace(camera, position_m=position_m, target_m=target_m)
        return dataclasses.replace(self.sensor, camera=placed)

    def controller_config(self) -> "ArmControllerConfig":
        """What the arm's controller side reads (``ArmMseaScene``): derived once.

        The builder hands this, not the scenario, to the controller side, so
        the controller can be built from these values alone (e.g. for a
        station in another process).
        """
        gains = self.task_gains()
        return ArmControllerConfig(
            control_period_s=self.robot.control_period_s,
            robot=self.robot,
            reference=self.reference,
            # Every gain a number: the scenario's, or the model's (task_gains).
            task=dataclasses.replace(self.task, **gains.values),
            estimator=self.estimator,
            sea=self.sea,
            ssm=self.ssm,
            ssm_path=self.ssm,
        )

    def task_gains(self) -> TaskGains:
        """The task gains applied, each the scenario's or derived from the arm's
        model at q(0) (:func:`msea_drake.scenes.arm.model_gains.task_gains`)."""
        return task_gains(
            self.robot,
            self.reference,
            self.task.given_gains(),
            self.robot.control_period_s,
        )

    def with_values(self, values: dict) -> "ArmScenario":
        """A copy with fields changed by dotted path (``{"scene.contact_model": "point"}``)."""
        return with_values(self, values)


def arm_scenario_from_yaml(text: str, folder: Path | None = None) -> ArmScenario:
    """An ArmScenario from YAML text (``extends`` allowed).

    Args:
        text: the YAML.
        folder: the folder a relative ``robot.model`` path (and ``extends``)
            is relative to (default: the working directory).

    Raises:
        ScenarioError: on malformed YAML, unknown keys or invalid values.
    """
    return config_from_yaml(ArmScenario, text, folder)


def packaged_arm_scenarios() -> tuple[str, ...]:
    """The file names of the shipped arm scenarios (``arm*.yaml``)."""
    return packaged_scenarios("arm")


def load_arm_scenario(path: str | Path | None = None) -> ArmScenario:
    """Loads an arm scenario YAML.

    Args:
        path: a YAML file; or the name of a shipped scenario (``arm`` or
            ``arm.yaml``, see :func:`packaged_arm_scenarios`) when no such
            file exists; None: the shipped ``arm.yaml``.

    Raises:
        ScenarioError: for a missing file or invalid content.
    """
    return load_config(ArmScenario, path, "arm.yaml", prefix="arm")
