"""A person who pushes: the Stage III yield law and the energy books (msea_drake.core.push).

No Drake: MSEA's Stage III drives a 1-DOF point mass along u integrated as
Drake's discrete plant does (semi-implicit Euler at T_R = 1 ms: v += (F_C +
F_H) / m T_R, then x += v T_R), with the person's force F_H <= 0 (a person
can only push the robot away, along -u) drawn by hypothesis. The works are
exact for this plant: W = F_held (x_k - x_k-1).
"""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msea_drake.core import push
from msea_drake.core.controllers import YIELD_OFFSET_FIELD, MseaController, slider_input
from msea_drake.core.fsm import Stage
from msea_drake.core.params import MseaParams, RobotLimits

PERIOD_S = 1e-3
#: The arm scenario's Stage III values (msea_drake/scenarios/arm.yaml).
ARM_MSEA = MseaParams(
    free_motion_stiffness_N_per_m=6000.0,
    contact_stiffness_N_per_m=1000.0,
    safe_energy_J=0.2,
    safe_power_W=0.5,
    damping_saturation_N_s_per_m=400.0,
    initial_tank_state=2.0,
    min_tank_energy_J=0.05,
)
#: Discrete-time slack of the energy bound. Eq. (20) holds exactly at each
#: tick; what can exceed it is the work of the force held over one period
#: beyond the tick's own state: the spring's k e' v T_R against its energy
#: k e'^2 / 2 gives at most k (v T_R)^2 / 2 <= 1000 N/m (2 m/s 1 ms)^2 / 2 =
#: 2 mJ, and the same for a damping force whose velocity reverses within the
#: period. 1 % of E_SAFE = 2 mJ on the arm's values.
ENERGY_SLACK = 0.01


@dataclasses.dataclass
class Run:
    """One closed-loop Stage III run, per tick."""

    force_N: np.ndarray
    person_force_N: np.ndarray
    position_m: np.ndarray
    velocity_m_per_s: np.ndarray
    energy_J: np.ndarray
    mass_kg: float

    @property
    def books(self) -> push.PushBooks:
        person = push.held_work_steps_J(self.person_force_N, self.position_m)
        control = push.held_work_steps_J(self.force_N, self.position_m)
        kinetic = 0.5 * self.mass_kg * self.velocity_m_per_s**2
        return push.push_energy_books(self.energy_J, kinetic, person, control)


def simulate_stage3(
    params: MseaParams,
    mass_kg: float,
    person,
    *,
    ticks: int | None = None,
    initial_error_m: float = 0.0,
    initial_velocity_m_per_s: float = 0.0,
    reference_speed_m_per_s: float = 0.0,
) -> Run:
    """MSEA held in Stage III on a point mass pushed by the person (module doc).

    ``person`` is either the list of forces F_H,k (N) or an object whose
    ``force_on_robot_N(tick, position_m)`` gives it (then ``ticks`` long).
    """
    robot = RobotLimits(mass_kg=mass_kg, max_force_N=200.0 * mass_kg)
    controller = MseaController(robot, params)
    state = controller.initial_state()
    position, velocity = 0.0, initial_velocity_m_per_s
    count = len(person) if ticks is None else ticks
    person_force_N = np.zeros(count)
    columns = {name: np.zeros(count) for name in ("force", "position", "velocity", "energy")}
    for tick in range(count):
        time_s = tick * PERIOD_S
        reference = initial_error_m + reference_speed_m_per_s * time_s
        state, out = controller.step(
            state,
            slider_input(robot, time_s, position, velocity, reference, int(Stage.AT_CONTACT)),
        )
        for name, value in zip(
            columns, (out.force_N, position, velocity, out.total_energy_J), strict=True
        ):
            columns[name][tick] = value
        person_force_N[tick] = (
            person[tick] if ticks is None else person.force_on_robot_N(tick, position)
        )
        velocity += PERIOD_S * (out.force_N + person_force_N[tick]) / mass_kg
        position += PERIOD_S * velocity
    return Run(
        columns["force"],
        person_force_N,
        columns["position"],
        columns["velocity"],
        columns["energy"],
        mass_kg,
    )


