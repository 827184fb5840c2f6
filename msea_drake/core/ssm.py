"""Speed and separation monitoring (SSM): the allowed robot speed and a speed governor.

The SSM baseline of ISO/TS 15066 (clause 5.5.4) keeps the separation distance
D between robot and human at or above the protective separation distance
S_p(v_r) of :func:`msea_drake.core.iso15066.protective_separation_distance_m`.
With the constant-speed, constant-deceleration closed form

    S_p(v) = v^2 / (2 a) + (T_r + v_h / a) v + v_h T_r + C + Z_d + Z_r,

S_p is a quadratic in the robot speed v, increasing for v >= 0, so D >= S_p(v)
holds exactly for v <= v_allowed(D) with (the stable root of the quadratic)

    v_allowed = -2 c / (b + sqrt(b^2 - 2 c / a)),
    b = T_r + v_h / a,  c = v_h T_r + C + Z_d + Z_r - D,

and v_allowed = 0 once c >= 0 (the human is already within S_p(0)).

:class:`SpeedSeparationGovernor` turns this into a reference-speed governor:
a virtual reference x_G follows the commanded reference x_V, but its speed
towards the human is clipped to v_allowed at every control tick, so an
impedance controller tracking x_G instead of x_V moves no faster than SSM
allows. Following v_allowed never asks for more deceleration than a: along a
closing approach dv_allowed/dt = -(v_h + v) / (T_r + (v_h + v) / a) > -a.
Moving away from the human is not limited (only by ``max_speed_m_per_s``).

:class:`SsmController` is the fourth controller of the comparison (next to IC,
SEA and MSEA, ``msea_drake.core.controllers``): the governor above in front
of a nominal impedance (k_0, b_0), eq. (4) with x_G in place of x_V, and a
protective stop: whenever the robot's own approach speed exceeds v_allowed
(it lags x_G, or the separation estimate dropped), the force is capped so
that the next tick's speed is at most v_allowed, braking at no more than a
(the deceleration S_p assumes; a <= a_m = F_m,u / m_u of eq. 8). It reads
the same distance estimate as MSEA: D = dbar = min(d_S, d_P) of eq. (7)
(the 3-sigma estimate of eq. 11) and the estimated closing speed, from
which the human's own speed towards the robot is v_h = closing speed -
robot speed.

Faults degrade to the safe side: a NaN or infinite separation gives
v_allowed = 0, a NaN human speed the ISO 13855 reaching speed (2 m/s).

On the arm (docs/arm.md, "SSM on the arm") the speed is scaled along the
reference instead of governing one axis: the TCP's Cartesian reference
p_ref(sigma) is replayed at a path time sigma whose rate r = dsigma/dt in
[0, 1] keeps the reference's speed towards every part of the human,
r (u_i . dp_ref/dsigma), at or below its v_allowed (:func:`path_rate`,
:func:`next_path_rate`, :class:`PathTimeScaling`, :class:`SsmPathParams`).
Along u the controller then runs with ``govern_reference=False``: the
nominal impedance on the (already scaled) reference and the protective stop
on the robot's own speed. The governor's
x_G would lie in the coordinate of one contact axis, which the arm switches
between obstacles.
"""

import dataclasses
import math
from typing import NamedTuple

from msea_drake.core import laws, tank
from msea_drake.core.controllers import (
    NO_STAGE,
    ControllerInput,
    ControllerState,
    ControlOutput,
    trusted_inputs,
)
from msea_drake.core.iso15066 import (
    HUMAN_REACHING_SPEED_M_PER_S,
    protective_separation_distance_m,
)
from msea_drake.core.params import RobotLimits
from msea_drake.core.validation import require_non_negative, require_positive


