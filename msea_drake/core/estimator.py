"""Range estimate from exteroception with a 3-sigma margin, eq. (11).

The paper (Section III.D) estimates the robot-obstacle distance from a short
"directional window" of the last l + 1 range samples and subtracts three
standard deviations, so that the estimate is not larger than the true distance
with 99.7 % probability:

    d_S(t_k) = dbar_S(t_k) - 3 sigma(t_k),   t_k in [t_h, t_h + T_s)      (11)

Reading fixed by interpretation.md ("d_S, eq. (11)"):

* ``mode="line_fit"`` (default): fit a least-squares line r(t) = a + b t to the
  window. dbar_S is the line's value at the newest sample time, sigma comes
  from the fit residuals, sigma^2 = SSR / (n - 2), and the closing speed is
  -b (Remark 2: relative velocity from the range signal).
* ``mode="mean"`` (option, the literal eq. (11)): dbar_S is the raw window
  mean and sigma the sample standard deviation of the window (ddof = 1). On a
  moving target that standard deviation also contains the motion trend, so
  this mode is more conservative while the gap changes and jumps up when the
  motion stops (see ``RangeEstimate`` and the tests). The closing speed is the
  same line slope as in ``line_fit``.

DEVIATION (noise floor): in both modes sigma = max(sigma_window,
noise_sigma_floor_m). With the default 5-sample window the residual sigma has
only n - 2 = 3 degrees of freedom, so (line value - true value) / sigma_hat is
Student-t distributed and "- 3 sigma_hat" bounds the true distance in only
~98.5 % of the samples (P(t_3 > 3 / sqrt(0.6)) = 1.52 %), not the 99.7 % the
paper intends. Using the sensor's rated noise as a floor restores (and
exceeds: 99.995 % for Gaussian noise at the rated sigma) the paper's intent.
Set ``noise_sigma_floor_m=0`` to get the pure eq. (11) estimate.

Sample-and-hold (eq. (11): constant for t in [t_h, t_h + T_s)) is the
caller's job: push a sample once per sensor period and hold the estimate in
between. Everything here is pure float arithmetic so that it can run in a
1 kHz loop; the same code path serves the stateful ``RangeEstimator`` (real
control loops) and a Drake LeafSystem that keeps the window in a flat
discrete-state vector (``window_to_vector`` / ``window_from_vector``).

Window representation: two equally long tuples ``times_s`` and ``ranges_m``
of length ``window_size`` plus an integer ``count``. The valid samples are the
last ``count`` entries, oldest first and newest last; the leading entries are
unused (finite filler, 0.0 in an empty window).

Sample policy of ``push_to_window`` (documented fail-safe choices):

* ``valid=False``, a NaN range or a non-finite time: the sample is ignored.
* ``+inf`` range: "no return within the sensor's range" (the ROS REP 117 and
  Drake ``DepthSensor`` ``kTooFar`` convention). It is a real observation
  ("nothing closer than d_P"), so it is stored as the out-of-range cap
  ``EstimatorParams.range_cap_m`` instead of being ignored; ignoring it would
  make an empty scene look like a dead sensor and trigger the fail-safe stop.
* ``-inf`` range: "too close to measure" (REP 117) is stored as 0.0, the
  safe side, and so is any negative finite range: a distance is never
  negative, and an unclipped glitch of, say, -1e30 m made the line fit
  cancel to a huge positive distance (7e17 m, issue 8).
* Finite ranges are clipped to ``range_cap_m`` = d_P + 3 sigma_floor + 1 mm:
  beyond the perception range d_P the sensor is not trusted (Section III.D),
  and the cap keeps an obstacle that enters the range from producing a huge
  spurious closing speed. A window of capped samples yields d_S > d_P, i.e.
  "not perceived" in the sense of Remark 4.
* A sample that is not newer than the newest one in the window (duplicate or
  out-of-order delivery) is ignored.
* A sample that arrives more than ``max_sample_age_s`` after the newest one
  restarts the window: data older than that describes another situation.

Fail-safe policy of ``estimate_at_time`` / ``RangeEstimator.estimate``: with an
empty window, or when the newest sample is older than ``max_sample_age_s``,
the estimate is ``FAIL_SAFE_ESTIMATE``: distance 0.0 m (an unknown obstacle may
be adjacent, so the safety metric drives the robot to brake), closing speed
0.0 m/s, num_samples 0. Any non-finite intermediate result also gives the
fail-safe estimate, so the output is never NaN or infinite.

Unseen is not free, but bounded (``unseen_distance_m``, issue 29): an
estimate whose newest sample is stale is not read as "adjacent" at once. Its
distance is the last one, at most d_P, less what the gap can have closed
since that sample: (v_h + the robot's approach speed) times the sample's age,
never below 0, with v_h = ``EstimatorParams.unseen_human_speed_m_per_s``
(ISO 13855's 2.0 m/s bound on a hand's approach speed by default). Without
an estimate (an empty window, a non-finite one) the distance is 0 as before.
Measured why (docs/interpretation.md, "A stale estimate"): with one sample
lost in ten at T_s = 24 ms and a staleness limit of 30 ms, parts of the
person 0.3 m away read as adjacent for 18 ms at a time; each became the
critical obstacle and took the law's axis from the hand it was pressing
(the whole-body search's worst trial: 98.2 N against IC's 60.9 N, E_III
18.6 E_SAFE along the abdomen's axis). ``unseen_human_speed_m_per_s=None``
restores the immediate fail-safe.
"""

