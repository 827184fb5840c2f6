"""The 1-DOF Section V scene for campaigns: ``run_sample`` and its default spread.

The default spread varies the obstacle and the sensing around the paper's
Section V values (x_O = 2.5 - sin t, T_s = 20 ms, sigma = 5 mm, E_SAFE = 1 J,
P_SAFE = 0.5 W, k_m = 100 N/m):

=========================================  ==========================  =================
key                                        distribution                why
=========================================  ==========================  =================
obstacle.path.amplitude_m                  uniform [-1.5, -0.5] m      reach 1.0-2.0 m
obstacle.path.angular_frequency_rad_per_s  uniform [0.5, 1.5] rad/s    speed 0.25-2.25 m/s
obstacle.path.phase_rad                    uniform [-0.5, 0.5] rad     timing of contact
obstacle.mass_kg                           log-uniform [1, 20] kg      driven body's mass
obstacle.body_region                       choice of 4 regions         eq. (10) K_m, K_s
estimator.sample_period_s                  log-uniform [5, 50] ms      T_s of eqs. (10)-(11)
sensor.noise_sigma_m                       normal 5 +- 2 mm in [0, 15]  range noise
sensor.dropout_probability                 uniform [0, 0.1]            lost samples
msea.safe_energy_J                         log-uniform [0.5, 2] J      E_SAFE
msea.safe_power_W                          log-uniform [0.25, 1] W     P_SAFE
contact.stiffness_N_per_m                  log-uniform [50, 400] N/m   k_m of eq. (3)
=========================================  ==========================  =================

The body region (hand, forearm, upper_arm, chest) sets the
bubble's obstacle mass and stiffness and the ISO/TS 15066 transient force
limit the contact is judged against; it does not set the contact stiffness
(``body_region: {contact_stiffness: true}`` in a spread file does), so the
contact keeps the paper's soft k_m and its forces stay far below the
limits. The robot, the reference and the controllers' other gains keep their
Section V values. The estimator's sigma floor stays at 5 mm whatever noise is
drawn: a sensor noisier than its rating is part of what is tested.
"""

from msea_drake.core.spread import spread_from_data
from msea_drake.metrics import run_metrics
from msea_drake.run_records import check_run_violations
from msea_drake.scenes.registry import register_scene
from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate
from msea_drake.scenes.slider.scenario import CONTROLLER_NAMES, load_scenario

DEFAULT_SPREAD_DATA = {
    "parameters": {
        "obstacle.path.amplitude_m": {"distribution": "uniform", "low": -1.5, "high": -0.5},
        "obstacle.path.angular_frequency_rad_per_s": {
            "distribution": "uniform",
            "low": 0.5,
            "high": 1.5,
        },
        "obstacle.path.phase_rad": {"distribution": "uniform", "low": -0.5, "high": 0.5},
        "obstacle.mass_kg": {"distribution": "log_uniform", "low": 1.0, "high": 20.0},
        "obstacle.body_region": {
            "distribution": "choice",
            "values": ["hand", "forearm", "upper_arm", "chest"],
        },
        "estimator.sample_period_s": {"distribution": "log_uniform", "low": 0.005, "high": 0.05},
        "sensor.noise_sigma_m": {
            "distribution": "normal",
            "mean": 0.005,
            "std": 0.002,
            "low": 0.0,
            "high": 0.015,
        },
        "sensor.dropout_probability": {"distribution": "uniform", "low": 0.0, "high": 0.1},
        "msea.safe_energy_J": {"distribution": "log_uniform", "low": 0.5, "high": 2.0},
        "msea.safe_power_W": {"distribution": "log_uniform", "low": 0.25, "high": 1.0},
        "contact.stiffness_N_per_m": {"distribution": "log_uniform", "low": 50.0, "high": 400.0},
    },
    "body_region": {"contact_stiffness": False, "safe_energy": False},
}

DEFAULT_SPREAD = spread_from_data(DEFAULT_SPREAD_DATA)

#: Simulated time per run (s) without --duration: pi covers Section V's first
#: approach, contact and release.
DEFAULT_DURATION_S = 3.141592653589793


def run_sample(scenario, controller_name: str) -> dict:
    """Simulates one controller on the 1-DOF scene and returns its metrics.

    Args:
        scenario: a validated Scenario.
        controller_name: one of ``CONTROLLER_NAMES`` (IC, SEA, SSM, MSEA:
            the same diagram; only the controller differs).

    Returns:
        ``msea_drake.metrics.run_metrics`` of the run, plus ``"violations"``
        (dicts from ``msea_drake.invariants.check_run``, [] if absent).
    """
    built = build_slider_diagram(scenario, controller_name)
    log = simulate(built)
    metrics = run_metrics(log, scenario.robot.control_period_s)
    metrics["violations"] = check_run_violations(scenario, log)
    return metrics


SCENE = register_scene(
    "slider",
    run_sample,
    default_spread=DEFAULT_SPREAD,
    controllers=CONTROLLER_NAMES,
    load_scenario=load_scenario,
    description="Section V: 1-DOF robot, sinusoidal obstacle, compliant point contact",
    # pi covers Section V's first approach, contact and release.
    default_duration_s=DEFAULT_DURATION_S,
)