@dataclasses.dataclass(frozen=True)
class SsmParams:
    """Parameters of the SSM closed form and the governor.

    Attributes:
        reaction_time_s: T_r, detection to braking onset (s), >= 0. Default
            0.1 s (a chosen value: a 20 ms sensor period plus controller and
            safety-stop latency).
        deceleration_m_per_s2: a, the braking deceleration the robot
            guarantees (m/s^2), > 0. Default 10 (a chosen, conservative
            fraction of Section V's a_m = 100 m/s^2).
        intrusion_distance_m: C (m), >= 0. Default 0 (the distance is measured
            to the body itself).
        sensor_uncertainty_m: Z_d (m), >= 0. Default 0.015 (3 sigma of the
            5 mm range noise).
        robot_uncertainty_m: Z_r (m), >= 0. Default 0.
        max_speed_m_per_s: speed limit of the virtual reference in any
            direction (m/s), > 0. Default 10 (no limit in Section V).
        control_period_s: the governor's tick (s), > 0. Default 1 ms (T_R).
            :class:`SsmController` requires it to equal the robot's T_R.
        stiffness_N_per_m: k_0 >= 0 of the nominal impedance under the
            governor (N/m). Default 100 (IC's k_0 of Section V).
        damping_N_s_per_m: b_0 >= 0 of the nominal impedance (N s/m).
            Default 20 (IC's b_0).
    """

    reaction_time_s: float = 0.1
    deceleration_m_per_s2: float = 10.0
    intrusion_distance_m: float = 0.0
    sensor_uncertainty_m: float = 0.015
    robot_uncertainty_m: float = 0.0
    max_speed_m_per_s: float = 10.0
    control_period_s: float = 1e-3
    stiffness_N_per_m: float = 100.0
    damping_N_s_per_m: float = 20.0

    def __post_init__(self):
        require_non_negative("reaction_time_s", self.reaction_time_s)
        require_positive("deceleration_m_per_s2", self.deceleration_m_per_s2)
        require_non_negative("intrusion_distance_m", self.intrusion_distance_m)
        require_non_negative("sensor_uncertainty_m", self.sensor_uncertainty_m)
        require_non_negative("robot_uncertainty_m", self.robot_uncertainty_m)
        require_positive("max_speed_m_per_s", self.max_speed_m_per_s)
        require_positive("control_period_s", self.control_period_s)
        require_non_negative("stiffness_N_per_m", self.stiffness_N_per_m)
        require_non_negative("damping_N_s_per_m", self.damping_N_s_per_m)

    @property
    def margin_m(self) -> float:
        """C + Z_d + Z_r in m."""
        return self.intrusion_distance_m + self.sensor_uncertainty_m + self.robot_uncertainty_m


@dataclasses.dataclass(frozen=True)
class SsmPathParams:
    """SSM scaling the speed along a path (the arm) instead of governing one axis.

    Attributes:
        max_rate_increase_per_s: r_dot (1/s), > 0: the path rate r returns
            towards 1 at most this fast once the human leaves (it falls at
            once). Default 2 (0 to 1 in 0.5 s).
        human_speed_margin_m_per_s: Z_v (m/s), >= 0, added to the estimated
            human speed v_h before S_p is evaluated, as Z_d is added to the
            distance: the closing speed is the slope of a line fit to noisy
            ranges, whose standard deviation is sigma_d sqrt(12 / (n (n^2 -
            1))) / T_s (n samples T_s apart). Default 0.19 m/s: 3 sigma for
            the arm's sigma_d = 2 mm, n = 5, T_s = 10 ms.
    """

    max_rate_increase_per_s: float = 2.0
    human_speed_margin_m_per_s: float = 0.19

    def __post_init__(self):
        require_positive("ssm.max_rate_increase_per_s", self.max_rate_increase_per_s)
        require_non_negative("ssm.human_speed_margin_m_per_s", self.human_speed_margin_m_per_s)


def speed_estimate_sigma_m_per_s(
    range_sigma_m: float, num_samples: int, sample_period_s: float
) -> float:
    """sigma of a least-squares slope through n samples T_s apart with range noise sigma_d.

    sigma_v = sigma_d sqrt(12 / (n (n^2 - 1))) / T_s.

    Args:
        range_sigma_m: sigma_d (m), >= 0.
        num_samples: n >= 2.
        sample_period_s: T_s (s), > 0.

    Returns:
        sigma_v (m/s).
    """
    require_non_negative("range_sigma_m", range_sigma_m)
    require_positive("sample_period_s", sample_period_s)
    if not isinstance(num_samples, int) or num_samples < 2:
        raise ValueError(f"num_samples = {num_samples!r} is out of range: it must be an int >= 2")
    n = num_samples
    return range_sigma_m * math.sqrt(12.0 / (n * (n * n - 1))) / sample_period_s


