"""The clamp case: a person on the table, the force attributed per robot-person pair.

- A hand and forearm resting on the table with the robot far above them: the
  table carries their weight (nonzero support), the contact force on the
  human (the robot's alone) is zero and the FSM stays in Stage I.
- The build refuses a person that starts inside the table, or a resting part
  that floats above it, naming the key.
- ``arm_clamp.yaml`` closed loop (slow): MSEA's peak force within the hand's
  quasi-static limit and its steady force within sqrt(2 k_eff E_SAFE) + 10 %
  (k_eff with the applied k, and with k_0), IC breaking the limit; at rest
  the force on the hand is the law's F_u along u (MSEA's and IC's); at every
  step of the press the robot-person force plus the table's support is the
  hand's total contact force.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from msea_drake.config import ScenarioError
from msea_drake.scenes.arm.cases import case_claims
from msea_drake.scenes.arm.diagram import (
    build_arm_diagram,
    contact_force_on_body_N,
    scene_config,
    simulate_arm,
)
from msea_drake.scenes.arm.job import arm_metrics
from msea_drake.scenes.arm.scenario import arm_scenario_from_yaml, load_arm_scenario
from msea_drake.scenes.arm.world import add_arm_scene

GRAVITY_M_PER_S2 = 9.81


@pytest.fixture(scope="module")
def clamp():
    return load_arm_scenario("arm_clamp.yaml")


def _table_force_N(arm, results, obstacle):
    """The table's force on one part (N, world): its total minus the robot's."""
    total = contact_force_on_body_N(arm, results, obstacle.body.index())
    table = arm.plant.GetBodyByName("table").index()
    inspector = arm.scene_graph.model_inspector()
    force = np.zeros(3)
    for index in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(index)
        surface = info.contact_surface()
        bodies = [
            arm.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry)).index()
            for geometry in (surface.id_M(), surface.id_N())
        ]
        if set(bodies) == {table, obstacle.body.index()}:
            sign = 1.0 if bodies[0] == obstacle.body.index() else -1.0
            force += sign * info.F_Ac_W().translational()
    return total, force


def test_a_resting_hand_loads_the_table_not_the_human_force(clamp):
    # The robot holds still 0.24 m above the hand: no robot contact.
    scenario = clamp.with_values(
        {
            "reference.amplitude_m": (0.0, 0.0, 0.0),
            "reference.center_m": (0.5, 0.0, 0.3),
            "reference.hold_after_s": None,
            "duration_s": 0.5,
        }
    )
    built = build_arm_diagram(scenario, "MSEA")
    arm = built.scene.arm
    supports = []

    def probe(root_context):
        results = arm.contact_results_output_port.Eval(arm.plant.GetMyContextFromRoot(root_context))
        supports.append([_table_force_N(arm, results, part) for part in arm.obstacles])

    log = simulate_arm(built, probe=probe, probe_window_s=(0.4, 0.5))
    assert np.all(log.contact_force_N == 0.0)
    assert np.all(log.stage == 1.0)
    # The table carries the parts' weight (no vertical hold on a resting
    # part), and that support is every contact force on them: the per-body
    # sum the default scene's F_I uses would have reported it.
    for (total, table), part in zip(supports[-1], scenario.scene.human_parts, strict=True):
        weight_N = part.effective_mass_kg * GRAVITY_M_PER_S2
        assert table[2] == pytest.approx(weight_N, rel=0.01)
        np.testing.assert_allclose(total, table, atol=1e-9)


def _build(scenario):
    return add_arm_scene(DiagramBuilder(), scene_config(scenario))


def test_a_part_starting_inside_the_table_is_refused_naming_the_key(clamp):
    sunk = dataclasses.replace(clamp.scene.human_parts[0], position_m=(0.5, 0.0, 0.025))
    scenario = clamp.with_values({"scene.human_parts": (sunk, clamp.scene.human_parts[1])})
    with pytest.raises(ValueError, match=r"human_parts\[0\]\.position_m.*0\.005 m inside"):
        _build(scenario)


def test_a_resting_part_above_the_table_is_refused_naming_the_key(clamp):
    forearm = clamp.scene.human_parts[1]
    floating = dataclasses.replace(forearm, position_m=(0.7, 0.0, 0.045))
    scenario = clamp.with_values({"scene.human_parts": (clamp.scene.human_parts[0], floating)})
    with pytest.raises(ValueError, match=r"human_parts\[1\]\.position_m.*above the table"):
        _build(scenario)


def test_resting_needs_table_contact_and_a_fixed_part():
    part = (
        "  human_parts:\n"
        "    - {name: hand, region: hand, motion: fixed, position_m: [0.5, 0.0, 0.05],"
        " rests_on_table: true}\n"
    )
    with pytest.raises(ScenarioError, match="rests_on_table"):
        arm_scenario_from_yaml("extends: arm.yaml\nscene:\n" + part)
    with pytest.raises(ScenarioError, match="rests_on_table"):
        arm_scenario_from_yaml(
            "extends: arm.yaml\nscene:\n  human_table_contact: true\n"
            + part.replace("motion: fixed", "motion: path")
        )


@pytest.mark.slow
def test_clamp_claims_and_the_pair_attribution(clamp):
    metrics, logs, records = {}, {}, []
    for name in ("IC", "MSEA"):
        built = build_arm_diagram(clamp, name)
        probe = None
        if name == "MSEA":
            arm = built.scene.arm
            attributed = built.diagram.GetSubsystemByName("human_contact_forces")

            def probe(root_context, arm=arm, attributed=attributed):
                results = arm.contact_results_output_port.Eval(
                    arm.plant.GetMyContextFromRoot(root_context)
                )
                robot = attributed.get_output_port().Eval(
                    attributed.GetMyContextFromRoot(root_context)
                )[:3]
                total, table = _table_force_N(arm, results, arm.obstacles[0])
                records.append((robot, total - table))

        logs[name] = simulate_arm(
            built, probe=probe, probe_window_s=(0.78, 0.88) if probe else (0.0, 0.0)
        )
        metrics[name] = arm_metrics(built, logs[name], clamp.scene.contact_model)
    # Through MSEA's strike on the clamped hand (touch at 0.798 s): the
    # robot-hand force is the hand's total contact force less the table's.
    pressed = [robot for robot, _ in records if np.linalg.norm(robot) > 1.0]
    assert len(pressed) > 20
    for robot, rest in records:
        np.testing.assert_allclose(robot, rest, atol=1e-6 * max(1.0, np.linalg.norm(rest)))
    claims, held, _ = case_claims(metrics, clamp)
    assert held["msea_peak_force_over_quasi_static_limit"] is True
    assert held["msea_steady_force_over_k0_bound"] is True
    # Eq. (20) with the applied k at rest: 1.01 (1.15 while the task
    # controller's decoupling pressed 0.99 N more at rest, docs/arm.md).
    assert held["msea_steady_force_over_eq20_bound"] is True
    # IC strikes the clamped hand above its quasi-static limit: the case
    # separates the controllers.
    assert claims["ic_peak_force_over_quasi_static_limit"] > 1.0
    clamping = metrics["MSEA"]["clamping"]
    assert clamping["stop_time_s"] is not None
    assert clamping["stage_sequence"].endswith("III")
    # Eq. (20) itself: at rest MSEA's force along u is sqrt(2 k E_SAFE).
    log = logs["MSEA"]
    steady = log.time_s >= log.time_s[-1] - 0.5
    force_u = np.mean(log.telemetry["force_N"][steady])
    stiffness = np.mean(log.telemetry["stiffness_N_per_m"][steady])
    assert force_u == pytest.approx(np.sqrt(2.0 * stiffness * clamp.msea.safe_energy_J), rel=0.01)
    # And that is the force on the hand: at rest the steady contact force
    # |F| (along u, plus the ~0.5 N of friction that holds the orthogonal
    # impedance's x error) is the law's F_u within 2 % (measured 6.77 N
    # against 6.73 N). The task controller's decoupling fades out at rest
    # in Stage III; when it did not, it added 0.99 N along u: 7.76 N, 15 %.
    # IC's law (its spring along u) likewise: 56.26 N against 56.26 N.
    for name in ("MSEA", "IC"):
        run = logs[name]
        window = run.time_s >= run.time_s[-1] - 0.5
        law_N = np.mean(run.telemetry["force_N"][window])
        assert metrics[name]["clamping"]["steady_force_N"] == pytest.approx(law_N, rel=0.02), name
