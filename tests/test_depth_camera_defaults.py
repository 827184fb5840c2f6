"""The depth camera's defaults on arm.yaml keep the arm claims (issue 29, "Unseen is not free").

Its own file so that pytest-xdist (``--dist loadfile``) runs it beside the
other camera claims, not after them: each is two 6 s rendered runs.
"""

import pytest
from test_depth_camera import require_egl
from test_depth_camera_claims import _metrics

from msea_drake.scenes.arm.scenario import load_arm_scenario

pytestmark = pytest.mark.slow


def test_the_cameras_defaults_on_arm_yaml_keep_the_claims():
    """What a user gets by default (issue 29, "Unseen is not free"):
    ``sensor.kind: depth_camera`` on arm.yaml and nothing else set. With an
    overhead constant pose and the range to the visible points only, the
    hidden side of the hand read as free and MSEA peaked at 126.9 N against
    IC's 63.4 N (2.0 x), E_III 1.64 E_SAFE. The defaults now: the remembered
    capsule, a lost part's range closing in at 2 m/s, and the camera placed
    from the scene (docs/perception.md): measured MSEA/IC 0.19-0.22 and
    E_III = E_SAFE on seeds 0-3. With arm.yaml's contact speed limit
    (0.2 m/s) MSEA stops short of the hand on seed 0: no contact."""
    require_egl()
    scenario = load_arm_scenario().with_values({"sensor.kind": "depth_camera"})
    camera = scenario.sensor.camera
    assert camera.range_model == "capsule" and camera.unseen_human_speed_m_per_s == 2.0
    assert not camera.is_placed  # the scene places it
    ic = _metrics(scenario, "IC")
    msea = _metrics(scenario, "MSEA")
    # IC meets the person; MSEA brakes in Stage II and, with arm.yaml's
    # contact speed limit, stops short of them on seed 0 (before it: one
    # touch at 0.22 m/s, 16.4 N, E_III = E_SAFE).
    assert ic["contacts"]
    assert msea["stage_time_s"]["II"] > 0.5
    assert msea["peak_interaction_force_N"] <= 0.5 * ic["peak_interaction_force_N"]
    if msea["contacts"]:
        assert msea["max_energy_stage3_J"] <= 1.05 * scenario.msea.safe_energy_J
