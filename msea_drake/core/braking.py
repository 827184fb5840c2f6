"""Robot "safety bubble" d_R: the rapid-braking stop distance (Section III.B).

The paper sizes the robot's safety bubble as the distance needed for a safe
stop under rapid braking, with the deceleration force bounded by F_m (so
|a| <= a_m = F_m / m_R, eq. (8)) and the force changing at a bounded rate
(|jerk| <= j_m, Fig. 4). The stop time is rounded up to whole control periods
T_R (eq. (9)).

How this module reads the paper (see ``docs/interpretation.md``):

* The stop is the *time-optimal* jerk-limited trajectory from the current
  (v0, a0) to v = 0, a = 0 with |a| <= a_m and |jerk| <= j_m and no position
  target: exactly what Ruckig's velocity-control interface computes. It has
  piecewise-constant jerk in three phases: jerk ``s j_m`` until the
  acceleration reaches its peak ``-s A`` (with A <= a_m), a plateau at
  ``-s a_m`` if the peak would exceed the limit (Fig. 4 (b)), and jerk
  ``-s j_m`` back to a = 0 (Fig. 4 (a)). The direction ``s`` follows from the
  velocity the robot would reach if it only ramped its acceleration to zero,
  ``v0 + a0 |a0| / (2 j_m)``: when that is >= 0 the stop brakes (s = -1),
  otherwise it must push forward (s = +1). The second case is the state "that
  cannot be stopped without overshoot": e.g. v0 > 0 with a strongly negative
  a0, where the velocity necessarily undershoots below zero before it settles.
* d_R is the *forward excursion* max(0, sup_t x(t) - x0) of that stop, not its
  final displacement (they differ when the velocity undershoots), because d_R
  is measured along the current direction of motion (Remark 1). It is 0 when
  the robot is moving away (v0 <= 0 and a0 <= 0): the optimal stop then never
  moves forward at all.
* Eq. (9) is read as n_b = ceil(t_b / T_R) whole periods, and the continuous
  profile is stretched in time by n_b T_R / t_b so that it ends on a period
  boundary (t_{b_0} is the start of the stop, i.e. 0 here; the paper's
  n_{b_j} for the jerk phases is not used separately because the uniform
  stretch keeps every phase proportional). The stretched profile keeps the
  velocity shape (v_new(t) = v(t / scale)), so it is still feasible and its
  forward travel exceeds the continuous one by at most v_peak T_R. Its
  initial acceleration is a0 / scale rather than the measured a0: the
  stretched stop is a conservative distance, not a plan that starts exactly
  from the measured state.

Deviations from the paper and choices it leaves open, with reasons:

* |a0| > a_m can be measured (external forces, a noisy acceleration estimate).
  Default ``acceleration_beyond_limit="brake"``: like Ruckig, first ramp the
  acceleration back to the nearest limit with full jerk, then stop; d_R then
  still equals Ruckig's. Option ``"clip"``: clip a0 into [-a_m, a_m] first.
  Clipping is NOT on the safe side for a0 > a_m: the robot needs
  (a0 - a_m) / j_m to shed the excess acceleration and keeps speeding up
  meanwhile (a_m = 100 m/s^2, j_m = 1000 m/s^3, v0 = 0, a0 = 1.5 a_m: Ruckig
  and "brake" give 2.32 m, "clip" 0.69 m). For a0 < -a_m clipping
  overestimates d_R, which is safe.
* Remark 1 assumes v0 >= 0. Negative velocities are handled anyway (the
  forward excursion is well defined), which matters when the relative
  velocity estimate of Remark 2 changes sign.
* Non-finite v0 or a0 (sensor fault) never yields NaN or inf: the stop is
  computed from the documented worst case v0 = max(v0, nan_speed_m_per_s)
  (v0 = nan_speed_m_per_s when v0 itself is not finite) and a0 = +a_m, the
  largest acceleration the limits allow. The continuous-time d_R is
  non-decreasing in v0 and in a0 (checked in the tests), so this bounds it
  for every state with v0 <= v_w and |a0| <= a_m; :func:`braking_distance_m`
  adds one period of peak speed so that the bound survives eq. (9), whose
  stretched d_R is not monotone.
* Extreme finite inputs (issue 8: |v0| or |a0| near 1e308 returned 0, NaN or
  raised OverflowError) never give a value below the true stop. Beyond
  ``_EXACT_RANGE`` (in units of a_m^2 / j_m for v0 and a_m for a0, where the
  closed forms' intermediate products could overflow) d_R is the bound
  U ((|a0| + 2 a_m) / j_m + 2 U / a_m + T_R) with
  U = max(v0, 0) + max(a0, 0)^2 / (2 j_m): U bounds the forward speed of the
  stop (the acceleration only falls, at j_m, while it is positive) and the
  bracket bounds the time spent moving forward plus eq. (9)'s stretch.
  A stop shorter than ``_NEGLIGIBLE_STOP_TIME_S`` is not stretched
  but charged its bound U T_R (eq. 9 would stretch it to one period), and a
  closing motion (v0 > 0, or v0 = 0 < a0) never gets d_R = 0 by underflow:
  the smallest positive float is returned instead.
* Extreme finite limits (a_m or j_m outside [2^-60, 2^60], e.g. a_m = F_m,u /
  m_u = 5e-324 or 1e308 on a near-singular arm axis: the float closed forms
  gave +inf or NaN) are evaluated with the same closed forms in Decimal
  arithmetic (40 digits, exponents up to +-999999), where no intermediate
  overflows or underflows; beyond the exact range there is no bound needed.
* d_R saturates at ``MAX_BRAKING_DISTANCE_M`` (1e300 m): a longer stop, or one
  too long for a float, returns the cap, which is beyond any perception
  range (so d < 0, collision expected), instead of +inf. It is never NaN.
"""