def _safe_human_speed(human_speed_m_per_s: float) -> float:
    if not math.isfinite(human_speed_m_per_s):
        return HUMAN_REACHING_SPEED_M_PER_S
    return max(human_speed_m_per_s, 0.0)


def protective_distance_m(
    robot_speed_m_per_s: float, human_speed_m_per_s: float, params: SsmParams
) -> float:
    """S_p(v_r) with the parameters of ``params`` (m); see the module docstring."""
    return protective_separation_distance_m(
        robot_speed_m_per_s,
        _safe_human_speed(human_speed_m_per_s),
        params.reaction_time_s,
        params.deceleration_m_per_s2,
        params.intrusion_distance_m,
        params.sensor_uncertainty_m,
        params.robot_uncertainty_m,
    )


def allowed_robot_speed_m_per_s(
    separation_m: float, human_speed_m_per_s: float, params: SsmParams
) -> float:
    """The largest robot speed v >= 0 towards the human with S_p(v) <= D.

    Args:
        separation_m: D, the estimated separation distance (m), e.g. the
            3-sigma estimate d_S of eq. (11). NaN or infinite: 0 is returned.
        human_speed_m_per_s: v_h towards the robot (m/s); negative counts as
            0, NaN as 2 m/s (ISO 13855, the worst case).
        params: the SSM parameters.

    Returns:
        v_allowed in m/s, >= 0 and finite (capped at ``max_speed_m_per_s``).
    """
    if not math.isfinite(separation_m):
        return 0.0
    v_h = _safe_human_speed(human_speed_m_per_s)
    a = params.deceleration_m_per_s2
    b = params.reaction_time_s + v_h / a
    c = v_h * params.reaction_time_s + params.margin_m - separation_m
    if c >= 0.0:
        return 0.0
    # -2c / (b + sqrt(b^2 - 2c/a)): the positive root, without cancellation.
    speed = -2.0 * c / (b + math.sqrt(b * b - 2.0 * c / a))
    return min(speed, params.max_speed_m_per_s)


def governed_reference(
    governed_m: float,
    reference_position_m: float,
    allowed_speed_m_per_s: float,
    max_speed_m_per_s: float,
    period_s: float,
    direction_to_human: float = 1.0,
) -> tuple[float, float]:
    """One tick of the speed governor: x_G moves towards x_V within the speed limits.

    Args:
        governed_m: x_G at the last tick (m).
        reference_position_m: x_V now (m); NaN or infinite holds x_G.
        allowed_speed_m_per_s: v_allowed towards the human (m/s), >= 0.
        max_speed_m_per_s: the limit in any direction (m/s), > 0.
        period_s: the tick T (s), > 0.
        direction_to_human: +1 if the human lies towards +x, -1 towards -x.

    Returns:
        (x_G, its signed speed over the tick) in m and m/s.
    """
    if math.isfinite(reference_position_m):
        speed = (reference_position_m - governed_m) / period_s
    else:
        speed = 0.0
    speed = min(max(speed, -max_speed_m_per_s), max_speed_m_per_s)
    sign = 1.0 if direction_to_human >= 0.0 else -1.0
    if sign * speed > allowed_speed_m_per_s:
        speed = sign * allowed_speed_m_per_s
    return governed_m + speed * period_s, speed