import dataclasses
import functools
import math
from collections.abc import Sequence
from typing import NamedTuple

from msea_drake.core.validation import (
    require_choice,
    require_int_at_least,
    require_non_negative,
    require_positive,
)

ESTIMATOR_MODES = ("line_fit", "mean")

# Number of standard deviations subtracted in eq. (11).
SIGMA_MULTIPLIER = 3.0

# Added to the out-of-range cap so that a window of capped samples gives
# d_S strictly above d_P despite float rounding (1 mm is far below any range
# sensor's resolution and only matters beyond the perception range).
_OUT_OF_RANGE_MARGIN_M = 1.0e-3

# NamedTuples of every tick built by tuple.__new__ (C): the generated
# constructor is one more Python frame.
_new_tuple = tuple.__new__

# Tolerance of the staleness and gap tests: sample times built as k * T_s in
# floating point differ from exact multiples by far less than 1 ns.
_TIME_TOLERANCE_S = 1.0e-9


class RangeEstimate(NamedTuple):
    """Output of eq. (11) for one window.

    Attributes:
        distance_m: d_S, the 3-sigma lower estimate of the robot-obstacle
            distance at the newest sample time, in m. 0.0 in the fail-safe
            estimate. Not clipped at d_P (the metric applies min(d_S, d_P)).
        closing_speed_m_per_s: minus the slope of the least-squares line
            through the window, in m/s; positive when the gap shrinks. It
            estimates the rate at the window's mean sample time (for the
            default 5 samples at T_s: 2 T_s before the newest sample).
        sigma_m: the sigma used in eq. (11), max(window sigma, noise floor),
            in m.
        num_samples: number of samples the estimate used; 0 for the fail-safe
            estimate. With 1 sample the closing speed is 0.0 and the caller
            should fall back to the robot's own speed (Remark 4).
    """

    distance_m: float
    closing_speed_m_per_s: float
    sigma_m: float
    num_samples: int


FAIL_SAFE_ESTIMATE = RangeEstimate(
    distance_m=0.0, closing_speed_m_per_s=0.0, sigma_m=0.0, num_samples=0
)
"""Returned without data or with stale data: unknown obstacle, possibly adjacent."""


Window = tuple[tuple[float, ...], tuple[float, ...], int]
"""(times_s, ranges_m, count): see the module docstring."""