# A person's push: segments of constant force (N, <= 0: away from the
# person along -u), each held for some ticks; zero is no contact.
pushes = st.lists(
    st.tuples(st.integers(1, 150), st.floats(-150.0, 0.0)), min_size=1, max_size=8
).map(lambda segments: [force for ticks, force in segments for _ in range(ticks)])


@settings(max_examples=60, deadline=None)
@given(
    profile=pushes,
    mass_kg=st.floats(0.5, 5.0),
    response=st.sampled_from(("paper", "yield")),
    initial_error_m=st.floats(-0.02, 0.02),
    initial_velocity_m_per_s=st.floats(-0.3, 0.3),
    reference_speed_m_per_s=st.floats(-0.05, 0.05),
)
def test_the_control_never_adds_more_than_e_safe_whatever_the_person_does(
    profile,
    mass_kg,
    response,
    initial_error_m,
    initial_velocity_m_per_s,
    reference_speed_m_per_s,
):
    params = dataclasses.replace(ARM_MSEA, push_response=response)
    run = simulate_stage3(
        params,
        mass_kg,
        profile + [0.0] * 300,  # the push, then the release
        initial_error_m=initial_error_m,
        initial_velocity_m_per_s=initial_velocity_m_per_s,
        reference_speed_m_per_s=reference_speed_m_per_s,
    )
    books = run.books
    # The robot's share never exceeds E_SAFE, beyond what it held at the
    # start (eq. 20 bounds that too when the start is within E_SAFE).
    start_J = max(run.energy_J[0], params.safe_energy_J)
    assert books.robot_energy_J.max() <= start_J * (1.0 + ENERGY_SLACK)
    assert np.all(books.person_energy_J >= 0.0)
    assert np.all(books.person_energy_J <= 0.5 * mass_kg * run.velocity_m_per_s**2 + 1e-12)


@settings(max_examples=60, deadline=None)
@given(profile=pushes, mass_kg=st.floats(0.5, 5.0), initial_error_m=st.floats(-0.05, 0.05))
def test_the_yield_law_never_presses_on_the_person_harder_than_its_bound(
    profile, mass_kg, initial_error_m
):
    params = dataclasses.replace(ARM_MSEA, push_response="yield")
    run = simulate_stage3(params, mass_kg, profile + [0.0] * 100, initial_error_m=initial_error_m)
    bound_N = push.yield_force_limit_N(
        params.contact_stiffness_N_per_m, params.safe_energy_J
    )  # 20 N on the arm
    assert run.force_N.max() <= bound_N * (1.0 + 1e-12)


class Hand:
    """A person's hand (0.6 kg) held on its path by a PD, touching the robot.

    Along u (the robot at x, the hand's surface at h > x is clear of it):
    the path goes ``depth_m`` into the robot's side and back over
    ``push_s`` (a half sine: peak speed pi depth / push_s), then retracts
    at 0.3 m/s; the hold is 5000 N/m, critically damped, as in
    ``arm_push.yaml``; the contact is a one-sided 2e4 N/m spring. Its
    force on the robot is F_H = -k_c max(x - h, 0) <= 0.
    """

    mass_kg = 0.6
    hold_N_per_m = 5000.0
    contact_N_per_m = 2e4

    def __init__(self, depth_m: float = 0.08, push_s: float = 0.4):
        self.depth_m, self.push_s = depth_m, push_s
        self.position_m, self.velocity_m_per_s = 0.0, 0.0

    def path(self, time_s: float) -> tuple[float, float]:
        if time_s < self.push_s:
            rate = math.pi / self.push_s
            return (
                -self.depth_m * math.sin(rate * time_s),
                -self.depth_m * rate * math.cos(rate * time_s),
            )
        return 0.3 * (time_s - self.push_s), 0.3

    def force_on_robot_N(self, tick: int, robot_position_m: float) -> float:
        """Steps the hand over one period; returns the contact force on the robot."""
        target, speed = self.path(tick * PERIOD_S)
        contact_N = self.contact_N_per_m * max(robot_position_m - self.position_m, 0.0)
        damping = 2.0 * math.sqrt(self.hold_N_per_m * self.mass_kg)
        hold_N = self.hold_N_per_m * (target - self.position_m) + damping * (
            speed - self.velocity_m_per_s
        )
        self.velocity_m_per_s += PERIOD_S * (hold_N + contact_N) / self.mass_kg
        self.position_m += PERIOD_S * self.velocity_m_per_s
        return -contact_N