import dataclasses
import decimal
import math

import numpy as np

from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_non_negative,
    require_positive,
)

# Relative tolerance of the ceil in eq. (9): a stop time that is an integer
# multiple of T_R up to floating-point noise (a few ulps of t_b / T_R) must not
# be charged an extra control period.
_CEIL_RELATIVE_TOLERANCE = 1e-12

# Stops shorter than this (s) are not stretched by eq. (9) (see
# _sampled_time_scale); 1e-15 s is far below any control period.
_NEGLIGIBLE_STOP_TIME_S = 1e-15

_NEGATIVE_INFINITY = -math.inf

# Policies for an initial |a0| > a_m, see the module docstring.
ACCELERATION_BEYOND_LIMIT_CHOICES = ("brake", "clip")

# Default worst-case speed used when the velocity input is not finite.
DEFAULT_NAN_SPEED_M_PER_S = 10.0

# Largest |v0| / (a_m^2 / j_m) and |a0| / a_m for which the closed forms are
# evaluated: their largest intermediate products are of order
# (a0 / a_m)^3 a_m^3 / j_m^2 and (v0 j_m / a_m^2)^2 a_m^3 / j_m^2, far from
# overflow here. Beyond it the overflow-free bound of the module doc is used.
_EXACT_RANGE = 1e60

# Smallest positive float: d_R of a closing motion whose stop underflows.
_SMALLEST_DISTANCE_M = 5e-324

#: Largest d_R, m: a stop longer than this (or too long for a float, e.g.
#: a_m = 5e-324 m/s^2) saturates here instead of returning +inf. 1e300 m is
#: beyond any perception range a scene has, so d of eq. (7) stays finite and
#: negative (collision expected), and d_R + d_O cannot overflow for any
#: d_O < 1e308 m.
MAX_BRAKING_DISTANCE_M = 1e300

#: Largest stop time returned by braking_time_s, s (same reading as the
#: distance cap: +inf or an overflowed NaN saturates here).
MAX_BRAKING_TIME_S = 1e300

# Scale window of a_m (m/s^2) and j_m (m/s^3) for the direct closed forms:
# within it a_m^3 / j_m^2 <= 2^300 ~ 2e90, so with |v0| <= _EXACT_RANGE
# a_m^2 / j_m and |a0| <= _EXACT_RANGE a_m every intermediate stays below
# (1e60)^3 2e90 ~ 2e270, short of overflow. Outside it the stop is computed
# in Decimal arithmetic (_decimal_stop).
_SCALE_MIN = 2.0**-60
_SCALE_MAX = 2.0**60

# Above this many periods eq. (9)'s ceil is not evaluated (it would lose the
# integer or overflow); the stretch is bounded by 1 + T_R / t_b instead.
_MAX_EXACT_PERIOD_COUNT = 2.0**52


@dataclasses.dataclass(frozen=True)
class BrakingLimits:
    """Actuator limits and controller period that shape the rapid-braking stop.

    Attributes:
        max_acceleration_m_per_s2: a_m, largest |acceleration| the actuator can
            produce, m/s^2 (> 0). Eq. (8): a_m = F_m / m_R.
        max_jerk_m_per_s3: j_m, largest |jerk| allowed so the braking force is
            ramped instead of stepped (Fig. 4), m/s^3 (> 0).
        control_period_s: T_R, period of the digital controller, s (>= 0).
            0 means continuous time (no rounding by eq. (9)).
        acceleration_beyond_limit: what the stop does with a measured
            |a0| > a_m: "brake" (default, as Ruckig: ramp it back into the
            limit with full jerk first) or "clip" (clip it into [-a_m, a_m];
            unsafe for a0 > a_m, see the module docstring).
        clip_acceleration: True when the policy is "clip" (derived; read by
            the per-tick path instead of a string comparison).
    """

    max_acceleration_m_per_s2: float
    max_jerk_m_per_s3: float
    control_period_s: float
    acceleration_beyond_limit: str = "brake"
    clip_acceleration: bool = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "max_acceleration_m_per_s2",
            require_positive("max_acceleration_m_per_s2", self.max_acceleration_m_per_s2),
        )
        object.__setattr__(
            self,
            "max_jerk_m_per_s3",
            require_positive("max_jerk_m_per_s3", self.max_jerk_m_per_s3),
        )
        object.__setattr__(
            self,
            "control_period_s",
            require_non_negative("control_period_s", self.control_period_s),
        )
        require_choice(
            "acceleration_beyond_limit",
            self.acceleration_beyond_limit,
            ACCELERATION_BEYOND_LIMIT_CHOICES,
        )
        object.__setattr__(self, "clip_acceleration", self.acceleration_beyond_limit == "clip")

    @classmethod
    def from_force_limit(
        cls,
        mass_kg: float,
        max_force_N: float,
        max_jerk_m_per_s3: float,
        control_period_s: float,
        *,
        acceleration_beyond_limit: str = "brake",
    ) -> "BrakingLimits":
        """Builds the limits from the actuator force limit, eq. (8).

        Args:
            mass_kg: m_R, robot mass, kg (> 0).
            max_force_N: F_m, largest |actuator force|, N (> 0).
            max_jerk_m_per_s3: j_m, m/s^3 (> 0).
            control_period_s: T_R, s (>= 0; 0 = continuous time).
            acceleration_beyond_limit: "brake" or "clip", see the class.

        Returns:
            Limits with a_m = F_m / m_R (eq. (8)).

        Raises:
            ValueError: if any argument is out of range (the message names it).
        """
        mass_kg = require_positive("mass_kg", mass_kg)
        max_force_N = require_positive("max_force_N", max_force_N)
        return cls(
            max_acceleration_m_per_s2=max_force_N / mass_kg,
            max_jerk_m_per_s3=max_jerk_m_per_s3,
            control_period_s=control_period_s,
            acceleration_beyond_limit=acceleration_beyond_limit,
        )