@dataclasses.dataclass(frozen=True)
class EstimatorParams:
    """Parameters of the range estimator, eq. (11).

    Attributes:
        sample_period_s: T_s, the exteroceptive sensor's sampling period, in s
            (> 0). Default 20 ms (interpretation.md, Section V defaults).
        window_size: number of samples in the directional window, l + 1
            (integer >= 2). Default 5 (l = 4).
        noise_sigma_floor_m: the sensor's rated range noise (1 sigma), in m
            (>= 0), used as a lower bound of sigma (DEVIATION, see the module
            docstring). Default 5 mm.
        perception_range_m: d_P, the maximum perception distance, in m (> 0).
            Readings beyond it are capped at ``range_cap_m``. Default 1.5 m.
        mode: "line_fit" (default) or "mean" (literal eq. (11)).
        max_sample_age_s: age after which the newest sample is stale and the
            estimate falls back to the fail-safe, in s (>= sample_period_s).
            None (default) means 3 * sample_period_s: two consecutive missing
            samples are tolerated, the third one is not.
        unseen_human_speed_m_per_s: v_h (m/s, finite, >= 0) of
            ``unseen_distance_m``: a stale estimate's distance shrinks at
            v_h plus the robot's approach speed from its newest sample on.
            Default 2.0 (ISO 13855's hand and arm approach speed). None: a
            stale estimate reads 0 m (adjacent) at once.
    """

    sample_period_s: float = 0.02
    window_size: int = 5
    noise_sigma_floor_m: float = 0.005
    perception_range_m: float = 1.5
    mode: str = "line_fit"
    max_sample_age_s: float | None = None
    unseen_human_speed_m_per_s: float | None = 2.0

    def __post_init__(self) -> None:
        sample_period_s = require_positive("sample_period_s", self.sample_period_s)
        object.__setattr__(self, "sample_period_s", sample_period_s)
        object.__setattr__(
            self,
            "window_size",
            require_int_at_least("window_size", self.window_size, 2),
        )
        object.__setattr__(
            self,
            "noise_sigma_floor_m",
            require_non_negative("noise_sigma_floor_m", self.noise_sigma_floor_m),
        )
        object.__setattr__(
            self,
            "perception_range_m",
            require_positive("perception_range_m", self.perception_range_m),
        )
        require_choice("mode", self.mode, ESTIMATOR_MODES)
        if self.max_sample_age_s is None:
            max_sample_age_s = 3.0 * sample_period_s
        else:
            max_sample_age_s = require_positive("max_sample_age_s", self.max_sample_age_s)
            if max_sample_age_s < sample_period_s:
                raise ValueError(
                    f"max_sample_age_s = {max_sample_age_s!r} is out of range: it must"
                    f" be >= sample_period_s = {sample_period_s!r}"
                )
        object.__setattr__(self, "max_sample_age_s", max_sample_age_s)
        if self.unseen_human_speed_m_per_s is not None:
            object.__setattr__(
                self,
                "unseen_human_speed_m_per_s",
                require_non_negative("unseen_human_speed_m_per_s", self.unseen_human_speed_m_per_s),
            )

    @functools.cached_property
    def range_cap_m(self) -> float:
        """Value stored for readings beyond the perception range, in m.

        d_P + 3 sigma_floor + 1 mm, so that a window of capped readings gives
        d_S > d_P ("not perceived", Remark 4). Computed once per params
        object (the estimator reads it every tick; cached_property writes the
        instance ``__dict__``, which a frozen dataclass allows).
        """
        return (
            self.perception_range_m
            + SIGMA_MULTIPLIER * self.noise_sigma_floor_m
            + _OUT_OF_RANGE_MARGIN_M
        )


