"""The claims with the depth camera as the range sensor, closed loop (docs/perception.md).

The shipped camera on the default scene (the tripod) and over the whole-body
person: MSEA's peak contact force at most half IC's, and the energy along u
in Stage III at most E_SAFE (eq. 20's limit, which the law holds exactly:
1.0000000000000002 E_SAFE is measured, so the tolerance is 1e-9 J), with the
same scenario, seed and camera for both controllers. Full 6 s runs at the
shipped 320x240, 30.3 Hz (about 25 s a run): the claims are about the whole
sweep, whose peaks come at its second and third touches.

The camera over the table (``arm_depth_camera.yaml``) is not here: its
claims fail (0.51 and 1.23 E_SAFE, the hand hidden by the robot in the last
frames before a touch), a limit docs/perception.md states with its numbers.
"""

import numpy as np
import pytest
from test_depth_camera import require_egl

from msea_drake.scenes.arm.diagram import build_arm_diagram, simulate_arm
from msea_drake.scenes.arm.job import arm_metrics
from msea_drake.scenes.arm.scenario import load_arm_scenario

pytestmark = pytest.mark.slow


def _metrics(scenario, controller_name: str) -> dict:
    built = build_arm_diagram(scenario, controller_name)
    log = simulate_arm(built)
    assert not log.fault_latched, controller_name
    assert np.all(np.isfinite(log.robot_position_rad)), controller_name
    return arm_metrics(built, log, scenario.scene.contact_model)


@pytest.mark.parametrize("name", ["arm_depth_camera_tripod", "arm_whole_body_depth_camera"])
def test_msea_with_the_camera_halves_ics_peak_and_keeps_e_safe(name):
    require_egl()
    scenario = load_arm_scenario(name)
    assert scenario.sensor.kind == "depth_camera"
    ic = _metrics(scenario, "IC")
    msea = _metrics(scenario, "MSEA")
    # IC meets the person, and MSEA approaches them: it brakes in Stage II.
    # With arm.yaml's contact speed limit (0.2 m/s) it may stop short and
    # touch nothing (measured on the whole-body scene); where it touches, in
    # Stage III at E_SAFE.
    assert ic["contacts"]
    assert msea["stage_time_s"]["II"] > 0.5
    assert msea["peak_interaction_force_N"] <= 0.5 * ic["peak_interaction_force_N"]
    if msea["contacts"]:
        assert msea["stage_time_s"]["III"] > 0.0
        assert msea["max_energy_stage3_J"] <= scenario.msea.safe_energy_J + 1e-9
    # Every contact within its own region's transient limit.
    assert msea["all_contacts_respect_transient_limit"]
    # No contact on a keep-out part (msea.keep_out_regions: skull, face, neck).
    keep_out = set(scenario.msea.keep_out_regions)
    assert keep_out and not any(c["body_region"] in keep_out for c in msea["contacts"])
