"""The arm job's replay: one run recorded as a self-contained Meshcat HTML file.

Moved from ``msea_drake.scenes.arm.job``, which re-exports it.
"""

import math
from pathlib import Path

from msea_drake.controllers.registry import MSEA
from msea_drake.scenes.arm.diagram import build_arm_diagram
from msea_drake.scenes.arm.run_log import simulate_arm
from msea_drake.scenes.arm.scenario import ArmScenario

#: Largest tolerated replay size (bytes).
MAX_REPLAY_BYTES = 20 * 1024 * 1024


def write_replay(
    scenario: ArmScenario, path: Path, *, contact_model=None, controller=MSEA, meshcat=None
):
    """Records one run and saves it as a self-contained Meshcat HTML file.

    Raises:
        RuntimeError: if the file would exceed 20 MB.
    """
    from msea_drake.diagrams.meshcat_server import start_meshcat

    if meshcat is None:
        meshcat = start_meshcat(port=0, quiet=True)
    built = build_arm_diagram(scenario, controller, contact_model=contact_model, meshcat=meshcat)
    from msea_drake.perception.cloud_visualizer import REPLAY_CLOUD_POINTS
    from msea_drake.scenes.arm.visualization import CLOUD_SYSTEM_NAME

    if built.diagram.HasSubsystemNamed(CLOUD_SYSTEM_NAME):
        # The depth camera's points: one object per frame (a recording
        # animates properties, not geometry), within the point budget.
        frames = math.ceil(scenario.duration_s / scenario.estimator.sample_period_s) + 1
        per_frame = max(1, REPLAY_CLOUD_POINTS // frames)
        built.diagram.GetSubsystemByName(CLOUD_SYSTEM_NAME).record_frames(per_frame)
    simulate_arm(built, record=True)
    html = meshcat.StaticHtml()
    if len(html.encode()) > MAX_REPLAY_BYTES:
        raise RuntimeError(f"replay.html would be {len(html) / 1e6:.1f} MB (more than 20 MB)")
    Path(path).write_text(html)
    return Path(path)