@dataclasses.dataclass(frozen=True)
class BrakingProfile:
    """A stop with piecewise-constant jerk, relative to x = 0 at t = 0.

    Attributes:
        initial_velocity_m_per_s: v0, m/s.
        initial_acceleration_m_per_s2: a0, m/s^2 (after clipping when it
            comes from :func:`plan_stop` with the "clip" policy).
        phase_durations_s: duration of each constant-jerk phase, s (>= 0; a
            phase may have zero duration).
        phase_jerks_m_per_s3: jerk of each phase, m/s^3.
        duration_s: total stop time t_b, s (derived).
        final_displacement_m: x(t_b) - x(0), m (derived; may be negative).
        forward_travel_m: max(0, sup_t x(t) - x(0)), m (derived). This is the
            safety bubble d_R (Remark 1). It differs from the final
            displacement when the velocity undershoots below zero.
        peak_speed_m_per_s: max_t |v(t)| over the stop, m/s (derived).
    """

    initial_velocity_m_per_s: float
    initial_acceleration_m_per_s2: float
    phase_durations_s: tuple[float, ...]
    phase_jerks_m_per_s3: tuple[float, ...]
    duration_s: float = dataclasses.field(init=False)
    final_displacement_m: float = dataclasses.field(init=False)
    forward_travel_m: float = dataclasses.field(init=False)
    peak_speed_m_per_s: float = dataclasses.field(init=False)
    # Start time and state (x, v, a) of every phase, plus the end state; used
    # by sample(). Not part of equality: it is a function of the fields above.
    _phase_start_states: tuple[tuple[float, float, float, float], ...] = dataclasses.field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        v0 = require_finite("initial_velocity_m_per_s", self.initial_velocity_m_per_s)
        a0 = require_finite("initial_acceleration_m_per_s2", self.initial_acceleration_m_per_s2)
        durations = tuple(
            require_non_negative(f"phase_durations_s[{i}]", d)
            for i, d in enumerate(self.phase_durations_s)
        )
        jerks = tuple(
            require_finite(f"phase_jerks_m_per_s3[{i}]", j)
            for i, j in enumerate(self.phase_jerks_m_per_s3)
        )
        if len(durations) != len(jerks):
            raise ValueError(
                f"phase_jerks_m_per_s3 has {len(jerks)} entries but "
                f"phase_durations_s has {len(durations)}: they must be equal"
            )
        set_field = object.__setattr__
        set_field(self, "initial_velocity_m_per_s", v0)
        set_field(self, "initial_acceleration_m_per_s2", a0)
        set_field(self, "phase_durations_s", durations)
        set_field(self, "phase_jerks_m_per_s3", jerks)

        t, x, v, a = 0.0, 0.0, v0, a0
        states = []
        sup_x = 0.0
        peak_speed = abs(v0)
        for duration, jerk in zip(durations, jerks, strict=True):
            states.append((t, x, v, a))
            # Interior extrema of x are where v = 0; of v where a = 0.
            for root in _roots_in_open_interval(0.5 * jerk, a, v, duration):
                sup_x = max(sup_x, _position(x, v, a, jerk, root))
            if jerk != 0.0:
                t_zero_acceleration = -a / jerk
                if 0.0 < t_zero_acceleration < duration:
                    peak_speed = max(
                        peak_speed,
                        abs(v + 0.5 * a * t_zero_acceleration),
                    )
            x, v, a = (
                _position(x, v, a, jerk, duration),
                v + duration * (a + 0.5 * jerk * duration),
                a + jerk * duration,
            )
            t += duration
            sup_x = max(sup_x, x)
            peak_speed = max(peak_speed, abs(v))
        states.append((t, x, v, a))
        set_field(self, "_phase_start_states", tuple(states))
        set_field(self, "duration_s", t)
        set_field(self, "final_displacement_m", x)
        set_field(self, "forward_travel_m", sup_x)
        set_field(self, "peak_speed_m_per_s", peak_speed)

    def sample(
        self, t_s: float | np.ndarray
    ) -> tuple[float, float, float] | tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Evaluates the stop at the given times.

        After ``duration_s`` the state is held (the robot rests at the final
        displacement with v = a = 0 for a profile that ends at rest).

        Args:
            t_s: time since the start of the stop, s (>= 0), a float or an
                array of any shape.

        Returns:
            (position_m, velocity_m_per_s, acceleration_m_per_s2) relative to
            the start, floats for a float input, arrays of the input's shape
            otherwise.

        Raises:
            ValueError: if any time is negative or NaN.
        """
        times = np.asarray(t_s, dtype=float)
        if np.any(np.isnan(times)) or np.any(times < 0.0):
            raise ValueError(f"t_s = {t_s!r} is out of range: times must be >= 0")
        # Past the end the end state is held (tau = 0 on the last row).
        times = np.minimum(times, self.duration_s)
        states = np.asarray(self._phase_start_states, dtype=float)
        jerks = np.asarray((*self.phase_jerks_m_per_s3, 0.0), dtype=float)
        # Index of the phase containing each time; the last row (the end
        # state, jerk 0) holds the state after the stop.
        index = np.searchsorted(states[:-1, 0], times, side="right") - 1
        index = np.where(times >= self.duration_s, len(states) - 1, np.maximum(index, 0))
        start_t, x, v, a = (states[index, k] for k in range(4))
        jerk = jerks[index]
        tau = times - start_t
        position = x + tau * (v + tau * (0.5 * a + tau * jerk / 6.0))
        velocity = v + tau * (a + 0.5 * jerk * tau)
        acceleration = a + jerk * tau
        if np.ndim(t_s) == 0:
            return float(position), float(velocity), float(acceleration)
        return position, velocity, acceleration

    def time_scaled(self, scale: float) -> "BrakingProfile":
        """Returns this stop stretched in time, keeping the velocity shape.

        v_new(t) = v(t / scale): durations multiply by ``scale``,
        accelerations divide by it, jerks divide by scale^2 and distances
        multiply by it. A stretched stop never violates limits the original
        satisfied.

        Args:
            scale: time stretch factor (>= 1, finite).

        Returns:
            The stretched profile.

        Raises:
            ValueError: if ``scale`` is < 1 or not finite.
        """
        scale = require_finite("scale", scale)
        if scale < 1.0:
            raise ValueError(f"scale = {scale!r} is out of range: it must be >= 1")
        return BrakingProfile(
            initial_velocity_m_per_s=self.initial_velocity_m_per_s,
            initial_acceleration_m_per_s2=self.initial_acceleration_m_per_s2 / scale,
            phase_durations_s=tuple(d * scale for d in self.phase_durations_s),
            phase_jerks_m_per_s3=tuple(j / (scale * scale) for j in self.phase_jerks_m_per_s3),
        )


def _position(x: float, v: float, a: float, jerk: float, t: float) -> float:
    """Position after time t of constant jerk from (x, v, a)."""
    return x + t * (v + t * (0.5 * a + t * jerk / 6.0))


def _roots_in_open_interval(c2: float, c1: float, c0: float, upper: float) -> tuple[float, ...]:
    """Real roots of c2 t^2 + c1 t + c0 = 0 with 0 < t < upper."""
    if c2 == 0.0:
        roots = () if c1 == 0.0 else (-c0 / c1,)
    else:
        discriminant = c1 * c1 - 4.0 * c2 * c0
        if discriminant < 0.0:
            return ()
        # Numerically stable pair (no cancellation between -c1 and sqrt).
        q = -0.5 * (c1 + math.copysign(math.sqrt(discriminant), c1))
        roots = (q / c2,) if q == 0.0 else (q / c2, c0 / q)
    return tuple(r for r in roots if 0.0 < r < upper)


def _fault_state(v0: float, a_m: float, nan_speed_m_per_s: float) -> tuple[float, float]:
    """Worst-case (v0, a0) substituted when an input is not finite."""
    nan_speed_m_per_s = require_non_negative("nan_speed_m_per_s", nan_speed_m_per_s)
    if math.isfinite(v0):
        return max(v0, nan_speed_m_per_s), a_m
    return nan_speed_m_per_s, a_m


def _continuous_stop_phases(
    v0: float, a0: float, a_m: float, j_m: float
) -> tuple[float, float, float, float]:
    """Time-optimal stop from (v0, a0), |a0| <= a_m, to v = a = 0.

    Returns (s, t1, t2, t3): the phase jerks are (s j_m, 0, -s j_m) and the
    plateau acceleration is -s a_m. s = -1 is a braking stop, s = +1 one
    that must push forward first (the velocity undershoots below zero).
    Derivation for s = -1 (s = +1 is its mirror image v -> -v, a -> -a):
    ramping a0 to the peak -A with jerk -j_m changes the velocity by
    (a0^2 - A^2) / (2 j_m), holding -A for t2 by -A t2, and ramping back to
    a = 0 by -A^2 / (2 j_m). Ending at v = 0 requires
    v0 + a0^2 / (2 j_m) - A^2 / j_m - A t2 = 0, so without a plateau
    A = sqrt(j_m v0 + a0^2 / 2), else A = a_m and t2 follows.
    """
    # Sign of the velocity reached by ramping the acceleration straight to 0.
    if v0 + a0 * abs(a0) / (2.0 * j_m) >= 0.0:
        s = -1.0
    else:
        s = 1.0
        v0, a0 = -v0, -a0
    peak_squared = j_m * v0 + 0.5 * a0 * a0
    if peak_squared > a_m * a_m:
        peak = a_m
        t2 = (peak_squared - a_m * a_m) / (j_m * a_m)
    else:
        # max(): v0 + a0 |a0| / (2 j_m) ~ 0 can leave a tiny negative value.
        peak = math.sqrt(max(peak_squared, 0.0))
        t2 = 0.0
    # max(): the exact value is >= 0 (A >= -a0 follows from the branch test).
    t1 = max((a0 + peak) / j_m, 0.0)
    return s, t1, t2, peak / j_m


def _continuous_stop_scalars(v0: float, a0: float, a_m: float, j_m: float) -> tuple[float, float]:
    """(t_b, forward travel) of the stop from |a0| <= a_m, plain floats.

    Forward travel without sampling the profile (see _continuous_stop_phases
    for the phases). In the braking case (s = -1) the velocity is positive
    from the end of phase 1 on and only rises through zero (a minimum of x)
    earlier, so sup x = max(x0, x(t_b)). In the mirrored case (s = +1) the
    velocity is negative after its first zero, which lies in phase 1, so
    sup x = x at that zero when v0 > 0 and x0 otherwise.
    """
    s, t1, t2, t3 = _continuous_stop_phases(v0, a0, a_m, j_m)
    t_b = t1 + t2 + t3
    if s < 0.0:
        v1 = v0 + t1 * (a0 - 0.5 * j_m * t1)
        peak = t3 * j_m
        x_end = (
            t1 * (v0 + t1 * (0.5 * a0 - t1 * j_m / 6.0))
            + t2 * (v1 - 0.5 * peak * t2)
            + peak * t3 * t3 / 6.0
        )
        return t_b, max(x_end, 0.0)
    if v0 <= 0.0:
        return t_b, 0.0
    # First zero of v0 + a0 t + j_m t^2 / 2 (a0 < 0 here).
    t_zero = _first_zero_crossing_s(v0, a0, j_m)
    return t_b, max(t_zero * (v0 + t_zero * (0.5 * a0 + t_zero * j_m / 6.0)), 0.0)


def _first_zero_crossing_s(v0: float, a0: float, jerk: float) -> float:
    """First t > 0 with v0 + a0 t + jerk t^2 / 2 = 0, for v0 > 0 > a0.

    Written as 2 v0 / (-a0 + sqrt(a0^2 - 2 jerk v0)) to avoid cancellation;
    the callers guarantee a real root (max() only absorbs rounding).
    """
    return 2.0 * v0 / (-a0 + math.sqrt(max(a0 * a0 - 2.0 * jerk * v0, 0.0)))


def _stop_scalars(v0: float, a0: float, a_m: float, j_m: float, clip: bool) -> tuple[float, float]:
    """(t_b, forward travel) of the continuous stop from any finite (v0, a0).

    For |a0| > a_m either clips a0 (``clip``) or, as Ruckig does, first ramps
    a0 back to the nearest limit with full jerk (a "pre-brake" phase) and
    stops from there. During the pre-brake the acceleration keeps its sign,
    so v is monotone and x can only peak where v falls through zero.
    """
    if -a_m <= a0 <= a_m:
        return _continuous_stop_scalars(v0, a0, a_m, j_m)
    if clip:
        return _continuous_stop_scalars(v0, a_m if a0 > 0.0 else -a_m, a_m, j_m)
    if a0 > a_m:
        limit, jerk = a_m, -j_m
    else:
        limit, jerk = -a_m, j_m
    t_pre = (a0 - limit) / -jerk
    v1 = v0 + 0.5 * t_pre * (a0 + limit)
    x1 = t_pre * (v0 + t_pre * (0.5 * a0 + t_pre * jerk / 6.0))
    t_main, travel_main = _continuous_stop_scalars(v1, limit, a_m, j_m)
    if v0 > 0.0 > v1:
        # v falls through zero during the pre-brake (only for a0 < -a_m);
        # afterwards (v1 < 0, a = -a_m) the robot only moves away.
        t_zero = _first_zero_crossing_s(v0, a0, jerk)
        sup_x = t_zero * (v0 + t_zero * (0.5 * a0 + t_zero * jerk / 6.0))
        return t_pre + t_main, max(sup_x, 0.0)
    return t_pre + t_main, max(x1 + travel_main, 0.0)


def _control_period_count(t_b: float, control_period_s: float) -> int:
    """Eq. (9): n_b = ceil(t_b / T_R), for t_b > 0 and T_R > 0.

    A ratio t_b / T_R within _CEIL_RELATIVE_TOLERANCE of an integer counts as
    that integer, so floating-point noise never adds a period.
    """
    ratio = t_b / control_period_s
    if not ratio <= _MAX_EXACT_PERIOD_COUNT:
        raise ValueError(f"t_b / T_R = {ratio!r} is out of range: it must be <= 2^52")
    nearest = round(ratio)
    if nearest >= 1 and abs(ratio - nearest) <= _CEIL_RELATIVE_TOLERANCE * ratio:
        return nearest
    return math.ceil(ratio)


def _sampled_time_scale(t_b: float, control_period_s: float) -> float:
    """Eq. (9): stretch factor n_b T_R / t_b, see _control_period_count.

    Returns 1 for continuous time (T_R = 0) or a zero-length stop. The factor
    is kept >= 1 (the ceil tolerance can make n_b T_R a hair below t_b) so
    that sampling never shortens the bubble. A stop shorter than
    ``_NEGLIGIBLE_STOP_TIME_S`` counts as zero-length: stretching a
    (sub)denormal duration to a whole period would overflow the factor, and
    such a stop covers no distance anyway.
    """
    if control_period_s <= 0.0 or t_b <= _NEGLIGIBLE_STOP_TIME_S:
        return 1.0
    if t_b > _MAX_EXACT_PERIOD_COUNT * control_period_s:
        # n_b T_R / t_b <= 1 + T_R / t_b, and both are 1 to within 2^-52.
        return 1.0 + control_period_s / t_b
    # _control_period_count, inlined (this runs every tick); its range check
    # cannot fail here (t_b <= 2^52 T_R).
    ratio = t_b / control_period_s
    nearest = round(ratio)
    if nearest >= 1 and abs(ratio - nearest) <= _CEIL_RELATIVE_TOLERANCE * ratio:
        n_b = nearest
    else:
        n_b = math.ceil(ratio)
    return max(n_b * control_period_s / t_b, 1.0)


def _beyond_exact_range(v0: float, a0: float, a_m: float, j_m: float) -> bool:
    """True when (v0, a0) is too large for the closed forms (see _EXACT_RANGE)."""
    return abs(a0) > _EXACT_RANGE * a_m or abs(v0) > _EXACT_RANGE * (a_m * (a_m / j_m))


def _forward_speed_bound(v0: float, a0: float, j_m: float) -> float:
    """U = max(v0, 0) + max(a0, 0)^2 / (2 j_m) >= the forward speed of the stop."""
    rise = a0 * (a0 / (2.0 * j_m)) if a0 > 0.0 else 0.0
    return max(v0, 0.0) + rise


def _travel_bound_m(v0: float, a0: float, a_m: float, j_m: float, control_period_s: float) -> float:
    """Overflow-free upper bound of the sampled d_R (module doc); may be +inf."""
    speed = _forward_speed_bound(v0, a0, j_m)
    if speed <= 0.0:
        return 0.0
    forward_time_s = (abs(a0) + 2.0 * a_m) / j_m + 2.0 * (speed / a_m) + control_period_s
    # Both factors are >= 0 and not NaN: the product is finite or +inf.
    return speed * forward_time_s


def plan_stop(
    v0_m_per_s: float,
    a0_m_per_s2: float,
    limits: BrakingLimits,
    *,
    nan_speed_m_per_s: float = DEFAULT_NAN_SPEED_M_PER_S,
) -> BrakingProfile:
    """Plans the rapid-braking stop that defines d_R (Section III.B, Fig. 4).

    The time-optimal stop to v = a = 0 under |a| <= a_m (eq. (8)) and
    |jerk| <= j_m, then, if T_R > 0, stretched in time by n_b T_R / t_b with
    n_b = ceil(t_b / T_R) (eq. (9)) so that it ends on a control period.

    Args:
        v0_m_per_s: current velocity along the approach direction, m/s.
        a0_m_per_s2: current acceleration, m/s^2. If |a0| > a_m it is handled
            as ``limits.acceleration_beyond_limit`` says.
        limits: a_m, j_m, T_R and the out-of-limit acceleration policy.
        nan_speed_m_per_s: worst-case speed, m/s (>= 0), used when v0 or a0
            is not finite; then the stop starts from
            (max(v0, nan_speed_m_per_s), +a_m) (NaN/inf v0: nan_speed_m_per_s).

    Returns:
        The stop, relative to the current position; its ``forward_travel_m``
        is d_R (except on the fault path with T_R > 0, where
        :func:`braking_distance_m` adds a margin, see there). It has three
        phases (jerks s j_m, 0, -s j_m; some may last 0 s), preceded by a
        pre-brake phase when |a0| > a_m and the policy is "brake".
    """
    a_m = limits.max_acceleration_m_per_s2
    j_m = limits.max_jerk_m_per_s3
    v0 = float(v0_m_per_s)
    a0 = float(a0_m_per_s2)
    if not (math.isfinite(v0) and math.isfinite(a0)):
        v0, a0 = _fault_state(v0, a_m, nan_speed_m_per_s)
    if _beyond_exact_range(v0, a0, a_m, j_m):
        raise ValueError(
            f"(v0, a0) = ({v0!r}, {a0!r}) is out of range: a stop profile needs |v0| <="
            f" {_EXACT_RANGE:g} a_m^2 / j_m and |a0| <= {_EXACT_RANGE:g} a_m (use"
            " braking_distance_m for a bound on any input)"
        )
    durations: tuple[float, ...] = ()
    jerks: tuple[float, ...] = ()
    v_main, a_main = v0, a0
    if not -a_m <= a0 <= a_m:
        limit = a_m if a0 > 0.0 else -a_m
        if limits.acceleration_beyond_limit == "clip":
            a0 = a_main = limit
        else:
            jerk = -j_m if a0 > 0.0 else j_m
            t_pre = (a0 - limit) / -jerk
            durations, jerks = (t_pre,), (jerk,)
            v_main, a_main = v0 + 0.5 * t_pre * (a0 + limit), limit
    s, t1, t2, t3 = _continuous_stop_phases(v_main, a_main, a_m, j_m)
    profile = BrakingProfile(
        initial_velocity_m_per_s=v0,
        initial_acceleration_m_per_s2=a0,
        phase_durations_s=(*durations, t1, t2, t3),
        phase_jerks_m_per_s3=(*jerks, s * j_m, 0.0, -s * j_m),
    )
    scale = _sampled_time_scale(profile.duration_s, limits.control_period_s)
    return profile if scale == 1.0 else profile.time_scaled(scale)


def braking_distance_m(
    v0_m_per_s: float,
    a0_m_per_s2: float,
    limits: BrakingLimits,
    *,
    nan_speed_m_per_s: float = DEFAULT_NAN_SPEED_M_PER_S,
    max_acceleration_m_per_s2: float | None = None,
) -> float:
    """The robot's safety bubble d_R in eq. (7), the fast per-tick path.

    Equal to ``plan_stop(...).forward_travel_m`` (up to rounding) without
    building the profile: the forward excursion of the time-optimal
    jerk-limited stop, stretched to whole control periods by eq. (9).

    Fault path: if v0 or a0 is not finite, returns
    d_cont(v_w, a_m) + T_R (v_w + a_m^2 / (2 j_m)) with
    v_w = max(v0, nan_speed_m_per_s) (nan_speed_m_per_s for a non-finite v0)
    and d_cont the continuous-time d_R. The second term is the largest
    amount eq. (9) can add (peak speed times one period) for any state with
    |v0| <= v_w and |a0| <= a_m. It is needed because the sampled d_R is not
    monotone in (v0, a0) (the stretch factor n_b T_R / t_b drops after each
    period boundary), so d_R(v_w, +a_m) alone would not bound every such
    state; the continuous d_R is monotone, which makes the sum a bound.

    Args:
        v0_m_per_s: current (closing) velocity along the approach direction,
            m/s (Remarks 1, 2).
        a0_m_per_s2: current acceleration, m/s^2 (beyond +-a_m handled as
            ``limits.acceleration_beyond_limit`` says).
        limits: a_m (eq. (8)), j_m and T_R (eq. (9)).
        nan_speed_m_per_s: worst-case speed, m/s (>= 0), used only on the
            fault path (and only validated there, to keep the tick cheap).
        max_acceleration_m_per_s2: a_m of this tick (eq. 8 along the contact
            axis, F_m,u / m_u), m/s^2; None uses ``limits``. The caller
            guarantees it is finite and > 0 (``msea_drake.core.metric`` does);
            any such value is allowed, down to 5e-324 and up to 1.8e308.

    Returns:
        d_R, m: finite, >= 0 and <= ``MAX_BRAKING_DISTANCE_M`` (a stop longer
        than that, or too long for a float, saturates there); 0 when moving
        away (v0 <= 0 and a0 <= 0, Remark 1), > 0 for a closing motion.
    """
    v0 = float(v0_m_per_s)
    a0 = float(a0_m_per_s2)
    # Remark 1 shortcut; the bounds keep NaN and -inf for the fault path.
    if _NEGATIVE_INFINITY < v0 <= 0.0 and _NEGATIVE_INFINITY < a0 <= 0.0:
        return 0.0
    a_m = (
        limits.max_acceleration_m_per_s2
        if max_acceleration_m_per_s2 is None
        else max_acceleration_m_per_s2
    )
    j_m = limits.max_jerk_m_per_s3
    fault = not (math.isfinite(v0) and math.isfinite(a0))
    if fault:
        v0, a0 = _fault_state(v0, a_m, nan_speed_m_per_s)
    if _SCALE_MIN <= a_m <= _SCALE_MAX and _SCALE_MIN <= j_m <= _SCALE_MAX:
        travel = _sampled_travel_m(
            v0, a0, a_m, j_m, limits.control_period_s, limits.clip_acceleration, fault
        )
    else:
        _, travel = _decimal_stop(
            v0, a0, a_m, j_m, limits.control_period_s, limits.clip_acceleration, fault
        )
    if not travel <= MAX_BRAKING_DISTANCE_M:
        # Too long for the cap, +inf or NaN (an overflowed closed form or
        # bound: only ever from a stop far longer than the cap).
        return MAX_BRAKING_DISTANCE_M
    if travel <= 0.0 and (v0 > 0.0 or (v0 == 0.0 and a0 > 0.0)):
        # A closing motion always needs some room: never 0 by underflow.
        return _SMALLEST_DISTANCE_M
    return travel


def _sampled_travel_m(
    v0: float,
    a0: float,
    a_m: float,
    j_m: float,
    control_period_s: float,
    clip: bool,
    fault: bool,
) -> float:
    """d_R for finite (v0, a0) (the worst case on the fault path), any units.

    Exact (closed forms and eq. (9)) for limits within the scale window;
    beyond ``_EXACT_RANGE`` the bound of the module doc. May return +inf or
    NaN only when an intermediate overflows (the caller saturates it).
    """
    # _beyond_exact_range, inlined (this runs every tick).
    if abs(a0) > _EXACT_RANGE * a_m or abs(v0) > _EXACT_RANGE * (a_m * (a_m / j_m)):
        return _travel_bound_m(v0, a0, a_m, j_m, control_period_s)
    if fault:
        _, travel = _continuous_stop_scalars(v0, a0, a_m, j_m)
        return travel + control_period_s * (v0 + a_m * a_m / (2.0 * j_m))
    if -a_m <= a0 <= a_m:
        # _stop_scalars' first case, without its frame.
        t_b, travel = _continuous_stop_scalars(v0, a0, a_m, j_m)
    else:
        t_b, travel = _stop_scalars(v0, a0, a_m, j_m, clip)
    if control_period_s > 0.0:
        if t_b <= _NEGLIGIBLE_STOP_TIME_S:
            # Eq. (9) stretches it to one period, travel T_R / t_b <= U T_R.
            travel = max(travel, _forward_speed_bound(v0, a0, j_m) * control_period_s)
        elif travel > 0.0:
            # Uniform time stretch: distances scale by the same factor (eq. (9)).
            travel *= _sampled_time_scale(t_b, control_period_s)
    return travel


# Decimal arithmetic for limits outside the scale window: 40 digits and an
# exponent range far beyond any product of float inputs (|exponent| <= ~1e4).
_DECIMAL_CONTEXT = decimal.Context(prec=40, Emax=999_999, Emin=-999_999)
_DECIMAL_CEIL_TOLERANCE = decimal.Decimal(_CEIL_RELATIVE_TOLERANCE)


def _decimal_continuous_stop(
    v0: decimal.Decimal, a0: decimal.Decimal, a_m: decimal.Decimal, j_m: decimal.Decimal
) -> tuple[decimal.Decimal, decimal.Decimal]:
    """_continuous_stop_scalars (with its phases) in Decimal, |a0| <= a_m."""
    sign_v, sign_a = v0, a0
    braking = v0 + a0 * abs(a0) / (2 * j_m) >= 0
    if not braking:
        sign_v, sign_a = -v0, -a0
    peak_squared = j_m * sign_v + sign_a * sign_a / 2
    if peak_squared > a_m * a_m:
        peak = a_m
        t2 = (peak_squared - a_m * a_m) / (j_m * a_m)
    else:
        peak = max(peak_squared, decimal.Decimal(0)).sqrt()
        t2 = decimal.Decimal(0)
    t1 = max((sign_a + peak) / j_m, decimal.Decimal(0))
    t3 = peak / j_m
    t_b = t1 + t2 + t3
    zero = decimal.Decimal(0)
    if braking:
        v1 = v0 + t1 * (a0 - j_m * t1 / 2)
        jerk_peak = t3 * j_m
        x_end = (
            t1 * (v0 + t1 * (a0 / 2 - t1 * j_m / 6))
            + t2 * (v1 - jerk_peak * t2 / 2)
            + jerk_peak * t3 * t3 / 6
        )
        return t_b, max(x_end, zero)
    if v0 <= 0:
        return t_b, zero
    t_zero = _decimal_first_zero_crossing(v0, a0, j_m)
    return t_b, max(t_zero * (v0 + t_zero * (a0 / 2 + t_zero * j_m / 6)), zero)


def _decimal_first_zero_crossing(
    v0: decimal.Decimal, a0: decimal.Decimal, jerk: decimal.Decimal
) -> decimal.Decimal:
    """_first_zero_crossing_s in Decimal (v0 > 0 > a0)."""
    return 2 * v0 / (-a0 + max(a0 * a0 - 2 * jerk * v0, decimal.Decimal(0)).sqrt())


def _decimal_stop(
    v0_m_per_s: float,
    a0_m_per_s2: float,
    a_m_m_per_s2: float,
    j_m_m_per_s3: float,
    control_period_s: float,
    clip: bool,
    fault: bool,
) -> tuple[float, float]:
    """(sampled stop time, sampled d_R) in Decimal, for any finite inputs.

    The same closed forms as the float path (_stop_scalars, the fault path's
    margin and eq. (9)), evaluated where no product can overflow or
    underflow; the float results may be +inf or 0 (the caller saturates).
    """
    with decimal.localcontext(_DECIMAL_CONTEXT):
        v0, a0, a_m, j_m, period = (
            decimal.Decimal(x)
            for x in (v0_m_per_s, a0_m_per_s2, a_m_m_per_s2, j_m_m_per_s3, control_period_s)
        )
        zero = decimal.Decimal(0)
        if fault or -a_m <= a0 <= a_m or clip:
            if not -a_m <= a0 <= a_m:
                a0 = a_m if a0 > 0 else -a_m
            t_b, travel = _decimal_continuous_stop(v0, a0, a_m, j_m)
        else:
            limit, jerk = (a_m, -j_m) if a0 > a_m else (-a_m, j_m)
            t_pre = (a0 - limit) / -jerk
            v1 = v0 + t_pre * (a0 + limit) / 2
            x1 = t_pre * (v0 + t_pre * (a0 / 2 + t_pre * jerk / 6))
            t_main, travel_main = _decimal_continuous_stop(v1, limit, a_m, j_m)
            t_b = t_pre + t_main
            if v0 > 0 > v1:
                t_zero = _decimal_first_zero_crossing(v0, a0, jerk)
                travel = max(t_zero * (v0 + t_zero * (a0 / 2 + t_zero * jerk / 6)), zero)
            else:
                travel = max(x1 + travel_main, zero)
        if fault:
            # The bound of braking_distance_m's fault path (peak speed x T_R).
            travel += period * (v0 + a_m * a_m / (2 * j_m))
        if period > 0 and t_b > 0:
            ratio = t_b / period
            nearest = ratio.to_integral_value(decimal.ROUND_HALF_EVEN)
            if nearest >= 1 and abs(ratio - nearest) <= _DECIMAL_CEIL_TOLERANCE * ratio:
                count = nearest
            else:
                count = ratio.to_integral_value(decimal.ROUND_CEILING)
            sampled_time = count * period
            if not fault:
                travel *= max(sampled_time / t_b, decimal.Decimal(1))
            t_b = sampled_time
        return float(t_b), float(travel)


def braking_time_s(
    v0_m_per_s: float,
    a0_m_per_s2: float,
    limits: BrakingLimits,
    *,
    nan_speed_m_per_s: float = DEFAULT_NAN_SPEED_M_PER_S,
) -> float:
    """Duration of the rapid-braking stop, rounded to control periods (eq. (9)).

    Unlike d_R this is not zeroed when moving away: it is the real time the
    stop to v = a = 0 takes, n_b T_R when T_R > 0 (which the ceil tolerance
    of eq. (9) lets fall below the continuous t_b by at most 1e-12
    relative). On the fault path it is
    the stop time from (v_w, +a_m) (see :func:`braking_distance_m`), which
    bounds the stop time of every state with |v0| <= v_w, |a0| <= a_m
    because t_b is non-decreasing in v0 and a0 on the braking side and
    symmetric under (v, a) -> (-v, -a).

    Args:
        v0_m_per_s: current velocity, m/s.
        a0_m_per_s2: current acceleration, m/s^2.
        limits: a_m, j_m, T_R and the out-of-limit acceleration policy.
        nan_speed_m_per_s: worst-case speed, m/s (>= 0), fault path only.

    Returns:
        t_b, s: finite, >= 0 and <= ``MAX_BRAKING_TIME_S`` (a longer stop,
        or one whose closed form overflows with extreme limits, saturates
        there).
    """
    a_m = limits.max_acceleration_m_per_s2
    v0 = float(v0_m_per_s)
    a0 = float(a0_m_per_s2)
    j_m = limits.max_jerk_m_per_s3
    if not (math.isfinite(v0) and math.isfinite(a0)):
        v0, a0 = _fault_state(v0, a_m, nan_speed_m_per_s)
    control_period_s = limits.control_period_s
    clip = limits.clip_acceleration
    if _SCALE_MIN <= a_m <= _SCALE_MAX and _SCALE_MIN <= j_m <= _SCALE_MAX:
        t_b = _sampled_stop_time_s(v0, a0, a_m, j_m, control_period_s, clip)
    else:
        t_b, _ = _decimal_stop(v0, a0, a_m, j_m, control_period_s, clip, False)
    # +inf, a period beyond the cap, or NaN from an overflowed intermediate.
    return t_b if t_b <= MAX_BRAKING_TIME_S else MAX_BRAKING_TIME_S


def _stop_time_bound_s(v0: float, a0: float, a_m: float, j_m: float, control_period_s: float):
    """Bound of the stop time (module doc), by the (v, a) -> (-v, -a) symmetry
    for either direction; finite or +inf."""
    speed = abs(v0) + a0 * (a0 / (2.0 * j_m))
    return (abs(a0) + 2.0 * a_m) / j_m + 2.0 * (speed / a_m) + control_period_s


def _sampled_stop_time_s(
    v0: float, a0: float, a_m: float, j_m: float, control_period_s: float, clip: bool
) -> float:
    """braking_time_s for finite (v0, a0) in any units; may be +inf or NaN."""
    if _beyond_exact_range(v0, a0, a_m, j_m):
        return _stop_time_bound_s(v0, a0, a_m, j_m, control_period_s)
    t_b, _ = _stop_scalars(v0, a0, a_m, j_m, clip)
    if not t_b <= MAX_BRAKING_TIME_S or control_period_s <= 0.0 or t_b <= 0.0:
        return t_b
    if t_b > _MAX_EXACT_PERIOD_COUNT * control_period_s:
        return t_b + control_period_s
    # Exactly n_b T_R (no t_b * scale rounding), so equal period counts give
    # equal times.
    return _control_period_count(t_b, control_period_s) * control_period_s
