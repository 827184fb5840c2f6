"""The arm job's replay: one run recorded as a self-contained Meshcat HTML file.

The camera opens on the run's first contact, once the run is recorded
(``msea_drake.scenes.arm.contact_framing.frame_first_contact``: the contact
point and the TCP in view and not hidden by the robot, the person or the
table); a run without contact keeps the scene's framing. Moved from
``msea_drake.scenes.arm.job``, which re-exports it.
"""

import math
from pathlib import Path

from msea_drake.controllers.registry import MSEA
from msea_drake.scenes.arm.diagram import build_arm_diagram
from msea_drake.scenes.arm.run_log import simulate_arm
from msea_drake.scenes.arm.scenario import ArmScenario
from msea_drake.scenes.arm.scene_config import scene_config

#: Largest tolerated replay size (bytes).
MAX_REPLAY_BYTES = 20 * 1024 * 1024


def write_replay(
    scenario: ArmScenario, path: Path, *, contact_model=None, controller=MSEA, meshcat=None
):
    """Records one run and saves it as a self-contained Meshcat HTML file.

    Args:
        scenario: the arm experiment.
        path: the HTML file to write.
        contact_model: overrides the scenario's.
        controller: the controller of the recorded run (default MSEA).
        meshcat: where to record (None: a fresh one on a free port).

    Returns:
        ``path``.

    Raises:
        RuntimeError: if the file would exceed 20 MB.
    """
    from msea_drake.diagrams.meshcat_server import start_meshcat

    if meshcat is None:
        meshcat = start_meshcat(port=0, quiet=True)
    built = build_arm_diagram(scenario, controller, contact_model=contact_model, meshcat=meshcat)
    from msea_drake.perception.cloud_visualizer import REPLAY_CLOUD_POINTS
    from msea_drake.scenes.arm.contact_framing import frame_first_contact
    from msea_drake.scenes.arm.visualization import CLOUD_SYSTEM_NAME

    if built.diagram.HasSubsystemNamed(CLOUD_SYSTEM_NAME):
        # The depth camera's points: one object per frame (a recording
        # animates properties, not geometry), within the point budget.
        frames = math.ceil(scenario.duration_s / scenario.estimator.sample_period_s) + 1
        per_frame = max(1, REPLAY_CLOUD_POINTS // frames)
        built.diagram.GetSubsystemByName(CLOUD_SYSTEM_NAME).record_frames(per_frame)
    log = simulate_arm(built, record=True)
    # The camera onto the first contact: known only now, and only the
    # viewer's (the run is recorded already).
    frame_first_contact(built, log, scene_config(scenario, contact_model), meshcat)
    html = meshcat.StaticHtml()
    if len(html.encode()) > MAX_REPLAY_BYTES:
        raise RuntimeError(f"replay.html would be {len(html) / 1e6:.1f} MB (more than 20 MB)")
    Path(path).write_text(html)
    return Path(path)


def replay_framing(scenario: ArmScenario, *, contact_model=None, controller=MSEA):
    """The camera and legend :func:`write_replay` opens on, without recording it.

    The same run (a Meshcat only watches it), simulated without a Meshcat:
    the first contact's framing, or the scene's without a contact.

    Args:
        scenario: the arm experiment.
        contact_model: overrides the scenario's.
        controller: the controller of the run (default MSEA).

    Returns:
        The ``SceneFraming`` (``msea_drake.scenes.arm.scene_framing``).
    """
    from msea_drake.scenes.arm.contact_framing import first_contact_framing
    from msea_drake.scenes.arm.visualization import legend_aspect, scenario_framing

    built = build_arm_diagram(scenario, controller, contact_model=contact_model)
    log = simulate_arm(built)
    found = first_contact_framing(
        built, log, scene_config(scenario, contact_model), legend_aspect()
    )
    return found[1] if found else scenario_framing(scenario, contact_model)