def path_rate(allowed_speed_m_per_s: float, path_speed_to_human_m_per_s: float) -> float:
    """The largest path rate r in [0, 1] with r v_path <= v_allowed.

    Args:
        allowed_speed_m_per_s: v_allowed(D, v_h) (m/s), >= 0; NaN gives 0.
        path_speed_to_human_m_per_s: u . dp_ref/dsigma, the reference's speed
            towards the human at rate 1 (m/s); <= 0 (moving away, or
            orthogonal) is never limited; NaN gives 0 (the safe side).

    Returns:
        r in [0, 1].
    """
    if not (math.isfinite(allowed_speed_m_per_s) and allowed_speed_m_per_s > 0.0):
        allowed_speed_m_per_s = 0.0
    if math.isnan(path_speed_to_human_m_per_s):
        return 0.0
    if path_speed_to_human_m_per_s <= allowed_speed_m_per_s:
        return 1.0
    return allowed_speed_m_per_s / path_speed_to_human_m_per_s


def next_path_rate(
    rate: float, target_rate: float, max_rate_increase_per_s: float, period_s: float
) -> float:
    """One tick of the rate: it falls to ``target_rate`` at once, rises by at most r_dot T.

    A fall is the safe side (S_p shrinks with the speed); a bounded rise
    keeps the reference's acceleration along the path at r_dot |dp_ref/dsigma|
    when the human leaves.

    Args:
        rate: r of the last tick, in [0, 1].
        target_rate: :func:`path_rate` now, in [0, 1] (NaN: 0).
        max_rate_increase_per_s: r_dot (1/s), > 0.
        period_s: T (s), > 0.

    Returns:
        The new r in [0, 1].
    """
    target = min(max(target_rate, 0.0), 1.0) if math.isfinite(target_rate) else 0.0
    return min(target, rate + max_rate_increase_per_s * period_s)


class PathTimeScalingState(NamedTuple):
    """The path parameter of the time-scaled reference.

    Attributes:
        path_time_s: sigma, the time at which the nominal reference is
            evaluated (s); sigma = t while nothing slows it.
        rate: r = dsigma/dt of the last tick, in [0, 1].
        allowed_speed_m_per_s: v_allowed(D, v_h) of the last tick (m/s).
        human_speed_m_per_s: v_h of the last tick (m/s).
    """

    path_time_s: float
    rate: float
    allowed_speed_m_per_s: float
    human_speed_m_per_s: float


class PathTimeScaling:
    """SSM as a time scaling of a path: sigma advances at the S_p-allowed rate.

    Every tick T, for each obstacle i (each body part of the person: S_p
    must hold for all of them, not only the one the law along u acts on):
    v_h,i = max(closing speed_i - robot speed along u_i, 0) (NaN: 2 m/s),
    v_allowed,i = :func:`allowed_robot_speed_m_per_s` (D_i, v_h,i) and
    r_i = :func:`path_rate` (v_allowed,i, u_i . dp/dsigma); then r =
    :func:`next_path_rate` of min_i r_i and sigma += r T. The reference to
    track is p(sigma) with velocity r dp/dsigma: its speed towards every
    obstacle is <= that obstacle's v_allowed.

    v_h,i includes the margin Z_v of ``path`` (``SsmPathParams``).

    Args:
        params: the S_p closed form (``control_period_s`` is T).
        path: r_dot and Z_v.

    Raises:
        ValueError: for a wrong type.
    """

    def __init__(self, params: SsmParams, path: SsmPathParams = SsmPathParams()):
        if not isinstance(params, SsmParams):
            raise ValueError(f"params = {params!r} is not allowed: it must be an SsmParams")
        if not isinstance(path, SsmPathParams):
            raise ValueError(f"path = {path!r} is not allowed: it must be an SsmPathParams")
        self.params = params
        self.path = path

    @staticmethod
    def initial_state() -> PathTimeScalingState:
        """sigma = 0 at full rate."""
        return PathTimeScalingState(0.0, 1.0, 0.0, 0.0)

    def obstacle_rate(
        self,
        separation_m: float,
        closing_speed_m_per_s: float,
        robot_speed_m_per_s: float,
        path_speed_to_human_m_per_s: float,
    ) -> tuple[float, float, float]:
        """(r_i, v_allowed,i, v_h,i) of one obstacle.

        Args:
            separation_m: D_i (m); NaN or inf: v_allowed = 0.
            closing_speed_m_per_s: the estimated closing speed (m/s).
            robot_speed_m_per_s: the robot's own speed towards it (m/s,
                along u_i).
            path_speed_to_human_m_per_s: u_i . dp_ref/dsigma at sigma (m/s);
                NaN (no trusted u_i): r_i = 0.
        """
        if math.isfinite(closing_speed_m_per_s) and math.isfinite(robot_speed_m_per_s):
            human_speed = (
                max(closing_speed_m_per_s - robot_speed_m_per_s, 0.0)
                + self.path.human_speed_margin_m_per_s
            )
        else:
            human_speed = HUMAN_REACHING_SPEED_M_PER_S
        allowed = allowed_robot_speed_m_per_s(separation_m, human_speed, self.params)
        return path_rate(allowed, path_speed_to_human_m_per_s), allowed, human_speed

    def step(self, state: PathTimeScalingState, obstacles) -> PathTimeScalingState:
        """One tick.

        Args:
            state: the last tick's.
            obstacles: per obstacle (D_i, closing speed_i, robot speed along
                u_i, u_i . dp_ref/dsigma), as for :meth:`obstacle_rate`;
                none: full rate.

        Returns:
            The new state; its v_allowed and v_h are the limiting obstacle's.
        """
        target, allowed, human_speed = 1.0, math.inf, 0.0
        for obstacle in obstacles:
            rate, obstacle_allowed, obstacle_human = self.obstacle_rate(*obstacle)
            if rate < target or (rate == target and obstacle_allowed < allowed):
                target, allowed, human_speed = rate, obstacle_allowed, obstacle_human
        rate = next_path_rate(
            state.rate, target, self.path.max_rate_increase_per_s, self.params.control_period_s
        )
        return PathTimeScalingState(
            state.path_time_s + rate * self.params.control_period_s,
            rate,
            min(allowed, self.params.max_speed_m_per_s),
            human_speed,
        )