def test_the_yield_law_presses_less_and_stops_where_the_person_left_it():
    """A robot at rest on its reference, pushed 8 cm at up to 0.63 m/s by a held hand.

    The printed Stage III damps the retreat with 2 sqrt(m k) v (up to 44 N
    here, against the person); once the push has carried the kinetic energy
    above E_SAFE, eq. (20) switches the spring off and with it that damping,
    and the robot coasts away (0.9 m/s, 0.88 m in 1 s: the damping floor of
    the switch has decayed). The yield law presses with at most
    F_Y = sqrt(2 k_0 E_SAFE) = 20 N, damps the retreat at k_0, and comes to
    rest where the hand left it, with nothing stored to spring back with.
    """
    mass_kg, ticks = 1.5, 1000
    bound_N = push.yield_force_limit_N(1000.0, 0.2)
    runs = {
        response: simulate_stage3(
            dataclasses.replace(ARM_MSEA, push_response=response), mass_kg, Hand(), ticks=ticks
        )
        for response in ("paper", "yield")
    }
    paper, yielded = runs["paper"], runs["yield"]
    assert paper.force_N.max() > 1.5 * bound_N
    assert yielded.force_N.max() <= bound_N * (1.0 + 1e-12)
    assert paper.position_m[-1] < -0.5  # lost: coasting away
    # The yield law's robot: back no more than the push's depth (+1 cm), no
    # motion toward the person once the hand turns back, at rest at the end.
    depth_m = Hand().depth_m
    assert yielded.position_m.min() >= -depth_m - 0.01
    turn = round(0.5 * Hand().push_s / PERIOD_S)
    assert yielded.velocity_m_per_s[turn:].max() < 0.02
    assert abs(yielded.velocity_m_per_s[-1]) < 1e-3
    for run in runs.values():
        assert run.books.robot_energy_J.max() <= 0.2 * (1.0 + ENERGY_SLACK)
        assert run.books.person_work_J[-1] > 0.0


def test_the_books_balance_exactly_on_the_point_mass():
    """dK = dW_C + dW_H - m a^2 T_R^2 / 2 per tick (semi-implicit Euler's own loss)."""
    run = simulate_stage3(
        dataclasses.replace(ARM_MSEA, push_response="yield"), 1.5, Hand(), ticks=1000
    )
    kinetic = push.kinetic_energy_steps_J(np.full(run.force_N.size, 1.5), run.velocity_m_per_s)
    control = push.held_work_steps_J(run.force_N, run.position_m)
    person = push.held_work_steps_J(run.person_force_N, run.position_m)
    acceleration = np.diff(run.velocity_m_per_s) / PERIOD_S
    loss = np.concatenate(([0.0], 0.5 * 1.5 * (acceleration * PERIOD_S) ** 2))
    assert np.allclose(kinetic, control + person - loss, atol=1e-12)
    stage3 = np.ones(run.force_N.size, dtype=bool)
    # The books' residual is exactly that loss (it only accumulates), and
    # below 1 % of the person's work even with the touch's 43 m/s^2 jolt.
    residual = push.books_residual_J(kinetic, control, person, stage3)
    assert residual == pytest.approx(loss.sum(), rel=1e-9)
    assert residual <= 0.01 * person.sum()


