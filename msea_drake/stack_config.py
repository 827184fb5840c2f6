"""What the MSEA stack reads: :class:`StackConfig`, shared by every scene.

``msea_drake.diagrams.msea_stack.add_msea_stack`` builds the range sensor,
PerceptionEstimator, StageFsm and TankImpedanceController from exactly these
values: the robot's timing and limits (T_R, j_m, F_m for eq. 8), the range
sensor, the estimator (eq. 11), each obstacle's bubble model (eq. 10) and the
controllers' parameters (one per row of ``msea_drake.controllers.registry``)
and, for PFL, the body region each obstacle stands for. Each scene's scenario
holds them among its own sections and hands them over with ``stack_config()``.
"""

import dataclasses
import functools

from msea_drake.controllers.registry import CONTROLLERS, controller_spec
from msea_drake.core.braking import BrakingLimits
from msea_drake.core.bubble import ObstacleBubbleParams
from msea_drake.core.depth_camera import DepthCameraConfig
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.iso15066 import BodyRegion
from msea_drake.core.metric import SafetyMetricParams
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits
from msea_drake.core.pfl import PflParams
from msea_drake.core.ssm import SsmParams, SsmPathParams
from msea_drake.core.validation import require_choice, require_in_range, require_non_negative

#: How each controller is built from a :class:`StackConfig`: the factories of
#: the controller table (``msea_drake.controllers.registry.CONTROLLERS``).
CONTROLLER_FACTORIES = {spec.name: spec.factory for spec in CONTROLLERS}


#: ``SensorConfig.closest_pair_search`` choices.
CLOSEST_PAIR_SEARCHES = ("sensor_period", "every_tick")
#: ``SensorConfig.kind`` choices: SceneGraph's signed distances plus noise
#: (``msea_drake.systems.range_sensor``), or a rendered depth camera
#: (``msea_drake.systems.depth_range_sensor``, docs/perception.md).
SENSOR_KINDS = ("geometry", "depth_camera")


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """The simulated range sensor (its period is ``estimator.sample_period_s``).

    Attributes:
        kind: "geometry" (default): SceneGraph's signed distances with the
            Gaussian noise and dropouts below; "depth_camera": ranges from
            the points of a rendered depth image (``camera``; the noise,
            dropout and pair-search keys here are not read), never from
            SceneGraph's distances.
        camera: the depth camera (read only when ``kind`` is
            "depth_camera"; its frame period is ``estimator.sample_period_s``).
        noise_sigma_m: Gaussian range noise, >= 0.
        dropout_probability: probability in [0, 1) that a sample is lost.
        closest_pair_search: how the contact axis (normal, witness points)
            is found when an obstacle has several robot geometry pairs (an
            arm): "sensor_period" (default) searches every pair at each
            sample (every T_s) and follows the closest one in between, one
            query per obstacle and tick; "every_tick" searches every pair at
            every tick. The ranges are always the full search's. On the
            1-DOF slider (one pair) both are the same.
    """

    noise_sigma_m: float = 0.005
    dropout_probability: float = 0.0
    closest_pair_search: str = "sensor_period"
    kind: str = "geometry"
    camera: DepthCameraConfig = DepthCameraConfig()

    def __post_init__(self):
        require_choice("sensor.kind", self.kind, SENSOR_KINDS)
        if not isinstance(self.camera, DepthCameraConfig):
            raise ValueError(
                f"sensor.camera = {self.camera!r} is not allowed: it must be a DepthCameraConfig"
            )
        require_choice(
            "sensor.closest_pair_search", self.closest_pair_search, CLOSEST_PAIR_SEARCHES
        )
        require_non_negative("sensor.noise_sigma_m", self.noise_sigma_m)
        require_in_range(
            "sensor.dropout_probability",
            self.dropout_probability,
            0.0,
            1.0,
            high_inclusive=False,
        )


@dataclasses.dataclass(frozen=True)
class StackConfig:
    """Everything the MSEA stack reads, and nothing else.

    Attributes:
        robot: m_R (the Remark 5 check), F_m, j_m and T_R (eq. 8; the
            controller's period).
        sensor: range noise, dropout and the closest-pair search.
        estimator: eq. (11): T_s, window, sigma floor, d_P, mode.
        bubbles: each obstacle's eq. (10) model, in the scene's obstacle
            order (a scene with more obstacles uses the first for the rest).
        ic, sea, msea, ssm, pfl: the controllers' parameters (PFL runs IC's
            gains, ``ic``, with its speed cap).
        ssm_path: None (the slider): SSM's governor scales the reference
            along u; an ``SsmPathParams`` (the arm): the scene time-scales
            its own reference (``msea_drake.core.ssm.PathTimeScaling``) and
            SSM along u adds its Z_v to the human speed.
        body_regions: the ISO/TS 15066 body region each obstacle stands for
            (``BodyRegion`` or None), in the scene's obstacle order: PFL's
            cap reads the critical obstacle's (docs/arm.md). Empty: none
            (the slider; PFL is then IC).
    """

    robot: RobotLimits = RobotLimits()
    sensor: SensorConfig = SensorConfig()
    estimator: EstimatorParams = EstimatorParams()
    bubbles: tuple[ObstacleBubbleParams, ...] = (ObstacleBubbleParams(),)
    ic: ImpedanceGains = ImpedanceGains()
    sea: SeaLimits = SeaLimits()
    msea: MseaParams = MseaParams()
    ssm: SsmParams = SsmParams()
    pfl: PflParams = PflParams()
    ssm_path: SsmPathParams | None = None
    body_regions: tuple[BodyRegion | None, ...] = ()

    def __post_init__(self):
        if self.ssm_path is not None and not isinstance(self.ssm_path, SsmPathParams):
            raise ValueError(
                f"ssm_path = {self.ssm_path!r} is not allowed: it must be an SsmPathParams or None"
            )
        regions = self.body_regions
        if not all(region is None or isinstance(region, BodyRegion) for region in regions):
            raise ValueError(
                f"body_regions = {self.body_regions!r} is not allowed: each must be a "
                "BodyRegion or None"
            )
        if not self.bubbles or not all(
            isinstance(bubble, ObstacleBubbleParams) for bubble in self.bubbles
        ):
            raise ValueError(
                f"bubbles = {self.bubbles!r} is not allowed: it must be a non-empty tuple of "
                "ObstacleBubbleParams"
            )

    @functools.cached_property
    def metric(self) -> SafetyMetricParams:
        """What eq. (7) needs for the first obstacle: braking, bubble, estimator."""
        return SafetyMetricParams(
            braking=BrakingLimits(
                max_acceleration_m_per_s2=self.robot.max_acceleration_m_per_s2,
                max_jerk_m_per_s3=self.robot.max_jerk_m_per_s3,
                control_period_s=self.robot.control_period_s,
            ),
            bubble=self.bubbles[0],
            estimator=self.estimator,
        )

    def obstacle_metrics(self, count: int | None = None) -> tuple[SafetyMetricParams, ...]:
        """Eq. (7)'s parameters per obstacle: each with its own bubble model.

        Args:
            count: the scene's number of obstacles (None: ``len(bubbles)``).
        """
        count = len(self.bubbles) if count is None else count
        last = len(self.bubbles) - 1
        return tuple(
            dataclasses.replace(self.metric, bubble=self.bubbles[min(i, last)])
            for i in range(count)
        )

    def make_controller(self, name: str):
        """The core controller named ``name`` (a row of the controller table)."""
        return controller_spec(name).factory(self)
