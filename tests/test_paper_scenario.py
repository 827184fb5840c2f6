"""Closed-loop checks of the paper's Section V scenario (issue: physics and claims).

The scenario is simulated once per session (``paper_result`` in conftest.py):
IC, SEA and MSEA in identical diagrams, 4 pi s each.
"""

import json
import re

import numpy as np
import pytest

from msea_drake.metrics import CONTACT_FORCE_THRESHOLD_N

PERIOD_S = 1e-3


@pytest.fixture(scope="module")
def logs(paper_result):
    return paper_result[1].logs


@pytest.fixture(scope="module")
def summary(paper_result):
    return paper_result[1].summary


def test_contact_force_is_series_spring_times_penetration(logs, paper_scenario):
    """Eqs. (2)-(3): F_I = -k_m (x_R - x_O) in contact, within 0.5 %.

    Drake's discrete contact is implicit: the force applied over the step
    [t_k, t_k+1] is k_m times the penetration at t_k+1, and the plant (with
    unsampled output ports) reports that force at t_k. So F_I[k] is compared
    with the penetration one log sample later.
    """
    k_m = paper_scenario.contact.stiffness_N_per_m
    for name, log in logs.items():
        penetration = log.robot_position_m - log.obstacle_position_m
        force = log.interaction_force_N[:-1]
        penetration_end = penetration[1:]
        deep = penetration_end > 0.01
        if name == "SSM":
            # SSM stops before S_p: on this scenario it never touches.
            assert not np.any(deep) and np.all(force == 0.0), name
            continue
        assert np.count_nonzero(deep) > 100, name
        # Measured: at most 1.6e-3 relative (IC; the contact's small
        # Hunt-Crossley dissipation); 5e-3 leaves 3x margin and catches a
        # 10x larger dissipation.
        np.testing.assert_allclose(
            force[deep], -k_m * penetration_end[deep], rtol=5e-3, err_msg=name
        )
        # No force without penetration (eq. 2); F_I pushes back (<= 0).
        apart = (penetration_end < -1e-3) & (penetration[:-1] < -1e-3)
        assert np.all(np.abs(force[apart]) <= CONTACT_FORCE_THRESHOLD_N), name
        assert np.all(force <= 1e-9), name


def _integrate_ic(scenario, duration_s, dt_s=1e-4):
    """Independent RK4 integration of eqs. (1), (2), (4) with the IC gains."""
    m = scenario.robot.mass_kg
    k0, b0 = scenario.ic.stiffness_N_per_m, scenario.ic.damping_N_s_per_m
    k_m = scenario.contact.stiffness_N_per_m

    def acceleration(t, x, v):
        x_v = scenario.reference.position_m(t)
        x_o = scenario.obstacle.path.position_m(t)
        f_i = -k_m * (x - x_o) if x > x_o else 0.0  # eq. (2)
        f_c = k0 * (x_v - x) - b0 * v  # eq. (4)
        return (f_c + f_i) / m  # eq. (1)

    steps = round(duration_s / dt_s)
    times = np.arange(steps + 1) * dt_s
    xs = np.empty(steps + 1)
    forces = np.empty(steps + 1)
    x, v = scenario.robot_initial_position_m, 0.0
    for i, t in enumerate(times):
        xs[i] = x
        x_o = scenario.obstacle.path.position_m(t)
        forces[i] = -k_m * (x - x_o) if x > x_o else 0.0
        a1 = acceleration(t, x, v)
        a2 = acceleration(t + dt_s / 2, x + v * dt_s / 2, v + a1 * dt_s / 2)
        v2 = v + a1 * dt_s / 2
        v3 = v + a2 * dt_s / 2
        a3 = acceleration(t + dt_s / 2, x + v2 * dt_s / 2, v3)
        v4 = v + a3 * dt_s
        a4 = acceleration(t + dt_s, x + v3 * dt_s, v4)
        x += dt_s / 6 * (v + 2 * v2 + 2 * v3 + v4)
        v += dt_s / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return times, xs, forces


def test_ic_matches_independent_integration(logs, paper_scenario):
    """The Drake IC run equals a numpy RK4 of eqs. (1), (2), (4) within 0.2 %."""
    log = logs["IC"]
    times, xs, forces = _integrate_ic(paper_scenario, log.time_s[-1])
    x_reference = np.interp(log.time_s, times, xs)
    # 0.2 % of the motion's amplitude (max |x_R| ~ 2 m): the 1 ms zero-order
    # hold of the sampled controller differs from the continuous law by
    # O(dt) ~ 1e-3 relative. Measured: 3.9e-4 for the position, 3.8e-4 for
    # the peak force (5x margin).
    amplitude = np.max(np.abs(xs))
    assert np.max(np.abs(log.robot_position_m - x_reference)) <= 2e-3 * amplitude
    peak_drake = np.max(np.abs(log.interaction_force_N))
    peak_numpy = np.max(np.abs(forces))
    assert peak_drake == pytest.approx(peak_numpy, rel=2e-3)


