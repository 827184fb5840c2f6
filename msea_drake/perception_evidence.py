"""Evidence for docs/perception.md: the depth camera against the ground truth.

``python -m msea_drake.perception_evidence [--scenario arm_depth_camera]
[--controller MSEA] [--duration S]`` runs one controller with the depth
camera and prints one JSON object: the run's peak force, closing speed,
time in Stage II and free RMSE, and the range error against SceneGraph's
exact signed distance at each frame's capture time (median, p95, worst, per
part; evaluation only: the ground truth never reaches the stack), the
fraction of frames each part was seen, and the render and processing time
per frame.
"""

import argparse
import json
import math
import time

import numpy as np

from msea_drake.controllers.registry import MSEA
from msea_drake.scenes.arm.diagram import build_arm_diagram, read_arm_logs
from msea_drake.scenes.arm.scenario import load_arm_scenario


def ground_truth_gaps_m(scene, root_context) -> np.ndarray:
    """Per obstacle the exact least signed distance to the robot (m) (evaluation only)."""
    scene_graph = scene.scene_graph
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(root_context))
    gaps = []
    for obstacle in scene.obstacles:
        gaps.append(
            min(
                query.ComputeSignedDistancePairClosestPoints(robot, part).distance
                for robot in scene.robot_geometry_ids
                for part in obstacle.geometry_ids
            )
        )
    return np.array(gaps)


def run_with_ground_truth(scenario, controller_name: str = MSEA, duration_s=None):
    """Runs one controller, reading the camera's ranges and the truth every frame.

    Returns:
        (ArmRunLog, dict of arrays: time_s (F,), capture_time_s (F,),
        range_m (N, F), valid (N, F), truth_at_capture_m (N, F),
        truth_now_m (N, F)), the sensor; the built diagram is the sensor's
        ``evidence_built`` attribute (for the job's metrics).
    """
    from msea_drake.diagrams.run import start_run

    built = build_arm_diagram(scenario, controller_name)
    duration_s = scenario.duration_s if duration_s is None else duration_s
    simulator = start_run(built, scenario.seed, False)
    context = simulator.get_mutable_context()
    sensor = built.stack.sensor
    sensor_context = sensor.GetMyContextFromRoot(context)
    period_s = scenario.estimator.sample_period_s
    lead_s = min(scenario.robot.control_period_s, 0.5 * period_s)
    truth_by_capture = {}
    rows = {"time_s": [], "capture_time_s": [], "range_m": [], "valid": [], "truth_now_m": []}
    rows["truth_at_capture_m"] = []
    start = time.perf_counter()
    ticks_before = built.stack.controller.num_ticks_computed
    step = 0
    while True:
        # Just after each capture (k T_s - lead) and at each estimator sample.
        capture_s = max(0.0, (step + 1) * period_s - lead_s)
        if capture_s > duration_s:
            break
        simulator.AdvanceTo(capture_s)
        truth_by_capture[round(capture_s, 9)] = ground_truth_gaps_m(built.scene, context)
        simulator.AdvanceTo(min(duration_s, (step + 1) * period_s))
        capture = float(sensor.GetOutputPort("capture_time_s").Eval(sensor_context)[0])
        if math.isfinite(capture):
            rows["time_s"].append(context.get_time())
            rows["capture_time_s"].append(capture)
            rows["range_m"].append(sensor.GetOutputPort("range_m").Eval(sensor_context).copy())
            rows["valid"].append(sensor.GetOutputPort("valid").Eval(sensor_context).copy())
            rows["truth_now_m"].append(ground_truth_gaps_m(built.scene, context))
            key = min(truth_by_capture, key=lambda t: abs(t - capture))
            rows["truth_at_capture_m"].append(truth_by_capture[key])
        step += 1
    simulator.AdvanceTo(duration_s)
    wall_s = time.perf_counter() - start
    ticks = built.stack.controller.num_ticks_computed - ticks_before
    steps = round(duration_s / scenario.robot.control_period_s)
    log = read_arm_logs(built, context, wall_s, ticks, steps)
    trace = {key: np.array(value) for key, value in rows.items()}
    for key in ("range_m", "valid", "truth_now_m", "truth_at_capture_m"):
        trace[key] = trace[key].T
    sensor.evidence_built = built
    return log, trace, sensor


