"""Keep-out body regions (issue 29, section 3; docs/interpretation.md, "Keep-out parts").

- The parameters: unknown regions and an energy above E_SAFE are refused
  by name.
- The law: toward an obstacle flagged keep-out, MSEA's tick uses
  ``keep_out_energy_J`` in place of E_SAFE (a smaller eq. (20) hand-over
  stiffness, and in Stage II a plan that brakes to rest at the bubble);
  toward the others, E_SAFE as before.
- The table: the flags follow the scene's body regions.
- Closed loop: the hard-case campaign's whole-body sample 1 (seed 10), where
  the reference reaches through the head: MSEA touched the skull at
  104.5 N with every part budgeted E_SAFE (IC 159.9 N); with the default
  keep-out regions the skull is never touched.
"""

import functools

import pytest

from msea_drake.campaign.falsify import OBJECTIVES
from msea_drake.campaign.sampling import draw_sample, load_case_bases
from msea_drake.controllers.registry import keep_out_flags
from msea_drake.core.controllers import ControllerInput, MseaController
from msea_drake.core.fsm import Stage
from msea_drake.core.params import MseaParams, RobotLimits
from msea_drake.humans.regions import human_region
from msea_drake.scenes.arm.campaign import HARD_CASES_SPREAD
from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.run_metrics import arm_metrics
from msea_drake.scenes.arm.scenario import load_arm_scenario
from msea_drake.stack_config import StackConfig

PARAMS = MseaParams(safe_energy_J=0.3, keep_out_energy_J=0.001)


def test_unknown_keep_out_region_is_refused_by_name():
    with pytest.raises(ValueError, match="keep_out_regions"):
        MseaParams(keep_out_regions=("brain",))
    with pytest.raises(ValueError, match="keep_out_regions"):
        MseaParams(keep_out_regions="skull")  # a string is not a list of regions


def test_keep_out_energy_above_e_safe_is_refused_by_name():
    with pytest.raises(ValueError, match=r"keep_out_energy_J = 0\.5 is out of range"):
        MseaParams(safe_energy_J=0.3, keep_out_energy_J=0.5)
    with pytest.raises(ValueError, match="keep_out_energy_J"):
        MseaParams(keep_out_energy_J=0.0)


def _input(obstacle_index: int, stage: Stage) -> ControllerInput:
    return ControllerInput(
        time_s=0.0,
        position_m=0.0,
        velocity_m_per_s=0.3,
        reference_position_m=0.05,
        effective_mass_kg=2.0,
        max_force_N=100.0,
        stage=float(stage),
        available_distance_m=0.04,
        separation_distance_m=0.06,
        closing_speed_m_per_s=0.3,
        obstacle_index=obstacle_index,
    )


def test_the_tick_budgets_keep_out_energy_toward_a_keep_out_obstacle():
    robot = RobotLimits(mass_kg=2.0, max_force_N=100.0)
    controller = MseaController(robot, PARAMS, keep_out=(False, True))
    state = controller.initial_state()
    controller.step(state, _input(0, Stage.AT_CONTACT))
    normal = controller.handover_stiffness_N_per_m(2.0, 0.05, 0.0)
    assert controller.params.safe_energy_J == 0.3
    controller.step(state, _input(1, Stage.AT_CONTACT))
    keep_out = controller.handover_stiffness_N_per_m(2.0, 0.05, 0.0)
    assert controller.params.safe_energy_J == 0.001
    # Eq. (20): k = 2 E / x^2 (capped at k_0): 300 x smaller at 5 cm.
    assert keep_out == pytest.approx(2 * 0.001 / 0.05**2)
    assert keep_out < normal / 100.0
    # Stage II toward the keep-out part brakes at least as hard as toward the other.
    _, toward_other = MseaController(robot, PARAMS, keep_out=(False, True)).step(
        state, _input(0, Stage.COLLISION_EXPECTED)
    )
    _, toward_keep_out = MseaController(robot, PARAMS, keep_out=(False, True)).step(
        state, _input(1, Stage.COLLISION_EXPECTED)
    )
    assert toward_keep_out.force_N <= toward_other.force_N
    # Without flags (the slider), every obstacle is budgeted E_SAFE.
    plain = MseaController(robot, PARAMS)
    plain.step(state, _input(1, Stage.AT_CONTACT))
    assert plain.params.safe_energy_J == 0.3


def test_the_flags_follow_the_body_regions():
    regions = tuple(human_region(name) for name in ("hand", "skull", "neck", "chest"))
    stack = StackConfig(msea=PARAMS, body_regions=regions)
    assert keep_out_flags(stack) == (False, True, True, False)
    assert keep_out_flags(StackConfig(msea=PARAMS)) == ()


@functools.cache
def _sample_1_msea(keep_out: bool):
    bases = load_case_bases(HARD_CASES_SPREAD, load_arm_scenario)
    sample = draw_sample(bases, HARD_CASES_SPREAD, 10, 1)
    scenario = sample.scenario
    if not keep_out:
        scenario = scenario.with_values({"msea.keep_out_regions": ()})
    model = scenario.scene.contact_model
    built = build_arm_diagram(scenario, "MSEA", contact_model=model)
    return sample, scenario, arm_metrics(built, simulate_arm(built), model)


@pytest.mark.slow
def test_msea_never_touches_the_skull_of_the_whole_body_sample_1():
    sample, _, without = _sample_1_msea(False)
    _, scenario, with_keep_out = _sample_1_msea(True)
    assert sample.case == "whole_body"
    assert scenario.msea.keep_out_regions == ("skull", "face", "neck")
    objective = OBJECTIVES["keep_out_peak_N"].value
    # Budgeted E_SAFE, the skull is hit (104.5 N measured; its ISO/TS 15066
    # row permits no transient contact at all).
    assert objective({"MSEA": without}, scenario)[0] > 50.0
    assert objective({"MSEA": with_keep_out}, scenario) == (0.0, {"keep_out_contacts": 0})
    assert all(
        contact["body_region"] not in scenario.msea.keep_out_regions
        for contact in with_keep_out["contacts"]
    )
    assert with_keep_out["all_finite"] and not with_keep_out["fault_latched"]