def test_the_ratchet_takes_up_only_the_retreat_while_the_spring_presses():
    # Retreat of 1 cm with 3 cm of elongation: all of it taken up.
    assert push.ratchet_offset_m(0.0, 0.03, -0.01) == pytest.approx(0.01)
    # Toward the person, or a spring that pulls away: nothing.
    assert push.ratchet_offset_m(0.01, 0.03, +0.01) == 0.01
    assert push.ratchet_offset_m(0.0, -0.02, -0.01) == 0.0
    # Never an anchor behind the robot, never a negative offset.
    assert push.ratchet_offset_m(0.05, 0.02, -0.01) == pytest.approx(0.02)
    assert push.ratchet_offset_m(0.0, 0.005, -0.01) == pytest.approx(0.005)
    # Non-finite inputs: the safe side (no offset without a known error).
    assert push.ratchet_offset_m(0.01, math.nan, -0.01) == 0.0
    assert push.ratchet_offset_m(math.nan, 0.03, math.nan) == 0.0


@given(
    offset_m=st.floats(0.0, 0.5),
    error_m=st.floats(-0.5, 0.5),
    displacement_m=st.floats(-0.05, 0.05),
)
def test_the_ratchet_offset_stays_between_zero_and_the_error(offset_m, error_m, displacement_m):
    new = push.ratchet_offset_m(offset_m, error_m, displacement_m)
    assert 0.0 <= new <= max(error_m, 0.0)
    # The spring's elongation toward the person never grows by a retreat.
    if displacement_m < 0.0 and error_m - offset_m > 0.0:
        assert error_m - new <= max(error_m - offset_m, 0.0) + 1e-15


def test_a_bad_push_response_is_refused_by_name():
    with pytest.raises(ValueError, match="push_response"):
        MseaParams(push_response="shove")
    with pytest.raises(ValueError, match="push_memory_s"):
        MseaParams(push_memory_s=-1.0)


def _offset_after_flicker(memory_s: float, gap_ticks: int) -> tuple[float, float]:
    """delta before and after a III -> II -> III flicker while being pushed back."""
    params = dataclasses.replace(ARM_MSEA, push_response="yield", push_memory_s=memory_s)
    robot = RobotLimits(mass_kg=1.5, max_force_N=300.0)
    controller = MseaController(robot, params)
    state = controller.initial_state()
    position, tick = 0.0, 0
    stages = [Stage.AT_CONTACT] * 50 + [Stage.COLLISION_EXPECTED] * gap_ticks
    stages += [Stage.AT_CONTACT]
    for stage in stages:
        # Pushed back at 0.3 m/s, the reference still at 0.
        state, _ = controller.step(
            state, slider_input(robot, tick * PERIOD_S, position, -0.3, 0.0, int(stage))
        )
        if tick == 49:
            before = getattr(state, YIELD_OFFSET_FIELD)
        position -= 0.3 * PERIOD_S
        tick += 1
    return before, getattr(state, YIELD_OFFSET_FIELD)


def test_a_flickering_contact_goes_on_yielding_and_a_new_one_starts_afresh():
    before, after = _offset_after_flicker(memory_s=0.2, gap_ticks=20)
    # 49 retreats of 0.3 mm taken up (the first tick has no last position),
    # then the 21 over the Stage II gap and the re-entry at once.
    assert before == pytest.approx(49 * 0.3e-3)
    assert after == pytest.approx(70 * 0.3e-3)
    _, reset = _offset_after_flicker(memory_s=0.2, gap_ticks=300)
    assert reset == pytest.approx(0.3e-3)  # only this tick's retreat
    _, no_memory = _offset_after_flicker(memory_s=0.0, gap_ticks=20)
    assert no_memory == pytest.approx(0.3e-3)