class GovernorState(NamedTuple):
    """State of the speed governor.

    Attributes:
        position_m: x_G, the governed (virtual) reference (m).
        speed_m_per_s: its velocity over the last tick (m/s), signed.
        allowed_speed_m_per_s: v_allowed used in the last tick (m/s).
    """

    position_m: float
    speed_m_per_s: float
    allowed_speed_m_per_s: float


class SpeedSeparationGovernor:
    """A virtual reference that follows x_V at no more than the SSM-allowed speed.

    ``step`` moves x_G towards the commanded reference x_V by at most
    ``max_speed_m_per_s * T`` and, in the direction of the human, by at most
    ``v_allowed(D, v_h) * T`` (T the control period).

    Args:
        params: the SSM parameters (None: the defaults).
    """

    def __init__(self, params: SsmParams | None = None):
        self.params = SsmParams() if params is None else params

    def initial_state(self, position_m: float = 0.0) -> GovernorState:
        """At rest at ``position_m`` (m), with no allowed speed yet."""
        return GovernorState(float(position_m), 0.0, 0.0)

    def step(
        self,
        state: GovernorState,
        reference_position_m: float,
        separation_m: float,
        human_speed_m_per_s: float,
        direction_to_human: float = 1.0,
    ) -> GovernorState:
        """One control tick.

        Args:
            state: the previous state.
            reference_position_m: x_V now (m); NaN holds x_G.
            separation_m: D, the separation estimate (m); NaN or inf stops
                the approach (v_allowed = 0).
            human_speed_m_per_s: v_h towards the robot (m/s).
            direction_to_human: +1 if the human lies towards +x, -1 towards -x.

        Returns:
            The new state: x_G, its speed and the v_allowed applied.
        """
        params = self.params
        allowed = allowed_robot_speed_m_per_s(separation_m, human_speed_m_per_s, params)
        position, speed = governed_reference(
            state.position_m,
            reference_position_m,
            allowed,
            params.max_speed_m_per_s,
            params.control_period_s,
            direction_to_human,
        )
        return GovernorState(position, speed, allowed)