def estimate_from_window(
    times_s: Sequence[float],
    ranges_m: Sequence[float],
    count: int,
    params: EstimatorParams,
) -> RangeEstimate:
    """Evaluates eq. (11) on the last ``count`` samples of a window.

    Pure float arithmetic (two short passes over the window); pass plain
    tuples or lists (convert numpy arrays with ``.tolist()``, indexing numpy
    scalars is several times slower).

    Args:
        times_s: sample times in s, strictly increasing, newest last.
        ranges_m: range readings in m, same length as ``times_s``.
        count: number of valid samples at the end of the sequences (>= 0).
        params: estimator parameters (``mode``, ``noise_sigma_floor_m``).

    Returns:
        The estimate. 0 samples, or any non-finite result (e.g. NaN in the
        window), give ``FAIL_SAFE_ESTIMATE``. 1 sample gives d_S = r - 3
        sigma_floor with closing speed 0.0. With 2 samples the line fit has
        no residual (sigma = sigma_floor).

    Raises:
        ValueError: if ``count`` exceeds the length of either sequence (a
            programming error, not a runtime fault).
    """
    n = int(count)
    if n <= 0:
        return FAIL_SAFE_ESTIMATE
    length = len(times_s)
    if n > length or n > len(ranges_m):
        raise ValueError(
            f"count = {count!r} is out of range: it must be <= the window length"
            f" ({length} times, {len(ranges_m)} ranges)"
        )
    sigma_floor_m = params.noise_sigma_floor_m
    if n == 1:
        range_m = ranges_m[-1]
        if not 0.0 <= range_m <= params.range_cap_m:
            range_m = _clip_range(range_m, params.range_cap_m)
        distance_m = range_m - SIGMA_MULTIPLIER * sigma_floor_m
        if not math.isfinite(distance_m):
            return FAIL_SAFE_ESTIMATE
        return RangeEstimate(float(distance_m), 0.0, sigma_floor_m, 1)

    first = length - n
    times = times_s[first:]
    # A window handed in from outside (e.g. a Drake state vector) gets the
    # push policy's clipping too: ranges in [0, range_cap_m] keep every sum
    # below bounded and free of cancellation. min() and max() (C) test the
    # whole window at once; a NaN they let through stays NaN either way.
    range_cap_m = params.range_cap_m
    ranges = ranges_m[len(ranges_m) - n :]
    if not (0.0 <= min(ranges) and max(ranges) <= range_cap_m):
        ranges = [
            range_m if 0.0 <= range_m <= range_cap_m else _clip_range(range_m, range_cap_m)
            for range_m in ranges
        ]
    newest_time_s = times[-1]
    line_fit = params.mode == "line_fit"
    if n == 2 and line_fit:
        # The line through two points is exact at the newest one.
        dt_s = newest_time_s - times[0]
        slope_m_per_s = (ranges[1] - ranges[0]) / dt_s if dt_s > 0.0 else 0.0
        return _checked_estimate(
            ranges[1] - SIGMA_MULTIPLIER * sigma_floor_m, -slope_m_per_s, sigma_floor_m, n
        )
    inverse_n = 1.0 / n
    # Times relative to the newest sample keep the fit well conditioned at
    # large absolute times (and cannot overflow); the line's value "now" is
    # then its intercept. (sum() itself, not a loop: the same rounding on
    # every Python version.)
    mean_tau_s = sum([time_s - newest_time_s for time_s in times]) * inverse_n
    mean_range_m = sum(ranges) * inverse_n
    mean_time_s = newest_time_s + mean_tau_s
    s_tt = 0.0
    s_tr = 0.0
    for time_s, range_m in zip(times, ranges, strict=True):
        dt = time_s - mean_time_s
        s_tt += dt * dt
        s_tr += dt * (range_m - mean_range_m)
    slope_m_per_s = s_tr / s_tt if s_tt > 0.0 else 0.0

    if line_fit:
        center_m = mean_range_m - slope_m_per_s * mean_tau_s
        if n > 2:
            ssr = 0.0
            for time_s, range_m in zip(times, ranges, strict=True):
                residual = range_m - mean_range_m - slope_m_per_s * (time_s - mean_time_s)
                ssr += residual * residual
            sigma_window_m = math.sqrt(ssr / (n - 2))
        else:
            sigma_window_m = 0.0
    else:  # "mean": literal eq. (11), raw window mean and sample std (ddof=1).
        center_m = mean_range_m
        s_rr = 0.0
        for range_m in ranges:
            deviation = range_m - mean_range_m
            s_rr += deviation * deviation
        sigma_window_m = math.sqrt(s_rr / (n - 1))

    # DEVIATION: the rated sensor noise floors sigma (module docstring).
    sigma_m = sigma_window_m if sigma_window_m > sigma_floor_m else sigma_floor_m
    # _checked_estimate inlined (this runs every tick).
    distance_m = center_m - SIGMA_MULTIPLIER * sigma_m
    closing_speed_m_per_s = -slope_m_per_s
    if not (
        math.isfinite(distance_m)
        and math.isfinite(closing_speed_m_per_s)
        and math.isfinite(sigma_m)
    ):
        return FAIL_SAFE_ESTIMATE
    return _new_tuple(
        RangeEstimate, (float(distance_m), float(closing_speed_m_per_s), float(sigma_m), n)
    )


