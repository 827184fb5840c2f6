"""MSEA's neighbour guard on the arm (msea_drake.core.neighbour_guard).

- The pure law: F >= 0, bounded by F_m,u, zero outside the range and at or
  below the allowed speed, finite for any float (Hypothesis).
- The ArmTaskController: in Stages II and III, a fast approach towards an
  obstacle that is not the critical one gets a torque that opposes it
  (negative power) and is reported on ``task_telemetry``; none in Stage I
  and none towards the critical obstacle itself.
- The mechanism it was built for, closed loop (UR5, seed 5, docs/arm.md's
  measurement): with the guard off, the hand is touched at 0.28 m/s from
  Stage III 60 ms after the forearm; with it on the touch is slower by at
  least a third and the guard is seen acting.
- The press limit: on a touching part that is not the critical one the
  command's press is capped at eq. (20)'s bound; the change is a torque
  along that part's J_u^T that only removes press, and none where the part
  does not touch, is critical, or the press is below the limit. Closed
  loop, the search's clamp trial (two parts touching) stays within the
  quasi-static limit.
"""

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from msea_drake.controllers.registry import press_limits_N
from msea_drake.core.fsm import Stage
from msea_drake.core.neighbour_guard import (
    NeighbourGuardParams,
    allowed_approach_speed_m_per_s,
    neighbour_guard_force_N,
    press_excess_N,
    press_limit_N,
)
from msea_drake.scenes.arm.diagram import build_arm_diagram
from msea_drake.scenes.arm.job import run_arm
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.systems.arm_task_controller import TASK_TELEMETRY_FIELDS
from msea_drake.systems.range_sensor import CLOSEST_PAIR_FIELDS, CLOSEST_PAIR_SIZE
from msea_drake.systems.stage_fsm import DECISION_FIELDS

PARAMS = NeighbourGuardParams()
_any_float = st.floats(allow_nan=True, allow_infinity=True)


@given(gap=_any_float, speed=_any_float, mass=_any_float, max_force=_any_float)
def test_guard_force_is_finite_non_negative_and_bounded(gap, speed, mass, max_force):
    force = neighbour_guard_force_N(gap, speed, mass, max_force, PARAMS)
    assert math.isfinite(force)
    assert force >= 0.0
    if max_force >= 0.0:
        assert force <= max_force


@given(
    gap=st.floats(-0.01, 0.2),
    speed=st.floats(-2.0, 2.0),
    mass=st.floats(0.1, 20.0),
)
def test_guard_acts_only_on_an_excess_approach_within_range(gap, speed, mass):
    force = neighbour_guard_force_N(gap, speed, mass, 1e3, PARAMS)
    allowed = allowed_approach_speed_m_per_s(gap, PARAMS)
    if gap >= PARAMS.range_m or speed <= allowed:
        assert force == 0.0
    else:
        # A damper on the excess: m (v - v_allow) / t_response.
        expected = min(mass * (speed - allowed) / PARAMS.response_time_s, 1e3)
        assert force == pytest.approx(expected, rel=1e-12)
        # Faster is never guarded less.
        assert neighbour_guard_force_N(gap, speed + 0.1, mass, 1e3, PARAMS) >= force


def test_allowed_speed_is_the_touch_speed_at_contact_and_grows_with_the_gap():
    assert allowed_approach_speed_m_per_s(-0.003, PARAMS) == PARAMS.touch_speed_m_per_s
    assert allowed_approach_speed_m_per_s(0.01, PARAMS) == pytest.approx(0.15)
    assert allowed_approach_speed_m_per_s(0.1, PARAMS) == pytest.approx(1.05)


def test_nan_gap_gets_no_guard():
    assert neighbour_guard_force_N(math.nan, 1.0, 3.0, 100.0, PARAMS) == 0.0