def test_msea_halves_the_peak_force_of_ic(summary):
    """The paper's claim (<= 0.5), and <= 0.35 with the Stage II arrival damping.

    Measured: 7.63 N / 24.82 N = 0.31 (blending into critical damping after
    the braking profile gave 0.39).
    """
    controllers = summary["controllers"]
    assert (
        controllers["MSEA"]["peak_interaction_force_N"]
        <= 0.35 * controllers["IC"]["peak_interaction_force_N"]
    )


def test_msea_tracks_better_than_sea_and_ic_outside_contact(summary):
    controllers = summary["controllers"]
    msea = controllers["MSEA"]["tracking_rmse_free_m"]
    assert msea <= 0.5 * controllers["SEA"]["tracking_rmse_free_m"]
    assert msea <= 1.0 * controllers["IC"]["tracking_rmse_free_m"]


# Stage III energy bound: E_SAFE plus rounding. Measured on the paper
# scenario: 1.0000000000000002 J for E_SAFE = 1 J (eq. 20 caps k exactly).
ENERGY_ROUNDING_J = 1e-9


def stage3_energy_J(log, mass_kg: float) -> np.ndarray:
    """E_tot of eq. (5) in every logged Stage III sample, from the log.

    1/2 m v^2 + 1/2 k (x_V - x_R)^2 with the plant's position and velocity
    and the logged reference; k is the applied stiffness (telemetry: the
    log has no other record of it), not the controller's own E_tot.
    """
    in_stage3 = np.rint(log.telemetry["applied_stage"]) == 3
    velocity = log.robot_velocity_m_per_s[in_stage3]
    error = (log.reference_position_m - log.robot_position_m)[in_stage3]
    stiffness = log.telemetry["stiffness_N_per_m"][in_stage3]
    return 0.5 * mass_kg * velocity**2 + 0.5 * stiffness * error**2


def test_msea_energy_in_stage3_respects_safe_energy(summary, logs, paper_scenario):
    safe_energy = paper_scenario.msea.safe_energy_J
    energy = stage3_energy_J(logs["MSEA"], paper_scenario.robot.mass_kg)
    assert energy.size > 1000
    assert energy.max() <= safe_energy + ENERGY_ROUNDING_J
    assert summary["controllers"]["MSEA"]["max_energy_stage3_J"] <= (
        safe_energy + ENERGY_ROUNDING_J
    )


def test_each_contact_visits_stages_without_chattering(summary, logs):
    """I -> II -> III -> ... -> I around every contact, no switches within 50 ms."""
    msea = summary["controllers"]["MSEA"]
    contacts = msea["contact_intervals_s"]
    assert len(contacts) == 2  # 4 pi s of the Section V scenario: two contacts.
    stages = msea["stage_intervals"]
    names = [item["stage"] for item in stages]
    starts = np.array([item["start_s"] for item in stages])
    assert names[0] == "I" and names[-1] == "I"
    # Stage III is applied whenever |F_I| >= F_delta (Remark 8), allowing the
    # pipeline latency of two control periods (FSM tick, then controller).
    log = logs["MSEA"]
    applied = np.rint(log.telemetry["applied_stage"]).astype(int)
    pressing = np.abs(log.interaction_force_N) >= 0.5
    settled = pressing & np.roll(pressing, 1) & np.roll(pressing, 2)
    settled[:2] = False
    assert np.count_nonzero(settled) > 1000
    assert np.all(applied[settled] == 3)
    # Between the free-motion intervals, every excursion is II -> III -> ... -> I.
    excursions = "".join({"I": "1", "II": "2", "III": "3"}[name] for name in names).split("1")
    excursions = [item for item in excursions if item]
    assert len(excursions) == len(contacts)
    for excursion in excursions:
        assert excursion.startswith("23"), excursions
    assert np.all(np.diff(starts) >= 0.05), np.diff(starts).min()
    # The applied stage in the log agrees with the summary.
    assert np.count_nonzero(np.diff(applied)) == msea["stage_switches"]


def test_tank_never_below_floor_and_no_nan(summary, logs, paper_scenario):
    msea = summary["controllers"]["MSEA"]
    assert msea["min_tank_energy_J"] >= paper_scenario.msea.min_tank_energy_J
    for name, metrics in summary["controllers"].items():
        assert metrics["all_finite"], name
    for name, log in logs.items():
        for values in (*log.telemetry.values(), *log.metric.values()):
            assert np.all(np.isfinite(values)), name


