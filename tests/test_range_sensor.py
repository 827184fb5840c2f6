"""Tests of the simulated range sensor d_S (eqs. (7), (11) consume it)."""

import math

import numpy as np
import pytest
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from msea_drake.core.sinusoid import Sinusoid
from msea_drake.scenes.slider.world import SliderSceneConfig, add_slider_scene
from msea_drake.systems.range_sensor import RangeSensor, add_range_sensor

#: The Section V obstacle held still at x_O = 2.5 m.
STATIC_OBSTACLE = Sinusoid(offset_m=2.5, amplitude_m=0.0)

SAMPLE_PERIOD_S = 0.02  # T_s of the Section V defaults
NOISE_STD_M = 0.005  # sigma of the Section V defaults


class _SensorRig:
    """Scene + sensor + loggers sampling every T_s (the estimator's grid)."""

    def __init__(
        self,
        config,
        sigma_m,
        dropout_probability,
        max_range_m=math.inf,
        push_force_N=0.0,
    ):
        builder = DiagramBuilder()
        self.scene = add_slider_scene(builder, config)
        push = builder.AddSystem(ConstantVectorSource([push_force_N]))
        builder.Connect(push.get_output_port(), self.scene.robot_actuation_input_port)
        self.sensor = add_range_sensor(
            builder,
            self.scene,
            sigma_m,
            SAMPLE_PERIOD_S,
            dropout_probability,
            max_range_m,
        )
        self._loggers = {
            "range": LogVectorOutput(self.sensor.get_range_output_port(), builder, SAMPLE_PERIOD_S),
            "valid": LogVectorOutput(self.sensor.get_valid_output_port(), builder, SAMPLE_PERIOD_S),
            "robot": LogVectorOutput(self.scene.robot_state_output_port, builder, SAMPLE_PERIOD_S),
            "obstacle": LogVectorOutput(
                self.scene.obstacle_state_output_port, builder, SAMPLE_PERIOD_S
            ),
        }
        self.diagram = builder.Build()

    def run(self, duration_s, seed=None):
        """Simulates and returns (range_m, valid, true gap x_O - x_R)."""
        simulator = Simulator(self.diagram)
        context = simulator.get_mutable_context()
        self.scene.set_initial_state(context)
        if seed is not None:
            self.diagram.SetRandomContext(context, RandomGenerator(seed))
        simulator.AdvanceTo(duration_s)
        logs = {name: log.FindLog(context).data() for name, log in self._loggers.items()}
        gap_m = logs["obstacle"][0] - logs["robot"][0]
        return logs["range"][0], logs["valid"][0], gap_m


@pytest.fixture(scope="module")
def noisy_rig():
    # Free robot at 0, Section V obstacle path: gap between 1.5 m and 3.5 m.
    return _SensorRig(SliderSceneConfig(), NOISE_STD_M, dropout_probability=0.2)


def test_noise_free_range_equals_gap_from_plant_positions():
    range_m, valid, gap_m = _SensorRig(SliderSceneConfig(), 0.0, 0.0).run(4.0)
    assert len(range_m) == 201  # t = 0, 0.02, ..., 4.0
    assert np.all(valid == 1.0)
    # Sphere-box signed distance is analytic: measured error ~1e-15 m.
    np.testing.assert_allclose(range_m, gap_m, rtol=0.0, atol=1e-6)
    assert np.ptp(gap_m) > 1.0  # the obstacle really moved


def test_noise_free_range_is_minus_penetration_in_contact():
    # 20 N into a static obstacle: the gap ends near -0.2 m (penetration).
    config = SliderSceneConfig(obstacle_path=STATIC_OBSTACLE, robot_initial_position_m=2.4)
    range_m, valid, gap_m = _SensorRig(config, 0.0, 0.0, push_force_N=20.0).run(1.0)
    assert np.min(gap_m) < -0.1
    assert np.all(valid == 1.0)
    np.testing.assert_allclose(range_m, gap_m, rtol=0.0, atol=1e-6)


def test_noise_has_requested_std_zero_mean_and_is_white(noisy_rig):
    range_m, valid, gap_m = noisy_rig.run(10.0, seed=7)
    noise_m = (range_m - gap_m)[valid == 1.0]
    count = len(noise_m)
    assert count > 350  # ~400 of 501 samples survive p = 0.2
    # Sample std of n Gaussian draws has standard error sigma / sqrt(2 (n-1))
    # (~0.19 mm here) and the mean sigma / sqrt(n) (~0.26 mm): allow 4 of each.
    assert np.std(noise_m, ddof=1) == pytest.approx(
        NOISE_STD_M, abs=4.0 * NOISE_STD_M / math.sqrt(2.0 * (count - 1))
    )
    assert abs(np.mean(noise_m)) < 4.0 * NOISE_STD_M / math.sqrt(count)
    # A fresh draw every T_s: lag-1 autocorrelation within 4 / sqrt(n) of 0
    # (a held or repeated sample would give ~1).
    all_noise_m = range_m - gap_m
    consecutive = (valid[:-1] == 1.0) & (valid[1:] == 1.0)
    lag_one = np.corrcoef(all_noise_m[:-1][consecutive], all_noise_m[1:][consecutive])
    assert abs(lag_one[0, 1]) < 4.0 / math.sqrt(np.count_nonzero(consecutive))


