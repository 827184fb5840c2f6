"""The paper's slider with an obstacle that drives into the robot (docs/arm.md).

The slider analogue of "A person who pushes" in docs/arm.md.

Runs ``paper.yaml`` with a campaign draw of the obstacle's path that knocks
the robot back (amplitude -1.5 m, 1.0 rad/s, phase -0.5 rad by default) for
IC, SEA, MSEA with eqs. (19)-(21) as printed and MSEA with the Stage III
yield law (``msea.push_response: yield``), and prints per controller the
peak force, the impulse, the largest energy along x in Stage III (the FSM's
for IC and SEA), its robot-attributable part and the obstacle's injected
work (``msea_drake.core.push``: the energy books).

    python examples/pushing_obstacle.py
    python examples/pushing_obstacle.py --amplitude -1.4 --frequency 1.5
"""

import argparse

import numpy as np

from msea_drake.controllers.registry import IC, MSEA, SEA
from msea_drake.core import push
from msea_drake.metrics import run_metrics
from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate
from msea_drake.scenes.slider.scenario import load_scenario

RUNS = ((IC, IC, {}), (SEA, SEA, {}), (MSEA, MSEA, {}))
RUNS += ((f"{MSEA} yield", MSEA, {"msea.push_response": "yield"}),)


def books(log, mass_kg: float, stage3) -> dict:
    """The slider's energy books (u = +x; F_I is the force on the robot along +x).

    Args:
        log: the slider's RunLog.
        mass_kg: m_R.
        stage3: per tick, True in Stage III.

    Returns:
        The largest energy and robot-attributable energy in Stage III (J,
        None without one) and the obstacle's injected work (J).
    """
    position, velocity = log.robot_position_m, log.robot_velocity_m_per_s
    obstacle = push.held_work_steps_J(log.interaction_force_N, position)
    control = push.held_work_steps_J(log.telemetry["force_N"], position)
    energy = log.telemetry["total_energy_J"]
    split = push.push_energy_books(energy, 0.5 * mass_kg * velocity**2, obstacle, control)
    contact = np.abs(log.interaction_force_N) > 1e-6
    injected = sum(max(float(np.cumsum(obstacle[a:b]).max()), 0.0) for a, b in push.stays(contact))
    return {
        "energy": float(energy[stage3].max()) if stage3.any() else None,
        "robot": float(split.robot_energy_J[stage3].max()) if stage3.any() else None,
        "injected": injected,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--amplitude", type=float, default=-1.5, help="obstacle path amplitude (m)")
    parser.add_argument("--frequency", type=float, default=1.0, help="its rad/s")
    parser.add_argument("--phase", type=float, default=-0.5, help="its phase (rad)")
    parser.add_argument("--duration", type=float, default=None, help="simulated time (s)")
    args = parser.parse_args()
    values = {
        "obstacle.path.amplitude_m": args.amplitude,
        "obstacle.path.angular_frequency_rad_per_s": args.frequency,
        "obstacle.path.phase_rad": args.phase,
    }
    if args.duration is not None:
        values["duration_s"] = args.duration
    base = load_scenario().with_values(values)

    def text(value):
        return "-" if value is None else f"{value:.3f}"

    print(f"{'':12}{'peak |F_I| [N]':>16}{'impulse [N s]':>15}{'E III [J]':>11}", end="")
    print(f"{'robot part [J]':>16}{'injected [J]':>14}")
    for label, name, changes in RUNS:
        scenario = base.with_values(changes) if changes else base
        log = simulate(build_slider_diagram(scenario, name))
        metrics = run_metrics(log, scenario.robot.control_period_s)
        stage = log.telemetry["applied_stage"] if name == MSEA else log.fsm_stage
        figures = books(log, scenario.robot.mass_kg, np.rint(stage) == 3)
        print(
            f"{label:12}{metrics['peak_interaction_force_N']:16.2f}"
            f"{metrics['contact_impulse_Ns']:15.2f}{text(figures['energy']):>11}"
            f"{text(figures['robot']):>16}{figures['injected']:14.3f}"
        )


if __name__ == "__main__":
    main()