def _clip_range(range_m: float, range_cap_m: float) -> float:
    """Clips a finite stored range into [0, cap] as the push policy would.

    A non-finite value cannot come from ``push_to_window`` (it maps +-inf to
    the cap or 0): in a window it means corrupted state, so it is returned
    as NaN and the estimate falls back to ``FAIL_SAFE_ESTIMATE``.
    """
    if not math.isfinite(range_m):
        return math.nan
    if range_m > range_cap_m:
        return range_cap_m
    return 0.0  # negative: adjacent, the safe side.


def _checked_estimate(
    distance_m: float, closing_speed_m_per_s: float, sigma_m: float, n: int
) -> RangeEstimate:
    """The estimate, or the fail-safe one if any part is not finite."""
    if not (
        math.isfinite(distance_m)
        and math.isfinite(closing_speed_m_per_s)
        and math.isfinite(sigma_m)
    ):
        return FAIL_SAFE_ESTIMATE
    return RangeEstimate(float(distance_m), float(closing_speed_m_per_s), float(sigma_m), n)


def estimate_at_time(
    times_s: Sequence[float],
    ranges_m: Sequence[float],
    count: int,
    now_s: float,
    params: EstimatorParams,
) -> RangeEstimate:
    """Eq. (11) with the staleness check: the one entry point for callers.

    Args:
        times_s: window sample times in s (see ``estimate_from_window``).
        ranges_m: window range readings in m.
        count: number of valid samples at the end of the window.
        now_s: current time in s.
        params: estimator parameters.

    Returns:
        ``FAIL_SAFE_ESTIMATE`` when the window is empty or the newest sample
        is older than ``params.max_sample_age_s`` at ``now_s`` (or ``now_s``
        is NaN); otherwise ``estimate_from_window``. A newest sample later
        than ``now_s`` is not stale.
    """
    if count <= 0:
        return FAIL_SAFE_ESTIMATE
    age_s = now_s - times_s[-1]
    if not age_s <= params.max_sample_age_s + _TIME_TOLERANCE_S:
        return FAIL_SAFE_ESTIMATE
    return estimate_from_window(times_s, ranges_m, count, params)