def error_statistics(trace, perception_range_m: float) -> dict:
    """Range error (m) against the truth at capture, over valid frames within d_P."""
    result = {}
    error = trace["range_m"] - trace["truth_at_capture_m"]
    near = trace["truth_at_capture_m"] <= perception_range_m
    for index in range(error.shape[0]):
        ok = (trace["valid"][index] > 0.5) & near[index]
        values = np.abs(error[index][ok])
        seen = trace["valid"][index][near[index]]
        result[index] = {
            "frames_within_d_P": int(near[index].sum()),
            "seen_fraction_within_d_P": float(seen.mean()) if seen.size else None,
            "median_abs_error_m": float(np.median(values)) if values.size else None,
            "p95_abs_error_m": float(np.percentile(values, 95)) if values.size else None,
            "worst_abs_error_m": float(values.max()) if values.size else None,
            "mean_signed_error_m": float(error[index][ok].mean()) if values.size else None,
        }
    return result


def summarize(scenario, log, trace, sensor) -> dict:
    """The JSON object the module prints."""
    forces = np.linalg.norm(log.human_forces_N, axis=1)
    stage = log.stage
    period_s = scenario.robot.control_period_s
    errors = error_statistics(trace, scenario.estimator.perception_range_m)
    names = log.obstacle_names
    return {
        "scenario": scenario.name,
        "controller": log.controller_name,
        "peak_force_N": float(forces.max()),
        "peak_force_per_part_N": {n: float(f.max()) for n, f in zip(names, forces, strict=True)},
        "time_in_stage_II_s": float((stage == 2).sum() * period_s),
        "time_in_stage_III_s": float((stage == 3).sum() * period_s),
        "range_error": {names[i]: value for i, value in errors.items()},
        "frames": len(sensor.render_times_s),
        "render_ms_median": 1e3 * float(np.median(sensor.render_times_s)),
        "process_ms_median": 1e3 * float(np.median(sensor.process_times_s)),
        "wall_time_s": log.wall_time_s,
        "fault_latched": bool(log.fault_latched),
        "job": job_figures(scenario, log, sensor),
    }


def job_figures(scenario, log, sensor) -> dict:
    """The arm job's figures of this run (``msea-drake arm``'s summary.json keys)."""
    built = getattr(sensor, "evidence_built", None)
    if built is None:
        return {}
    from msea_drake.scenes.arm.job import arm_metrics

    metrics = arm_metrics(built, log, scenario.scene.contact_model)
    safe_J = scenario.msea.safe_energy_J
    stage3 = metrics["max_energy_stage3_J"]
    return {
        "peak_interaction_force_N": metrics["peak_interaction_force_N"],
        "closing_speed_at_contact_m_per_s": metrics["closing_speed_at_contact_m_per_s"],
        "max_energy_stage3_over_E_SAFE": None if stage3 is None else stage3 / safe_J,
        "tracking_rmse_free_m": metrics["tracking_rmse_free_m"],
        "stage_time_s": metrics["stage_time_s"],
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m msea_drake.perception_evidence")
    parser.add_argument("--scenario", default="arm_depth_camera")
    parser.add_argument("--controller", default=MSEA)
    parser.add_argument("--duration", type=float, default=None)
    parser.add_argument("--set", action="append", default=[], help="key=value (YAML value)")
    args = parser.parse_args(argv)
    import yaml

    scenario = load_arm_scenario(args.scenario)
    if args.set:
        scenario = scenario.with_values(
            {key: yaml.safe_load(value) for key, value in (s.split("=", 1) for s in args.set)}
        )
    log, trace, sensor = run_with_ground_truth(scenario, args.controller, args.duration)
    print(json.dumps(summarize(scenario, log, trace, sensor), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
