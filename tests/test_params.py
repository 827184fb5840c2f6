"""Tests of the parameter containers and their validation.

Modules under test: ``msea_drake.core.params``, ``msea_drake.core.validation``
(and the Remark 8 / eq. (11) parameter classes ``StageSwitchingParams`` and
``EstimatorParams``, whose validation uses the same helpers).
"""

import dataclasses
import math

import pytest

from msea_drake.core import validation
from msea_drake.core.controllers import max_stable_damping_N_s_per_m
from msea_drake.core.estimator import EstimatorParams
from msea_drake.core.fsm import StageSwitchingParams
from msea_drake.core.params import ImpedanceGains, MseaParams, RobotLimits, SeaLimits

PARAMETER_CLASSES = [
    RobotLimits,
    ImpedanceGains,
    SeaLimits,
    MseaParams,
    StageSwitchingParams,
    EstimatorParams,
]


def test_section_v_defaults():
    robot = RobotLimits()
    assert (robot.mass_kg, robot.max_force_N, robot.control_period_s) == (1.0, 100.0, 1e-3)
    assert robot.max_acceleration_m_per_s2 == 100.0  # a_m = F_m / m_R, eq. (8)
    # m_R / T_R, the damping clip the controllers apply per tick with m_u.
    assert max_stable_damping_N_s_per_m(robot.mass_kg, robot.control_period_s) == pytest.approx(
        1000.0
    )
    gains = ImpedanceGains()
    assert (gains.stiffness_N_per_m, gains.damping_N_s_per_m) == (100.0, 20.0)
    sea = SeaLimits()
    assert (sea.stiffness_N_per_m, sea.energy_limit_J, sea.power_limit_W) == (100.0, 3.0, 5.0)
    msea = MseaParams()
    assert msea.free_motion_stiffness_N_per_m == 400.0
    assert msea.contact_stiffness_N_per_m == 100.0
    assert (msea.max_energy_J, msea.safe_energy_J, msea.safe_power_W) == (10.0, 1.0, 0.5)
    assert msea.contact_speed_limit_m_per_s is None  # the paper: no speed limit
    assert msea.initial_tank_energy_J == 12.5  # H(0) = s(0)^2 / 2, s(0) = 5
    assert msea.tank_capacity_J == 12.5  # H_max defaults to H(0)
    assert MseaParams(max_tank_energy_J=20.0).tank_capacity_J == 20.0


def _float_fields(cls):
    """Names of the fields whose default is a float (or None for a float)."""
    defaults = cls()
    return [
        field.name
        for field in dataclasses.fields(cls)
        if field.init
        and (
            isinstance(getattr(defaults, field.name), float)
            or (getattr(defaults, field.name) is None and "float" in str(field.type))
        )
    ]


NON_FINITE_CASES = [
    (cls, name, bad)
    for cls in PARAMETER_CLASSES
    for name in _float_fields(cls)
    for bad in (math.nan, math.inf, -math.inf)
]


@pytest.mark.parametrize(
    "cls, name, bad",
    NON_FINITE_CASES,
    ids=[f"{c.__name__}.{n}={b}" for c, n, b in NON_FINITE_CASES],
)
def test_non_finite_parameter_is_refused(cls, name, bad):
    with pytest.raises(ValueError, match=name):
        cls(**{name: bad})


def test_every_float_field_is_covered():
    # Guards the enumeration above: a new float field is picked up.
    assert len(_float_fields(MseaParams)) == 15
    assert len(_float_fields(RobotLimits)) == 4