def unseen_distance_m(
    distance_estimate_m: float,
    num_samples: float,
    sample_age_s: float,
    robot_speed_m_per_s: float,
    params: EstimatorParams,
) -> float:
    """The distance (m) read from an estimate that is not fresh (module doc).

    For a held estimate older than ``params.max_sample_age_s``: max(0,
    min(d_S, d_P) - (v_h + max(v_R, 0)) age), v_h =
    ``params.unseen_human_speed_m_per_s``. The robot's approach speed is
    this tick's, standing in for its mean over the unseen time (the sample
    ages this applies to are a few sensor periods).

    Args:
        distance_estimate_m: the held d_S (m).
        num_samples: samples behind it (< 1, NaN or inf: no estimate).
        sample_age_s: time since its newest sample (s).
        robot_speed_m_per_s: the robot's velocity towards the obstacle (m/s);
            a non-finite value counts as 1000 m/s.
        params: d_P and v_h.

    Returns:
        The distance, in [0, d_P]: 0 without a usable estimate, without a
        finite age, or with ``unseen_human_speed_m_per_s`` None.
    """
    speed_bound = params.unseen_human_speed_m_per_s
    if (
        speed_bound is None
        or not 1 <= num_samples < math.inf
        or not math.isfinite(distance_estimate_m)
        or not 0.0 <= sample_age_s < math.inf
    ):
        return 0.0
    # NaN and +inf count as 1000 m/s (the metric's clip), a receding robot as 0.
    approach = robot_speed_m_per_s if robot_speed_m_per_s < 1000.0 else 1000.0
    closing = speed_bound + (approach if approach > 0.0 else 0.0)
    distance = min(distance_estimate_m, params.perception_range_m) - closing * sample_age_s
    return distance if distance > 0.0 else 0.0


def empty_window(window_size: int) -> Window:
    """Returns an empty window of ``window_size`` slots (all filler 0.0)."""
    filler = (0.0,) * int(window_size)
    return filler, filler, 0


def push_to_window(
    times_s: Sequence[float],
    ranges_m: Sequence[float],
    count: int,
    time_s: float,
    range_m: float,
    params: EstimatorParams,
    valid: bool = True,
) -> Window:
    """Appends one sample to a window, applying the sample policy.

    See the module docstring for the policy (ignored, capped, restarting
    samples). The inputs are not modified.

    Args:
        times_s: window sample times in s, length ``params.window_size``.
        ranges_m: window range readings in m, same length.
        count: number of valid samples at the end of the window.
        time_s: time of the new sample, in s.
        range_m: the new range reading, in m (+inf = no return, -inf = too
            close, NaN = invalid).
        params: estimator parameters.
        valid: the sensor's validity flag; False drops the sample.

    Returns:
        The new window (times_s, ranges_m, count) as tuples, newest last.

    Raises:
        ValueError: if the window length is not ``params.window_size``.
    """
    window_size = params.window_size
    if len(times_s) != window_size or len(ranges_m) != window_size:
        raise ValueError(
            f"window length = ({len(times_s)}, {len(ranges_m)}) is not allowed: both"
            f" must equal window_size = {window_size}"
        )
    times = tuple(times_s)
    ranges = tuple(ranges_m)
    count = int(count)
    if not valid or range_m != range_m or not math.isfinite(time_s):
        return times, ranges, count
    range_cap_m = params.range_cap_m
    if range_m > range_cap_m:  # includes +inf: nothing within the range.
        range_m = range_cap_m
    elif not range_m >= 0.0:  # -inf (too close to measure) or negative: adjacent.
        range_m = 0.0
    if count > 0:
        gap_s = time_s - times[-1]
        if not gap_s > 0.0:
            return times, ranges, count
        if gap_s > params.max_sample_age_s + _TIME_TOLERANCE_S:
            count = 0
    new_count = count + 1 if count < window_size else window_size
    return (
        (*times[1:], float(time_s)),
        (*ranges[1:], float(range_m)),
        new_count,
    )


def window_vector_size(window_size: int) -> int:
    """Length of the flat vector that stores a window: 2 * window_size + 1."""
    return 2 * int(window_size) + 1


def window_to_vector(
    times_s: Sequence[float], ranges_m: Sequence[float], count: int
) -> tuple[float, ...]:
    """Packs a window into a flat float vector [times..., ranges..., count].

    Suitable for a Drake discrete state (``BasicVector``); inverse of
    ``window_from_vector``.
    """
    return (*map(float, times_s), *map(float, ranges_m), float(count))


