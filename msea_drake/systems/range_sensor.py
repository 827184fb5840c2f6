"""A simulated exteroceptive range sensor: the robot-obstacle gap d_S.

The paper's robot "is equipped with an exteroceptive sensor that measures the
distance to an obstacle d_S" (Section II) that enters the safety metric
through eq. (7) (dbar = min(d_S, d_P)) and the estimator of eq. (11).

``RangeSensor`` reads the gap from SceneGraph as the signed distance between
the robot's and the obstacle's collision geometries (in the 1-DOF scene,
exactly x_O - x_R: positive when apart, minus the penetration in contact) and
adds Gaussian noise. Samples can be dropped with a given probability, and gaps
beyond the sensor's maximum range are not measured; either way the ``valid``
output is 0 and ``range_m`` is NaN, as a real sensor reports no number, and
downstream estimators must skip such samples.

All randomness lives in the Context: the noise and the dropout draws come from
two Drake ``RandomSource`` systems (Gaussian and uniform) sampled every sensor
period, so ``diagram.SetRandomContext(context, RandomGenerator(seed))`` makes
a run reproducible and two Contexts of one Diagram independent.

Timing: the outputs are computed from the current geometry and the random
samples currently held, so a consumer that samples every T_s on the same
grid as the random sources (offset 0) gets a fresh, independent sample each
tick, taken at its own tick time, with no added delay.
"""

import math
from typing import Protocol

from pydrake.common import RandomDistribution
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId, QueryObject, SceneGraph
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiagramBuilder,
    InputPort,
    LeafSystem,
    OutputPort,
    ValueProducer,
)
from pydrake.systems.primitives import RandomSource

from msea_drake.core.validation import (
    require_in_range,
    require_non_negative,
    require_positive,
)


class RangeSensor(LeafSystem):
    """Noisy, dropping range sensor between two geometries.

    Input ports:
        geometry_query: SceneGraph's QueryObject (abstract).
        noise: Standard normal sample n (dimensionless), held per period.
        dropout_uniform: Uniform sample u in [0, 1), held per period.

    Output ports:
        range_m: d_S = signed distance + sigma n (m), or NaN when invalid.
        valid: 1.0 for a measurement, 0.0 when the sample is dropped
            (u < p) or the true gap exceeds ``max_range_m``.
    """

    def __init__(
        self,
        robot_geometry_id: GeometryId,
        obstacle_geometry_id: GeometryId,
        noise_std_m: float = 0.0,
        dropout_probability: float = 0.0,
        max_range_m: float = math.inf,
    ) -> None:
        """Builds the sensor.

        Args:
            robot_geometry_id: Robot geometry (proximity role).
            obstacle_geometry_id: Obstacle geometry (proximity role).
            noise_std_m: sigma (m), >= 0.
            dropout_probability: p in [0, 1].
            max_range_m: Largest measurable true gap (m), > 0 (inf: none).

        Raises:
            ValueError: If a parameter is out of range.
        """
        super().__init__()
        self._robot_geometry_id = robot_geometry_id
        self._obstacle_geometry_id = obstacle_geometry_id
        self._noise_std_m = require_non_negative("noise_std_m", noise_std_m)
        self._dropout_probability = require_in_range(
            "dropout_probability", dropout_probability, 0.0, 1.0
        )
        max_range_m = float(max_range_m)
        if max_range_m != math.inf:
            require_positive("max_range_m", max_range_m)
        self._max_range_m = max_range_m
        self._query_port = self.DeclareAbstractInputPort(
            "geometry_query", AbstractValue.Make(QueryObject())
        )
        self._noise_port = self.DeclareVectorInputPort("noise", 1)
        self._dropout_port = self.DeclareVectorInputPort("dropout_uniform", 1)
        # Both outputs share one computation per context change.
        self._measurement_cache = self.DeclareCacheEntry(
            description="range measurement [range_m, valid]",
            value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make(BasicVector(2)),
                calc=self._calc_measurement_value,
            ),
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )
        self._range_port = self.DeclareVectorOutputPort(
            "range_m",
            1,
            lambda context, output: output.SetAtIndex(0, self._measurement(context)[0]),
            prerequisites_of_calc={self._measurement_cache.ticket()},
        )
        self._valid_port = self.DeclareVectorOutputPort(
            "valid",
            1,
            lambda context, output: output.SetAtIndex(0, self._measurement(context)[1]),
            prerequisites_of_calc={self._measurement_cache.ticket()},
        )

    @property
    def noise_std_m(self) -> float:
        """sigma (m)."""
        return self._noise_std_m

    @property
    def dropout_probability(self) -> float:
        """p (dimensionless)."""
        return self._dropout_probability

    @property
    def max_range_m(self) -> float:
        """Largest measurable gap (m)."""
        return self._max_range_m

    def get_geometry_query_input_port(self) -> InputPort:
        """QueryObject input (abstract)."""
        return self._query_port

    def get_noise_input_port(self) -> InputPort:
        """Standard normal noise sample input (dimensionless)."""
        return self._noise_port

    def get_dropout_input_port(self) -> InputPort:
        """Uniform [0, 1) sample input deciding dropouts."""
        return self._dropout_port

    def get_range_output_port(self) -> OutputPort:
        """Measured range d_S (m), NaN when invalid."""
        return self._range_port

    def get_valid_output_port(self) -> OutputPort:
        """1.0 for a valid measurement, else 0.0."""
        return self._valid_port

    def true_gap_m(self, context: Context) -> float:
        """The noise-free signed distance (m) between the two geometries."""
        query_object = self._query_port.Eval(context)
        pair = query_object.ComputeSignedDistancePairClosestPoints(
            self._robot_geometry_id, self._obstacle_geometry_id
        )
        return pair.distance

    def _measurement(self, context: Context) -> tuple[float, float]:
        measurement = self._measurement_cache.Eval(context)
        return measurement[0], measurement[1]

    def _calc_measurement_value(self, context: Context, value) -> None:
        gap_m = self.true_gap_m(context)
        noise = float(self._noise_port.Eval(context)[0])
        uniform = float(self._dropout_port.Eval(context)[0])
        # A NaN draw (never expected from RandomSource) counts as dropped, the
        # safe side for the consumer.
        dropped = not (uniform >= self._dropout_probability) or not math.isfinite(noise)
        out_of_range = not (gap_m <= self._max_range_m)
        measurement = value.get_mutable_value()
        if dropped or out_of_range:
            measurement.SetFromVector([math.nan, 0.0])
        else:
            measurement.SetFromVector([gap_m + self._noise_std_m * noise, 1.0])