OUT_OF_RANGE = [
    # Non-positive mass, force, jerk, period.
    (RobotLimits, {"mass_kg": 0.0}, "mass_kg"),
    (RobotLimits, {"mass_kg": -1.0}, "mass_kg"),
    (RobotLimits, {"max_force_N": 0.0}, "max_force_N"),
    (RobotLimits, {"max_jerk_m_per_s3": -5.0}, "max_jerk_m_per_s3"),
    (RobotLimits, {"control_period_s": 0.0}, "control_period_s"),
    (RobotLimits, {"control_period_s": -1e-3}, "control_period_s"),
    (RobotLimits, {"control_period_s": 2.0}, "control_period_s"),
    # IC gains: negative.
    (ImpedanceGains, {"stiffness_N_per_m": -1.0}, "stiffness_N_per_m"),
    (ImpedanceGains, {"damping_N_s_per_m": -0.1}, "damping_N_s_per_m"),
    # SEA limits: non-positive.
    (SeaLimits, {"stiffness_N_per_m": 0.0}, "stiffness_N_per_m"),
    (SeaLimits, {"energy_limit_J": 0.0}, "energy_limit_J"),
    (SeaLimits, {"power_limit_W": -5.0}, "power_limit_W"),
    # MSEA.
    (MseaParams, {"free_motion_stiffness_N_per_m": 0.0}, "free_motion_stiffness_N_per_m"),
    (MseaParams, {"contact_stiffness_N_per_m": 0.0}, "contact_stiffness_N_per_m"),
    # k_0 > k_M.
    (MseaParams, {"contact_stiffness_N_per_m": 401.0}, "contact_stiffness_N_per_m"),
    (
        MseaParams,
        {"free_motion_stiffness_N_per_m": 50.0, "contact_stiffness_N_per_m": 100.0},
        "contact_stiffness_N_per_m",
    ),
    # E_SAFE >= E_max (the check is on E_max > E_SAFE, so E_max is named).
    (MseaParams, {"safe_energy_J": 10.0}, "max_energy_J"),
    (MseaParams, {"safe_energy_J": 10.0, "max_energy_J": 5.0}, "max_energy_J"),
    (MseaParams, {"safe_energy_J": 0.0}, "safe_energy_J"),
    (MseaParams, {"max_energy_J": -1.0}, "max_energy_J"),
    # P_SAFE <= 0.
    (MseaParams, {"safe_power_W": 0.0}, "safe_power_W"),
    (MseaParams, {"safe_power_W": -0.5}, "safe_power_W"),
    (MseaParams, {"damping_saturation_N_s_per_m": 0.0}, "damping_saturation_N_s_per_m"),
    (MseaParams, {"initial_tank_state": 0.0}, "initial_tank_state"),
    # eps in (0, H(0)).
    (MseaParams, {"min_tank_energy_J": 0.0}, "min_tank_energy_J"),
    (MseaParams, {"min_tank_energy_J": 12.5}, "min_tank_energy_J"),
    (MseaParams, {"max_tank_energy_J": 12.0}, "max_tank_energy_J"),
    (MseaParams, {"min_braking_time_s": -0.01}, "min_braking_time_s"),
    (MseaParams, {"stiffness_blend_time_s": -0.2}, "stiffness_blend_time_s"),
    (MseaParams, {"braking_plan_mode": "fast"}, "braking_plan_mode"),
    (MseaParams, {"stiffness_ramp_target": "k_M"}, "stiffness_ramp_target"),
    (MseaParams, {"switching": {"distance_margin_m": 0.1}}, "switching"),
    # Remark 8 thresholds.
    (StageSwitchingParams, {"distance_margin_m": 0.0}, "distance_margin_m"),
    (StageSwitchingParams, {"force_margin_N": -0.5}, "force_margin_N"),
    (StageSwitchingParams, {"min_dwell_s": -0.05}, "min_dwell_s"),
    # Eq. (11) window: l + 1 >= 2 samples, an integer.
    (EstimatorParams, {"window_size": 1}, "window_size"),
    (EstimatorParams, {"window_size": 0}, "window_size"),
    (EstimatorParams, {"window_size": -3}, "window_size"),
    (EstimatorParams, {"window_size": 2.5}, "window_size"),
    (EstimatorParams, {"window_size": math.nan}, "window_size"),
    (EstimatorParams, {"window_size": True}, "window_size"),
    (EstimatorParams, {"window_size": "5"}, "window_size"),
    (EstimatorParams, {"sample_period_s": 0.0}, "sample_period_s"),
    (EstimatorParams, {"perception_range_m": -1.5}, "perception_range_m"),
    (EstimatorParams, {"max_sample_age_s": 0.01}, "max_sample_age_s"),
]


@pytest.mark.parametrize(
    "cls, kwargs, name",
    OUT_OF_RANGE,
    ids=[f"{c.__name__}-{k}" for c, k, _ in OUT_OF_RANGE],
)
def test_out_of_range_parameter_is_refused(cls, kwargs, name):
    with pytest.raises(ValueError, match=name) as info:
        cls(**kwargs)
    # The message also gives the value (for numbers) and what is allowed.
    message = str(info.value)
    value = kwargs.get(name)
    if isinstance(value, float) and math.isfinite(value):
        assert repr(value) in message
    assert "must" in message


@pytest.mark.parametrize(
    "kwargs",
    [
        {"contact_stiffness_N_per_m": 400.0},  # k_0 = k_M is allowed
        {"safe_energy_J": 9.999},
        {"min_tank_energy_J": 12.499},
        {"max_tank_energy_J": 12.5},
        {"min_braking_time_s": 0.0, "stiffness_blend_time_s": 0.0},
        {"braking_plan_mode": "literal", "stiffness_ramp_target": "contact_stiffness"},
    ],
)
def test_boundary_values_are_accepted(kwargs):
    params = MseaParams(**kwargs)
    for name, value in kwargs.items():
        assert getattr(params, name) == value, name