def test_drained_tank_holds_its_floor(paper_scenario):
    """A tank that runs dry: the eq. (23) gate must hold H >= eps.

    On the paper scenario the tank never comes near its floor (min 12.3 J
    against eps = 0.1 J), so the check above cannot fail there. With
    s(0) = 0.5, H(0) = 0.125 J, the first contact drains it to the floor
    (measured: about 10^4 ticks within 1 mJ of eps, minimum exactly eps).
    """
    from msea_drake.metrics import run_metrics
    from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate

    scenario = paper_scenario.with_values({"msea.initial_tank_state": 0.5})
    log = simulate(build_slider_diagram(scenario, "MSEA"))
    metrics = run_metrics(log, PERIOD_S)
    floor_J = scenario.msea.min_tank_energy_J
    tank_J = log.telemetry["tank_energy_J"]
    assert np.count_nonzero(tank_J < floor_J + 1e-3) > 1000  # the floor is reached
    assert tank_J.min() >= floor_J
    assert metrics["min_tank_energy_J"] >= floor_J
    assert stage3_energy_J(log, scenario.robot.mass_kg).max() <= (
        scenario.msea.safe_energy_J + ENERGY_ROUNDING_J
    )


SUMMARY_FIELDS = (
    "peak_interaction_force_N",
    "contact_impulse_Ns",
    "tracking_rmse_m",
    "tracking_rmse_free_m",
    "max_energy_in_contact_J",
    "max_energy_stage3_J",
    "stage_time_s",
    "stage_switches",
    "min_tank_energy_J",
    "wall_time_s",
    "sim_time_s",
)


def test_summary_json_has_every_documented_field(paper_result):
    out_dir, _ = paper_result
    summary = json.loads((out_dir / "summary.json").read_text())
    assert set(summary) >= {"scenario", "controllers"}
    assert set(summary["controllers"]) == {"IC", "SEA", "MSEA", "SSM"}
    for name, metrics in summary["controllers"].items():
        missing = [field for field in SUMMARY_FIELDS if field not in metrics]
        assert not missing, (name, missing)
    assert set(summary["controllers"]["MSEA"]["stage_time_s"]) == {"I", "II", "III"}
    stage_time = sum(summary["controllers"]["MSEA"]["stage_time_s"].values())
    assert stage_time == pytest.approx(summary["controllers"]["MSEA"]["sim_time_s"], abs=2e-3)
    assert summary["controllers"]["IC"]["stage_time_s"] is None


def test_figures_are_written(paper_result):
    out_dir, _ = paper_result
    for name in ("positions", "interaction_force", "energy", "stiffness", "damping"):
        path = out_dir / f"{name}.png"
        assert path.stat().st_size > 20_000, path  # a real plot, not an empty canvas
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_replay_is_self_contained_and_animated(paper_result):
    out_dir, _ = paper_result
    html = (out_dir / "replay.html").read_text()
    # Offline: no external script or stylesheet.
    assert re.search(r"<script[^>]*\bsrc\s*=", html, re.IGNORECASE) is None
    assert re.search(r"<link[^>]*\bhref\s*=\s*[\"']http", html, re.IGNORECASE) is None
    # The recording is embedded: the animation and the bubble objects.
    assert "animation" in html.lower()
    assert "msea" in html
    assert len(html) > 1_000_000


def test_same_seed_same_summary(paper_scenario, tmp_path):
    """Determinism: two MSEA runs with one seed give the same metrics."""
    from msea_drake.scenes.slider.job import run_paper

    def metrics(folder):
        result = run_paper(
            paper_scenario,
            folder,
            controllers=("MSEA",),
            replay=False,
            figures=False,
            printer=lambda *_: None,
        )
        values = dict(result.summary["controllers"]["MSEA"])
        values.pop("wall_time_s")
        return values

    assert metrics(tmp_path / "a") == metrics(tmp_path / "b")


@pytest.mark.parametrize(
    "changes",
    [
        {"estimator.mode": "mean"},
        {"estimator.noise_sigma_floor_m": 0.0},
        {"msea.braking_plan_mode": "literal"},
        {"msea.stiffness_ramp_target": "contact_stiffness"},
    ],
    ids=["mean_estimate", "no_sigma_floor", "literal_eq15", "ramp_to_k0"],
)
def test_literal_options_keep_the_safety_claims(changes, paper_scenario, summary):
    """Every literal reading of interpretation.md runs and stays safe."""
    from msea_drake.metrics import run_metrics
    from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate

    scenario = paper_scenario.with_values(changes)
    log = simulate(build_slider_diagram(scenario, "MSEA"))
    metrics = run_metrics(log, PERIOD_S)
    assert metrics["all_finite"]
    ic_peak = summary["controllers"]["IC"]["peak_interaction_force_N"]
    # The paper's claim (<= 0.5 x IC) is made for the default reading; the
    # literal ones must still stay well below IC (measured: 0.36-0.49 x IC).
    assert metrics["peak_interaction_force_N"] <= 0.6 * ic_peak
    energy = stage3_energy_J(log, scenario.robot.mass_kg)
    assert energy.size > 1000
    assert energy.max() <= scenario.msea.safe_energy_J + ENERGY_ROUNDING_J
    assert metrics["min_tank_energy_J"] >= scenario.msea.min_tank_energy_J