@pytest.mark.parametrize(
    ("key", "value", "allowed"),
    [
        ("range_m", -0.1, "[0.0, 1.0]"),
        ("touch_speed_m_per_s", 3.0, "[0.0, 2.0]"),
        ("approach_time_s", 0.0, "(0.0, 10.0]"),
        ("response_time_s", math.nan, "finite"),
        ("touch_gap_m", 0.1, "[0.0, 0.05]"),
    ],
)
def test_bad_parameters_are_refused_by_name(key, value, allowed):
    with pytest.raises(ValueError, match=key) as error:
        NeighbourGuardParams(**{key: value})
    assert allowed in str(error.value)


def test_bad_enabled_is_refused():
    with pytest.raises(ValueError, match="enabled"):
        NeighbourGuardParams(enabled="yes")
    with pytest.raises(ValueError, match="limit_press"):
        NeighbourGuardParams(limit_press=1)


@given(gap=_any_float, press=_any_float, limit=st.floats(0.0, 1e3))
def test_press_excess_is_finite_non_negative_and_only_for_a_touching_part(gap, press, limit):
    excess = press_excess_N(gap, press, limit, PARAMS)
    assert math.isfinite(excess) and excess >= 0.0
    if not gap <= PARAMS.touch_gap_m:
        assert excess == 0.0
    if excess > 0.0:
        assert excess == press - limit
    off = NeighbourGuardParams(limit_press=False)
    assert press_excess_N(gap, press, limit, off) == 0.0


def test_the_press_limit_is_eq20s_steady_bound_and_the_keep_out_parts_own():
    scenario = load_arm_scenario("arm_whole_body.yaml")
    built = build_arm_diagram(scenario, "MSEA")
    stack = scenario.stack_config(body_regions=built.scene.ports.body_regions)
    limits = press_limits_N(stack)
    msea = scenario.msea
    names = [region.name if region else None for region in stack.body_regions]
    assert len(limits) == len(names) == built.scene.task.num_obstacles
    for name, limit in zip(names, limits, strict=True):
        energy = msea.keep_out_energy_J if name in msea.keep_out_regions else msea.safe_energy_J
        assert limit == press_limit_N(msea.contact_stiffness_N_per_m, energy)
    assert press_limit_N(1000.0, 0.2) == pytest.approx(20.0)  # sqrt(2 k_0 E_SAFE)
    assert min(limits) < 2.0  # a keep-out part: sqrt(2 x 1000 x 0.001) = 1.4 N


def test_response_faster_than_a_tick_is_refused_at_construction():
    scenario = load_arm_scenario().with_values(
        {"task.neighbour_guard.response_time_s": 0.0005}
    )  # half the 1 ms period
    with pytest.raises(ValueError, match=r"neighbour_guard\.response_time_s"):
        build_arm_diagram(scenario, "MSEA")


_STAGE = DECISION_FIELDS.index("stage")
_CRITICAL = DECISION_FIELDS.index("critical_obstacle")
_GAP = CLOSEST_PAIR_FIELDS.index("gap_m")
_GUARD_FORCE = TASK_TELEMETRY_FIELDS.index("neighbour_guard_force_N")


@pytest.fixture(scope="module")
def task_at_home():
    """MSEA's ArmTaskController on the shipped Panda, with its initial inputs."""
    built = build_arm_diagram(load_arm_scenario(), "MSEA")
    root = built.diagram.CreateDefaultContext()
    built.scene.set_initial_state(root)
    task = built.scene.task
    nominal = {
        task.get_input_port(i).get_name(): task.get_input_port(i)
        .Eval(task.GetMyContextFromRoot(root))
        .copy()
        for i in range(task.num_input_ports())
    }
    return task, nominal


