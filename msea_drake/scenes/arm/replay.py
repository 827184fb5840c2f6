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

#: Largest tolerated replay size (bytes): 20 MiB.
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
        RuntimeError: if the file would exceed MAX_REPLAY_BYTES (20 MiB), with
            what to do (:func:`replay_too_large_message`).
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
    size_bytes = len(html.encode())
    if size_bytes > MAX_REPLAY_BYTES:
        raise RuntimeError(replay_too_large_message(size_bytes))
    Path(path).write_text(html)
    return Path(path)


def replay_too_large_message(size_bytes: int) -> str:
    """Why a replay of ``size_bytes`` bytes is refused, and what to do (one line).

    Nearly all of a large replay is the robot's visual meshes, which the
    file embeds: the loader simplifies those over the triangle budget
    (``msea_drake.robots.visual_meshes``) when ``fast_simplification`` is
    installed, and leaves glTF meshes and OBJ meshes with their own
    materials as they are.
    """
    from msea_drake.robots.visual_meshes import VISUAL_TRIANGLE_BUDGET

    try:
        import fast_simplification  # noqa: F401  (what simplifies the meshes)

        missing = False
    except ImportError:
        missing = True
    mib = 1024 * 1024
    if missing:
        what = (
            "install the python package fast_simplification (pip install "
            f"'msea_drake[robots]': visual meshes over {VISUAL_TRIANGLE_BUDGET} triangles are "
            "then simplified), give robot.model lighter visual meshes"
        )
    else:
        what = (
            f"give robot.model lighter visual meshes (those over {VISUAL_TRIANGLE_BUDGET} "
            "triangles are simplified already; glTF meshes and OBJ meshes with their own .mtl "
            "are not)"
        )
    return (
        f"replay.html would be {size_bytes / mib:.1f} MiB, over the replay's limit of "
        f"{MAX_REPLAY_BYTES / mib:.0f} MiB (MAX_REPLAY_BYTES); the run's results (summary.json, "
        f"figures) are written. To get a replay, {what}, or shorten the run (--duration); "
        "to skip it, run with --no-replay"
    )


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
