"""Measures the effect of the paper's literal readings (the "option" flags).

``docs/interpretation.md`` fixes one reading of each ambiguous
equation and keeps the literal one selectable. This script runs MSEA on the
Section V scenario with each option and prints a comparison table, e.g.:

    python examples/interpretation_options.py
    python examples/interpretation_options.py --duration 6.3
"""

import argparse

from msea_drake.controllers.registry import MSEA
from msea_drake.metrics import run_metrics
from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate
from msea_drake.scenes.slider.scenario import load_scenario

VARIANTS = (
    ("default reading", {}),
    ("eq. (11) raw window mean", {"estimator.mode": "mean"}),
    ("eq. (11) no sigma floor", {"estimator.noise_sigma_floor_m": 0.0}),
    ("eq. (15) literal a*", {"msea.braking_plan_mode": "literal"}),
    ("eq. (17) ramp to k_0", {"msea.stiffness_ramp_target": "contact_stiffness"}),
    ("eq. (17) hand-over target moving away too", {"msea.stiffness_ramp_target": "handover"}),
)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="simulated time (s)")
    args = parser.parse_args()
    base = load_scenario()
    if args.duration is not None:
        base = base.with_values({"duration_s": args.duration})
    period_s = base.robot.control_period_s
    print(
        f"{'variant':28s} {'peak |F_I| [N]':>15s} {'RMSE free [m]':>14s} "
        f"{'Stage II [s]':>13s} {'switches':>9s}"
    )
    for label, changes in VARIANTS:
        scenario = base.with_values(changes)
        metrics = run_metrics(simulate(build_slider_diagram(scenario, MSEA)), period_s)
        print(
            f"{label:28s} {metrics['peak_interaction_force_N']:15.2f} "
            f"{metrics['tracking_rmse_free_m']:14.3f} {metrics['stage_time_s']['II']:13.2f} "
            f"{metrics['stage_switches']:9d}"
        )


if __name__ == "__main__":
    main()