def window_from_vector(vector: Sequence[float], window_size: int) -> Window:
    """Unpacks a flat vector made by ``window_to_vector``.

    Args:
        vector: [times (window_size), ranges (window_size), count]; a numpy
            array is converted to plain floats.
        window_size: number of samples in the window.

    Returns:
        (times_s, ranges_m, count) as tuples of Python floats and an int.

    Raises:
        ValueError: if the vector length is not 2 * window_size + 1.
    """
    values = vector.tolist() if hasattr(vector, "tolist") else list(vector)
    window_size = int(window_size)
    if len(values) != window_vector_size(window_size):
        raise ValueError(
            f"len(vector) = {len(values)} is not allowed: it must be"
            f" {window_vector_size(window_size)} for window_size = {window_size}"
        )
    raw_count = values[-1]
    count = round(raw_count) if math.isfinite(raw_count) else 0
    count = min(max(count, 0), window_size)
    return (
        tuple(values[:window_size]),
        tuple(values[window_size : 2 * window_size]),
        count,
    )


class RangeEstimator:
    """Stateful eq. (11) estimator for real control loops.

    Keeps the window in Python attributes (do not use this inside a Drake
    LeafSystem: keep the window in the Context there and call the pure
    functions, which this class also uses, so both share one code path).

    Call ``push`` once per sensor sample and ``estimate`` every control tick;
    the estimate only changes when a sample is accepted (sample-and-hold) or
    when the data goes stale (fail-safe, see the module docstring).
    """

    def __init__(self, params: EstimatorParams | None = None) -> None:
        """Creates an empty estimator.

        Args:
            params: estimator parameters; None uses the defaults.
        """
        self._params = EstimatorParams() if params is None else params
        self.reset()

    @property
    def params(self) -> EstimatorParams:
        """The estimator parameters."""
        return self._params

    @property
    def window(self) -> Window:
        """The current window (times_s, ranges_m, count)."""
        return self._times_s, self._ranges_m, self._count

    def reset(self) -> None:
        """Empties the window (the next estimate is the fail-safe one)."""
        self._times_s, self._ranges_m, self._count = empty_window(self._params.window_size)

    def push(self, time_s: float, range_m: float, valid: bool = True) -> bool:
        """Offers one sensor sample to the window.

        Args:
            time_s: sample time in s.
            range_m: range reading in m (+inf = no return, -inf = too close,
                NaN = invalid).
            valid: the sensor's validity flag.

        Returns:
            True if the sample entered the window, False if it was ignored.
        """
        old_newest_s = self._times_s[-1]
        old_count = self._count
        self._times_s, self._ranges_m, self._count = push_to_window(
            self._times_s,
            self._ranges_m,
            self._count,
            time_s,
            range_m,
            self._params,
            valid,
        )
        return self._count != old_count or self._times_s[-1] != old_newest_s

    def estimate(self, now_s: float) -> RangeEstimate:
        """Returns the held eq. (11) estimate at ``now_s`` (fail-safe if stale).

        Args:
            now_s: current time in s.
        """
        return estimate_at_time(self._times_s, self._ranges_m, self._count, now_s, self._params)

    def held_estimate(self) -> tuple[RangeEstimate, float]:
        """The window's eq. (11) estimate without the staleness check.

        What the PerceptionEstimator holds: with the newest sample's time,
        the safety metric reads a stale one by ``unseen_distance_m``.

        Returns:
            (estimate, newest sample time in s); ``FAIL_SAFE_ESTIMATE`` and
            -inf for an empty window.
        """
        if self._count <= 0:
            return FAIL_SAFE_ESTIMATE, -math.inf
        estimate = estimate_from_window(self._times_s, self._ranges_m, self._count, self._params)
        return estimate, self._times_s[-1]
