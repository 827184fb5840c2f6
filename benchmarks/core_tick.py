"""Microseconds per control tick of the pure-Python MSEA core.

One tick = push a range sample and evaluate eq. (11) (worst case: a sensor
sample every tick), the safety metric eq. (7) with d_R and d_O, the FSM
(Remark 8), the MSEA law and the tank: everything a real 1 kHz loop would run,
without Drake. The IC law's tick is measured in the same run as the baseline.

Prints one JSON object; ``msea_tick_us_median`` is the figure the issue asks
for (target <= 20 us on the 1-DOF path).
"""

import json
import math
import statistics
import time

from msea_drake.core.controllers import ImpedanceController, MseaController, slider_input
from msea_drake.core.estimator import estimate_at_time, push_to_window
from msea_drake.core.fsm import next_stage
from msea_drake.core.metric import safety_metric
from msea_drake.scenes.slider.scenario import load_scenario

TICKS = 20_000
REPEATS = 5


def _msea_loop(params, ticks):
    """Runs a closed loop on a point mass; returns per-tick times (s)."""
    controller = MseaController(params.robot, params.msea)
    estimator = params.estimator
    metric_params = params.metric
    switching = params.msea.switching
    state = controller.initial_state()
    times, ranges, count = (0.0,) * estimator.window_size, (0.0,) * estimator.window_size, 0
    stage = 1
    entry_s = 0.0
    x, v, force = 0.0, 0.0, 0.0
    dt = params.robot.control_period_s
    durations = []
    clock = time.perf_counter
    for k in range(ticks):
        t = k * dt
        x_o = 2.5 - math.sin(t)
        start = clock()
        times, ranges, count = push_to_window(times, ranges, count, t, x_o - x, estimator)
        estimate = estimate_at_time(times, ranges, count, t, estimator)
        metric = safety_metric(
            estimate.distance_m,
            estimate.closing_speed_m_per_s,
            estimate.num_samples,
            0.0,
            v,
            force,
            metric_params,
        )
        new_stage = next_stage(stage, t - entry_s, metric.safety_metric_m, 0.0, switching)
        if new_stage != stage:
            stage, entry_s = new_stage, t
        state, out = controller.step(
            state,
            slider_input(
                params.robot, t, x, v, 2.0 * math.sin(t), int(stage), metric.available_distance_m
            ),
        )
        durations.append(clock() - start)
        force = out.force_N
        v += force * dt
        x += v * dt
    return durations


def _ic_loop(params, ticks):
    controller = ImpedanceController(params.robot, params.ic)
    state = controller.initial_state()
    x, v = 0.0, 0.0
    dt = params.robot.control_period_s
    durations = []
    clock = time.perf_counter
    for k in range(ticks):
        t = k * dt
        start = clock()
        state, out = controller.step(state, slider_input(params.robot, t, x, v, 2.0 * math.sin(t)))
        durations.append(clock() - start)
        v += out.force_N * dt
        x += v * dt
    return durations


def main():
    params = load_scenario()
    msea = []
    ic = []
    for _ in range(REPEATS):
        msea.extend(_msea_loop(params, TICKS))
        ic.extend(_ic_loop(params, TICKS))
    msea_us = sorted(1e6 * value for value in msea)
    ic_us = sorted(1e6 * value for value in ic)
    result = {
        "ticks": len(msea_us),
        "msea_tick_us_median": statistics.median(msea_us),
        "msea_tick_us_p90": msea_us[int(0.9 * len(msea_us))],
        "ic_tick_us_median": statistics.median(ic_us),
        "ratio_vs_ic": statistics.median(msea_us) / statistics.median(ic_us),
        "target_us": 20.0,
        "meets_target": statistics.median(msea_us) <= 20.0,
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