class RangeSensorScene(Protocol):
    """What ``add_range_sensor`` needs from a scene (e.g. ``OneDofScene``)."""

    scene_graph: SceneGraph
    robot_geometry_id: GeometryId
    obstacle_geometry_id: GeometryId


def add_range_sensor(
    builder: DiagramBuilder,
    scene: RangeSensorScene,
    sigma_m: float,
    sample_period_s: float,
    dropout_probability: float = 0.0,
    max_range_m: float = math.inf,
    *,
    name: str = "range_sensor",
) -> RangeSensor:
    """Adds a RangeSensor with its two random sources and wires them.

    Args:
        builder: The builder holding ``scene``.
        scene: Provides the SceneGraph and the two geometry ids.
        sigma_m: Noise standard deviation (m), >= 0.
        sample_period_s: Sensor period T_s (s), > 0: a new noise and dropout
            draw every T_s.
        dropout_probability: Probability p in [0, 1] that a sample is dropped.
        max_range_m: Largest measurable gap (m), > 0 (inf: unlimited).
        name: Name of the sensor system (sources get suffixes).

    Returns:
        The sensor; seed a run with
        ``diagram.SetRandomContext(context, RandomGenerator(seed))``.
    """
    sample_period_s = require_positive("sample_period_s", sample_period_s)
    sensor = builder.AddNamedSystem(
        name,
        RangeSensor(
            scene.robot_geometry_id,
            scene.obstacle_geometry_id,
            noise_std_m=sigma_m,
            dropout_probability=dropout_probability,
            max_range_m=max_range_m,
        ),
    )
    noise_source = builder.AddNamedSystem(
        f"{name}_noise",
        RandomSource(RandomDistribution.kGaussian, 1, sample_period_s),
    )
    dropout_source = builder.AddNamedSystem(
        f"{name}_dropout",
        RandomSource(RandomDistribution.kUniform, 1, sample_period_s),
    )
    builder.Connect(
        scene.scene_graph.get_query_output_port(),
        sensor.get_geometry_query_input_port(),
    )
    builder.Connect(noise_source.get_output_port(), sensor.get_noise_input_port())
    builder.Connect(dropout_source.get_output_port(), sensor.get_dropout_input_port())
    return sensor