@pytest.mark.parametrize(
    "kwargs",
    [
        {"contact_stiffness_N_per_m": 400.001},  # k_0 > k_M
        {"safe_energy_J": 10.0},  # E_SAFE = E_max
        {"min_tank_energy_J": 12.5},  # eps = H(0)
        {"max_tank_energy_J": 12.499},  # H_max < H(0)
        {"min_braking_time_s": -1e-9},
    ],
)
def test_values_just_past_the_boundaries_are_refused(kwargs):
    # The other side of each accepted boundary above: the check is real.
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        MseaParams(**kwargs)


def test_window_size_two_is_accepted():
    assert EstimatorParams(window_size=2).window_size == 2
    assert EstimatorParams(window_size=4.0).window_size == 4  # integral float


# ---------------------------------------------------------------- Remark 5


def test_remark_5_accepts_a_slow_reference():
    # Section V: max |xdot_V| = 2 m/s, 1/2 m v^2 = 2 J < E_max = 10 J; and
    # just below the limit sqrt(2 E_max / m) = sqrt(20) m/s (the refusal at
    # exactly that speed is tested below, so this is the boundary's other
    # side). A check that refused every speed would fail here.
    params = MseaParams()
    for speed in (2.0, -2.0, 0.0, math.nextafter(math.sqrt(20.0), 0.0)):
        assert params.check_reference_speed(1.0, speed) is None, speed
    # The limit scales with the mass: 2 kg at sqrt(10) - ulp m/s passes.
    assert params.check_reference_speed(2.0, math.nextafter(math.sqrt(10.0), 0.0)) is None


@pytest.mark.parametrize("speed", [math.sqrt(20.0), 5.0, -5.0])
def test_remark_5_refuses_a_fast_reference(speed):
    # 1/2 m v^2 >= E_max = 10 J (sqrt(20) m/s is exactly on the limit).
    with pytest.raises(ValueError, match="max_energy_J") as info:
        MseaParams().check_reference_speed(1.0, speed)
    assert "Remark 5" in str(info.value)


@pytest.mark.parametrize("speed", [math.nan, math.inf, -math.inf])
def test_remark_5_refuses_a_non_finite_speed(speed):
    with pytest.raises(ValueError, match="max_reference_speed_m_per_s"):
        MseaParams().check_reference_speed(1.0, speed)


@pytest.mark.parametrize("mass", [math.nan, -1.0, 0.0])
def test_remark_5_refuses_a_bad_mass(mass):
    # Regression: mass_kg was not validated, so with a NaN or non-positive
    # mass the kinetic energy was NaN or <= 0 and the check passed silently
    # (kinetic_J >= max_energy_J is False).
    with pytest.raises(ValueError, match="mass_kg"):
        MseaParams().check_reference_speed(mass, 10.0)


# ---------------------------------------------------------------- helpers


def test_validation_helpers():
    assert validation.require_finite("x", 3) == 3.0
    assert isinstance(validation.require_finite("x", 3), float)
    assert validation.require_positive("x", 1e-300) == 1e-300
    assert validation.require_non_negative("x", 0.0) == 0.0
    assert validation.require_in_range("x", 1.0, 0.0, 1.0) == 1.0
    assert validation.require_int_at_least("n", 3.0, 2) == 3
    assert validation.require_choice("c", "a", ("a", "b")) == "a"


@pytest.mark.parametrize(
    "call, fragment",
    [
        (lambda: validation.require_finite("x_m", math.nan), "x_m = nan"),
        (lambda: validation.require_positive("x_m", 0.0), "must be > 0"),
        (lambda: validation.require_non_negative("x_m", -1e-12), "must be >= 0"),
        (
            lambda: validation.require_in_range("x_m", 0.0, 0.0, 1.0, low_inclusive=False),
            "(0.0, 1.0]",
        ),
        (
            lambda: validation.require_in_range("x_m", 1.0, 0.0, 1.0, high_inclusive=False),
            "[0.0, 1.0)",
        ),
        (lambda: validation.require_int_at_least("n", 1, 2), "must be >= 2"),
        (lambda: validation.require_int_at_least("n", False, 0), "integer"),
        (lambda: validation.require_choice("mode", "x", ("a", "b")), "('a', 'b')"),
    ],
)
def test_validation_helper_messages(call, fragment):
    with pytest.raises(ValueError) as info:
        call()
    assert fragment in str(info.value)