class SsmState(NamedTuple):
    """The SSM controller's view of the 17 floats of a ControllerState.

    The first nine fields, and ``initialized``, mean what they mean in
    :class:`~msea_drake.core.controllers.ControllerState`; the seven fields
    MSEA uses for its Stage II plan hold the governor instead, so SSM drops
    into the same Drake state layout (``CONTROLLER_STATE_SIZE``).

    Attributes:
        governed_position_m: x_G along the contact axis (m).
        governed_speed_m_per_s: its speed over the last tick (m/s).
        allowed_speed_m_per_s: v_allowed(D, v_h) of the last tick (m/s).
        protective_distance_m: S_p(v_R, v_h) at the last tick (m).
        human_speed_m_per_s: v_h used at the last tick (m/s).
        protective_stop: 1.0 when the speed cap bound at the last tick.
        separation_m: D used at the last tick (m; 0 when not finite).
    """

    stage: float = NO_STAGE
    stage_entry_time_s: float = 0.0
    stiffness_at_switch_N_per_m: float = 0.0
    damping_at_switch_N_s_per_m: float = 0.0
    force_N: float = 0.0
    stiffness_N_per_m: float = 0.0
    damping_N_s_per_m: float = 0.0
    position_m: float = 0.0
    tank_energy_J: float = 0.0
    governed_position_m: float = 0.0
    governed_speed_m_per_s: float = 0.0
    allowed_speed_m_per_s: float = 0.0
    protective_distance_m: float = 0.0
    human_speed_m_per_s: float = 0.0
    protective_stop: float = 0.0
    separation_m: float = 0.0
    initialized: float = 0.0


#: Cap of the S_p kept in the state (m): beyond any perception range.
_MAX_DISTANCE_M = 1e9