def _evaluate(task, nominal, *, stage, critical, gaps, velocity, axis_force_N=0.0):
    context = task.CreateDefaultContext()
    values = dict(nominal)
    count = task.num_obstacles
    pairs = values["closest_pairs"].reshape(count, CLOSEST_PAIR_SIZE).copy()
    pairs[:, _GAP] = gaps
    values["closest_pairs"] = pairs.ravel()
    state = values["robot_state"].copy()
    n = state.size // 2
    state[n:] = velocity
    values["robot_state"] = state
    decision = values["decision"].copy()
    decision[_STAGE] = float(stage)
    decision[_CRITICAL] = float(critical)
    values["decision"] = decision
    values["axis_force_N"] = np.array([axis_force_N])
    values["applied_axis_force_N"] = np.array([axis_force_N])
    for name, value in values.items():
        task.GetInputPort(name).FixValue(context, value)
    axes = task.GetOutputPort("contact_axes").Eval(context).reshape(count, -1)
    torque = task.GetOutputPort("actuation").Eval(context).copy()
    telemetry = task.GetOutputPort("task_telemetry").Eval(context)
    return axes, torque, telemetry[_GUARD_FORCE]


def test_guard_opposes_a_fast_approach_to_the_other_obstacle(task_at_home):
    task, nominal = task_at_home
    assert task.num_obstacles == 2  # the hand (0) and the forearm (1)
    n = nominal["robot_state"].size // 2
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(60):
        velocity = 0.3 * rng.normal(size=n)
        # Approach speed towards the forearm (1) at this velocity.
        axes, _, _ = _evaluate(
            task, nominal, stage=Stage.FREE_MOTION, critical=0, gaps=[0.05, 0.01], velocity=velocity
        )
        approach = axes[1, 3]
        if abs(approach) < 0.2:
            continue
        velocity = velocity * np.sign(approach)  # now towards the forearm, > 0.2 m/s
        args = dict(critical=0, gaps=[0.05, 0.01], velocity=velocity)
        _, free_torque, free_force = _evaluate(task, nominal, stage=Stage.FREE_MOTION, **args)
        _, braking_torque, braking_force = _evaluate(
            task, nominal, stage=Stage.COLLISION_EXPECTED, **args
        )
        # Stage I: no guard (the paper's free motion); Stage II: the guard.
        assert free_force == 0.0
        assert braking_force > 0.0
        # Its torque only removes energy: power v . delta tau < 0.
        assert float(velocity @ (braking_torque - free_torque)) < 0.0
        # Towards the critical obstacle itself there is no guard: the law acts there.
        _, _, own_force = _evaluate(
            task,
            nominal,
            stage=Stage.COLLISION_EXPECTED,
            critical=1,
            gaps=[0.5, 0.01],
            velocity=velocity,
        )
        assert own_force == 0.0
        checked += 1
    assert checked >= 5


@pytest.fixture(scope="module")
def task_without_press_limit():
    scenario = load_arm_scenario().with_values({"task.neighbour_guard.limit_press": False})
    built = build_arm_diagram(scenario, "MSEA")
    root = built.diagram.CreateDefaultContext()
    built.scene.set_initial_state(root)
    task = built.scene.task
    context = task.GetMyContextFromRoot(root)
    nominal = {
        task.get_input_port(i).get_name(): task.get_input_port(i).Eval(context).copy()
        for i in range(task.num_input_ports())
    }
    return task, nominal


