"""What a scene offers the MSEA stack (``msea_drake.diagrams.msea_stack``).

A scene is the physical world and the task: a MultibodyPlant with the robot
and N obstacles, their driven paths, the robot's reference, and the
projection of the robot's state on each obstacle's contact axis. The stack
(range sensor -> PerceptionEstimator -> StageFsm -> TankImpedanceController)
is the same for every scene: an arm is "another scene plus a projection".
The paper's 1-DOF slider (``msea_drake.scenes.slider.world``) implements
this protocol; write your own scene by implementing it too.
"""

from typing import Protocol

from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Context, DiagramBuilder, InputPort, OutputPort

from msea_drake.diagrams.scene_types import SceneObstacle


class Scene(Protocol):
    """A world and a task for the MSEA stack.

    Attributes:
        plant: the finalized MultibodyPlant (discrete, one step per control
            period).
        scene_graph: its SceneGraph (the range sensor queries it).
        robot_model: the robot's model instance.
        robot_actuation_input_port: the robot's actuation (left unconnected
            by the scene: ``connect_actuation`` wires it).
        robot_state_output_port: the robot's plant state.
        contact_results_output_port: the plant's ContactResults.
        interaction_force_output_port: the contact force on the robot whose
            magnitude decides Stage III (N, any size: the FSM takes its norm;
            the slider's is the scalar F_I, the arm's a world vector).
        robot_geometry_ids: the robot's collision GeometryIds (tuple).
        obstacles: the obstacles (tuple of SceneObstacle), N >= 1.

    Optional: ``actuator_force_limit_N`` (N), the limit of the actuator that
    applies the controller's force along u directly (the slider's F_m): the
    stack's controller then clamps its ``force_N`` to it whatever the F_m,u
    of its input (``TankImpedanceController``'s ``max_force_N``). A scene
    that maps the force to several actuators (an arm) clamps their efforts
    itself and leaves it out.
    """

    plant: MultibodyPlant
    scene_graph: SceneGraph
    robot_model: ModelInstanceIndex
    robot_actuation_input_port: InputPort
    robot_state_output_port: OutputPort
    contact_results_output_port: OutputPort
    interaction_force_output_port: OutputPort
    robot_geometry_ids: tuple
    obstacles: tuple[SceneObstacle, ...]

    def set_initial_state(self, root_context: Context) -> None:
        """Writes the scene's initial state into a diagram Context."""
        ...

    def add_contact_axes(self, builder: DiagramBuilder, range_sensor) -> OutputPort:
        """Adds the projection on each obstacle's axis; returns the port.

        The port carries N rows of ``msea_drake.core.axis.AXIS_FIELDS``. It
        must not depend on the actuation input (no algebraic loop with the
        controller): use the plant state, the reference and the sensor's
        held geometry.
        """
        ...

    def add_approach_acceleration(self, builder: DiagramBuilder, controller) -> OutputPort:
        """Adds the robot's acceleration along each axis (N, m/s^2).

        ``controller`` is the TankImpedanceController: its
        ``applied_force_N`` (the force held since the last tick, a state
        output port) allows a model-based estimate (eq. 1).
        """
        ...

    def connect_actuation(self, builder: DiagramBuilder, controller, fsm) -> None:
        """Maps the controller's force along the critical axis to actuation.

        ``controller`` is the TankImpedanceController (``force_N`` along the
        axis, the latched ``telemetry`` with k and b along it); ``fsm`` is
        the StageFsm, whose ``decision`` port names the critical obstacle
        (a scene with several axes needs it to know which one the force is
        along).
        """
        ...