class SsmController:
    """ISO/TS 15066 speed and separation monitoring over a nominal impedance (SSM).

    Every tick (see the module docstring):

    1. v_h = max(closing speed - xdot_R, 0) (NaN: 2 m/s, ISO 13855) and
       v_allowed = the largest v with S_p(v, v_h) <= D;
    2. x_G moves towards x_V, at most at v_allowed towards the obstacle
       (``governed_reference``);
    3. F = k_0 (x_G - x_R) - b_0 xdot_R (eq. 4 with x_G);
    4. protective stop: F <= max(m_u (v_allowed - xdot_R) / T_R, -m_u a):
       the robot's approach speed after the tick does not exceed v_allowed,
       or it brakes at a, the deceleration S_p assumes (with no reaction
       delay, so it stops within S_p); then |F| <= F_m,u.

    Moving away from the obstacle is never limited. Without an obstacle in
    range (D = d_P) SSM is IC, up to the speed v_allowed(d_P).

    With ``govern_reference=False`` step 2 is skipped (x_G = x_V): the
    scene scales the speed along its reference itself (the arm's
    :class:`PathTimeScaling`), and the protective stop of step 4 still caps
    the robot's own approach speed.

    Args:
        robot: T_R (the tick; it must equal ``params.control_period_s``).
        params: the SSM closed form, the governor and k_0, b_0.
        govern_reference: True (the slider): the governor of step 2.
        human_speed_margin_m_per_s: Z_v (m/s) added to v_h (the arm's,
            ``SsmPathParams``); 0 on the slider.

    Raises:
        ValueError: for a wrong type, or a governor period that is not T_R.
    """

    #: SSM has no stages (it reports stage 0) but reads the FSM's decision:
    #: the separation and closing speed (``TankImpedanceController`` asks
    #: ``reads_decision``).
    has_stages = False
    has_tank = False
    reads_decision = True

    def __init__(
        self,
        robot: RobotLimits,
        params: SsmParams | None = None,
        *,
        govern_reference: bool = True,
        human_speed_margin_m_per_s: float = 0.0,
    ):
        if not isinstance(robot, RobotLimits):
            raise ValueError(f"robot = {robot!r} is not allowed: it must be a RobotLimits")
        params = SsmParams() if params is None else params
        if not isinstance(params, SsmParams):
            raise ValueError(f"params = {params!r} is not allowed: it must be an SsmParams")
        if not math.isclose(params.control_period_s, robot.control_period_s, rel_tol=1e-9):
            raise ValueError(
                f"ssm.control_period_s = {params.control_period_s!r} is not allowed: it must "
                f"equal robot.control_period_s = {robot.control_period_s!r}"
            )
        self.robot = robot
        self.params = params
        self.govern_reference = bool(govern_reference)
        self.human_speed_margin_m_per_s = require_non_negative(
            "human_speed_margin_m_per_s", human_speed_margin_m_per_s
        )

    def initial_state(self) -> ControllerState:
        """Stage 0, the nominal stiffness, no governor position yet."""
        return ControllerState._make(SsmState(stiffness_N_per_m=self.params.stiffness_N_per_m))

    def step(
        self, state: ControllerState, inputs: ControllerInput
    ) -> tuple[ControllerState, ControlOutput]:
        """One control tick; returns (new state, output)."""
        ssm = SsmState._make(state)
        params = self.params
        if not trusted_inputs(inputs):
            new = ssm._replace(force_N=0.0, protective_stop=0.0, initialized=1.0)
            output = ControlOutput(0.0, ssm.stiffness_N_per_m, ssm.damping_N_s_per_m, 0.0, 0.0, 0.0)
            return ControllerState._make(new), output
        period_s = self.robot.control_period_s
        mass = inputs.effective_mass_kg
        velocity = inputs.velocity_m_per_s
        governed = ssm.governed_position_m if ssm.initialized > 0.5 else inputs.position_m
        if math.isfinite(inputs.closing_speed_m_per_s):
            human_speed = (
                max(inputs.closing_speed_m_per_s - velocity, 0.0) + self.human_speed_margin_m_per_s
            )
        else:
            human_speed = HUMAN_REACHING_SPEED_M_PER_S
        separation = inputs.separation_distance_m
        allowed = allowed_robot_speed_m_per_s(separation, human_speed, params)
        if self.govern_reference:
            governed, governed_speed = governed_reference(
                governed,
                inputs.reference_position_m,
                allowed,
                params.max_speed_m_per_s,
                period_s,
            )
        elif math.isfinite(inputs.reference_position_m):
            governed, governed_speed = inputs.reference_position_m, 0.0
        else:
            # No trustworthy target: no spring (pure damping), as IC.
            governed, governed_speed = inputs.position_m, 0.0
        error = governed - inputs.position_m
        stiffness = params.stiffness_N_per_m
        damping = params.damping_N_s_per_m
        force = laws.impedance_force_N(stiffness, damping, error, velocity)
        # The protective stop brakes at a, the deceleration S_p assumes, and
        # no harder (a one-tick dead-beat cap would chatter at F_m on the
        # noise of D); without reaction delay, so within S_p.
        speed_cap_N = max(
            mass * (allowed - velocity) / period_s, -mass * params.deceleration_m_per_s2
        )
        stopping = force > speed_cap_N
        if stopping:
            force = speed_cap_N
        force = min(max(force, -inputs.max_force_N), inputs.max_force_N)
        new = ssm._replace(
            stage=float(NO_STAGE),
            force_N=force,
            stiffness_N_per_m=stiffness,
            damping_N_s_per_m=damping,
            position_m=inputs.position_m,
            governed_position_m=governed,
            governed_speed_m_per_s=governed_speed,
            allowed_speed_m_per_s=allowed,
            # Finite even for a glitched speed (v^2 would overflow).
            protective_distance_m=min(
                protective_distance_m(velocity, human_speed, params), _MAX_DISTANCE_M
            ),
            human_speed_m_per_s=human_speed,
            protective_stop=1.0 if stopping else 0.0,
            separation_m=separation if math.isfinite(separation) else 0.0,
            initialized=1.0,
        )
        output = ControlOutput(
            force,
            stiffness,
            damping,
            laws.total_energy_J(mass, stiffness, error, velocity),
            tank.finite_product(force, velocity),
            0.0,
        )
        return ControllerState._make(new), output
