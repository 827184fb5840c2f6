"""A built arm diagram and its handles: :class:`ArmDiagram`.

What ``msea_drake.scenes.arm.diagram.build_arm_diagram`` returns, and what
the run log (``msea_drake.scenes.arm.run_log``) and the contact-pair queries
(``msea_drake.scenes.arm.contact_pairs``) read. Moved from
``msea_drake.scenes.arm.diagram``, which re-exports it.
"""

import dataclasses

from pydrake.systems.framework import Diagram
from pydrake.systems.primitives import VectorLogSink

from msea_drake.diagrams.msea_stack import MseaStack
from msea_drake.scenes.arm.msea_scene import ArmMseaScene
from msea_drake.scenes.arm.scenario import ArmScenario


@dataclasses.dataclass
class ArmDiagram:
    """A built arm diagram and its handles.

    Attributes:
        diagram: the Diagram.
        scenario: the ArmScenario.
        controller_name: one of ``ARM_CONTROLLER_NAMES`` (the controller
            table, ``msea_drake.controllers.registry``).
        scene: the ArmMseaScene.
        stack: the MSEA stack's handles.
        loggers: VectorLogSinks by name.
        visualizer: the MeshcatVisualizer or None.
        meshcat: the Meshcat or None.
    """

    diagram: Diagram
    scenario: ArmScenario
    controller_name: str
    scene: ArmMseaScene
    stack: MseaStack
    loggers: dict[str, VectorLogSink]
    visualizer: object | None = None
    meshcat: object | None = None