def test_the_press_limit_only_removes_press_on_a_touching_neighbour(
    task_at_home, task_without_press_limit
):
    """Hand (0) critical in Stage III, F_u 200 N toward it; the forearm (1) touches.

    The law's force presses the forearm through the arm's coupling; capped,
    the torque changes by -e J_u,1^T with e > 0: for any velocity v the
    change's power is -e times v's approach speed toward the forearm, the
    same e for every v.
    """
    task, nominal = task_at_home
    free, free_nominal = task_without_press_limit
    n = nominal["robot_state"].size // 2
    touching = dict(stage=Stage.AT_CONTACT, critical=0, gaps=[0.0, -0.001])
    zero = np.zeros(n)
    _, capped, _ = _evaluate(task, nominal, velocity=zero, axis_force_N=200.0, **touching)
    _, uncapped, _ = _evaluate(free, free_nominal, velocity=zero, axis_force_N=200.0, **touching)
    change = capped - uncapped
    rng = np.random.default_rng(3)
    excesses = []
    for _ in range(5):
        velocity = rng.normal(size=n)
        axes, _, _ = _evaluate(task, nominal, velocity=velocity, **touching)
        excesses.append(-float(velocity @ change) / axes[1, 3])  # axes[1, 3]: J_u,1 v
    assert excesses[0] > 1.0  # newtons of press removed
    np.testing.assert_allclose(excesses, excesses[0], rtol=1e-9)
    # No cap: pulling away, the part not touching, the part critical, Stage I.
    for args in (
        dict(axis_force_N=-200.0, **touching),
        dict(axis_force_N=200.0, stage=Stage.AT_CONTACT, critical=0, gaps=[0.0, 0.01]),
        dict(axis_force_N=200.0, stage=Stage.AT_CONTACT, critical=1, gaps=[0.05, -0.001]),
        dict(axis_force_N=200.0, stage=Stage.FREE_MOTION, critical=0, gaps=[0.0, -0.001]),
    ):
        _, capped, _ = _evaluate(task, nominal, velocity=zero, **args)
        _, uncapped, _ = _evaluate(free, free_nominal, velocity=zero, **args)
        np.testing.assert_array_equal(capped, uncapped)


@pytest.mark.slow
def test_the_clamp_trials_two_touching_parts_stay_within_the_quasi_static_limit(tmp_path):
    """The clamp search's worst trial (docs/falsify/clamp_peak_over_limit.yaml).

    The hand and the forearm touch at once and the critical part alternates
    between them: with the press limit off the hand carried 140.3 N against
    the quasi-static limit of 140 N (1.002, after the stale-estimate fix;
    1.209 before it), with it 120.5 N (0.86).
    """
    path = Path(__file__).resolve().parents[1] / "docs" / "falsify" / "clamp_peak_over_limit.yaml"
    summary = run_arm(
        load_arm_scenario(path),
        tmp_path,
        controllers=("IC", "MSEA"),
        replay=False,
        figures=False,
        printer=lambda *_: None,
    ).summary
    assert summary["claims"]["msea_peak_force_over_quasi_static_limit"] <= 0.95
    assert summary["claims"]["ic_peak_force_over_quasi_static_limit"] > 1.2  # it still clamps


def _hand_touches_from_stage3(guard_enabled: bool):
    # Without arm.yaml's contact speed limit (docs/interpretation.md): it
    # also slows this touch (to 0.275 x IC's over the UR5's seeds), and the
    # guard's own mechanism is what is tested here.
    scenario = load_arm_scenario("arm_ur5.yaml").with_values(
        {
            "seed": 5,
            "duration_s": 3.5,
            "task.neighbour_guard.enabled": guard_enabled,
            "msea.contact_speed_limit_m_per_s": None,
        }
    )
    with tempfile.TemporaryDirectory() as out:
        summary = run_arm(
            scenario,
            Path(out),
            controllers=("MSEA",),
            replay=False,
            figures=False,
            printer=lambda *_: None,
        ).summary
    msea = summary["controllers"]["MSEA"]
    touches = [
        contact
        for contact in msea["contacts"]
        if contact["obstacle"] == "human_hand" and contact["stage_at_touch"] == "III"
    ]
    return msea, touches


@pytest.mark.slow
def test_guard_slows_the_hand_touch_that_follows_the_forearm_ur5_seed5():
    unguarded, touches_off = _hand_touches_from_stage3(False)
    guarded, _ = _hand_touches_from_stage3(True)
    assert unguarded["neighbour_guard_time_s"] == 0.0
    assert guarded["neighbour_guard_time_s"] > 0.0
    # The measured mechanism (module doc): a Stage III hand touch at ~0.28 m/s.
    assert touches_off, unguarded["contacts"]
    fastest_off = max(contact["closing_speed_m_per_s"] for contact in touches_off)
    assert fastest_off > 0.25
    fastest_on = max(
        (contact["closing_speed_m_per_s"] for contact in guarded["contacts"]), default=0.0
    )
    assert fastest_on < (2.0 / 3.0) * fastest_off