def test_dropout_rate_and_invalid_samples_are_nan(noisy_rig):
    range_m, valid, _ = noisy_rig.run(10.0, seed=11)
    assert set(np.unique(valid)) == {0.0, 1.0}
    # Binomial: standard error sqrt(p (1 - p) / n) = 0.018 for n = 501; 4 of it.
    dropped_fraction = np.mean(valid == 0.0)
    assert dropped_fraction == pytest.approx(0.2, abs=4.0 * math.sqrt(0.16 / 501))
    assert np.all(np.isnan(range_m[valid == 0.0]))
    assert np.all(np.isfinite(range_m[valid == 1.0]))


def test_same_seed_same_samples_different_seed_different(noisy_rig):
    first = noisy_rig.run(2.0, seed=3)
    second = noisy_rig.run(2.0, seed=3)
    other = noisy_rig.run(2.0, seed=4)
    # NaN-aware exact equality: the whole run is a function of the seed.
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    valid_in_both = (first[1] == 1.0) & (other[1] == 1.0)
    assert np.count_nonzero(valid_in_both) > 50
    assert np.all(first[0][valid_in_both] != other[0][valid_in_both])
    assert not np.array_equal(first[1], other[1])


def test_gap_beyond_max_range_is_invalid():
    # Gap 2.5 - sin t - 0 spans [1.5, 3.5]; with a 2.5 m range the samples with
    # sin t < 0 (the second half of each period) are out of range.
    range_m, valid, gap_m = _SensorRig(SliderSceneConfig(), 0.0, 0.0, max_range_m=2.5).run(
        2.0 * math.pi
    )
    beyond = gap_m > 2.5 + 1e-9
    within = gap_m < 2.5 - 1e-9
    assert np.count_nonzero(beyond) > 50
    assert np.all(valid[beyond] == 0.0)
    assert np.all(np.isnan(range_m[beyond]))
    assert np.all(valid[within] == 1.0)
    np.testing.assert_allclose(range_m[within], gap_m[within], atol=1e-6)


def test_fixed_inputs_give_the_documented_measurement():
    rig = _SensorRig(SliderSceneConfig(), NOISE_STD_M, 0.2)
    context = rig.diagram.CreateDefaultContext()
    rig.scene.set_initial_state(context)
    sensor_context = rig.sensor.GetMyContextFromRoot(context)
    # The random sources are wired, so evaluate with their default samples
    # and check the law range = gap + sigma n against the source values.
    noise = rig.sensor.get_noise_input_port().Eval(sensor_context)[0]
    uniform = rig.sensor.get_dropout_input_port().Eval(sensor_context)[0]
    range_m = rig.sensor.get_range_output_port().Eval(sensor_context)[0]
    valid = rig.sensor.get_valid_output_port().Eval(sensor_context)[0]
    assert rig.sensor.true_gap_m(sensor_context) == pytest.approx(2.5, abs=1e-12)
    if uniform < 0.2:
        assert valid == 0.0 and math.isnan(range_m)
    else:
        assert valid == 1.0
        assert range_m == pytest.approx(2.5 + NOISE_STD_M * noise, abs=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"noise_std_m": -0.001}, "noise_std_m"),
        ({"noise_std_m": math.nan}, "noise_std_m"),
        ({"dropout_probability": 1.5}, "dropout_probability"),
        ({"dropout_probability": -0.1}, "dropout_probability"),
        ({"max_range_m": 0.0}, "max_range_m"),
        ({"max_range_m": math.nan}, "max_range_m"),
    ],
)
def test_sensor_parameter_validation(kwargs, message):
    builder = DiagramBuilder()
    scene = add_slider_scene(builder, SliderSceneConfig())
    with pytest.raises(ValueError, match=message):
        RangeSensor(scene.robot_geometry_id, scene.obstacle_geometry_id, **kwargs)


def test_sample_period_validation():
    builder = DiagramBuilder()
    scene = add_slider_scene(builder, SliderSceneConfig())
    with pytest.raises(ValueError, match="sample_period_s"):
        add_range_sensor(builder, scene, NOISE_STD_M, 0.0)


class _FailingQuery:
    """A QueryObject whose narrow phase fails as FCL's GJK did in a campaign."""

    def ComputeSignedDistancePairClosestPoints(self, robot_id, obstacle_id):
        raise RuntimeError("validateNearestFeatureOfPolytopeBeingEdge(): The origin is outside")


def test_a_failing_distance_query_is_a_missing_reading_not_a_crash():
    from msea_drake.systems import range_sensor

    pairs = ((0, "robot_a", "obstacle"), (1, "robot_b", "obstacle"))
    best, position = range_sensor._closest_of(_FailingQuery(), pairs)
    assert best is None and position == 0
    row = range_sensor._pair_row(_FailingQuery(), best, 0)
    assert len(row) == range_sensor.CLOSEST_PAIR_SIZE
    # A NaN gap is dropped by the measurement (valid = 0): the estimator's
    # fail-safe; a NaN geometry index makes the arm's projection use the TCP.
    assert all(math.isnan(value) for value in row)
