"""The arm controller side's shared blocks: the TCP reference and the joint damping compensation.

:func:`add_cartesian_reference` and :func:`add_joint_damping_compensation`
are used by the MSEA diagram (``msea_drake.scenes.arm.diagram``), by the
remote controller Diagram (``controller_diagram``) and by the C++ reference
diagram (``cpp_reference``). Neither needs the world: the contact forces on
the person are the station's (``msea_drake.scenes.arm.station``).
"""

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, MatrixGain

from msea_drake.diagrams.sources import add_sinusoid_state
from msea_drake.scenes.arm.scenario import CartesianReference

#: Knot spacing (s) of a held reference's cubic Hermite trajectory: exact
#: value and slope at every knot, a 0.15 m, 3.5 rad/s sinusoid within
#: h^4 a w^4 / 384 ~ 6e-14 m between them.
HELD_REFERENCE_KNOT_S = 1e-3


def add_cartesian_reference(builder: DiagramBuilder, reference: CartesianReference):
    """[p_ref, dp_ref/dt] (6) from C++ systems (``diagrams.sources``).

    The sinusoids of C++ ``Sine``; with ``reference.hold_after_s`` a C++
    ``TrajectorySource`` of the same reference, sampled as a cubic Hermite
    spline (value and velocity at every ``HELD_REFERENCE_KNOT_S``) up to the
    hold and constant after it.
    """
    if reference.hold_after_s is not None:
        from pydrake.systems.primitives import TrajectorySource
        from pydrake.trajectories import PiecewisePolynomial

        hold_s = reference.hold_after_s
        count = max(2, int(np.ceil(hold_s / HELD_REFERENCE_KNOT_S)) + 1)
        times = [*np.linspace(0.0, hold_s, count), hold_s + 1e3]
        positions = np.array([reference.position_m(time_s) for time_s in times]).T
        # At rest from the hold knot on (velocity_m_per_s(t_h) = 0): the last
        # segment before it takes a velocity step, if any, within one knot.
        velocities = np.array([reference.velocity_m_per_s(time_s) for time_s in times]).T
        trajectory = PiecewisePolynomial.CubicHermite(times, positions, velocities)
        source = builder.AddNamedSystem(
            "tcp_reference", TrajectorySource(trajectory, output_derivative_order=1)
        )
        return source.get_output_port()
    return add_sinusoid_state(
        builder,
        "tcp_reference",
        reference.amplitude_m,
        reference.angular_frequency_rad_per_s,
        reference.phase_rad,
        offset=reference.center_m,
    ).get_output_port()


def add_joint_damping_compensation(builder: DiagramBuilder, control, state_port, torque_port):
    """tau = tau_ctrl + D v: cancels the model's own viscous joint damping.

    A model may declare viscous joint damping D (URDF ``<dynamics
    damping>``; a shipped 7-joint arm has 2-10 N m s/rad), which the plant applies.
    The arm's task law has no term for it, and uncompensated it holds the
    TCP back by 0.2 m on the default sweep; a real arm's controller
    compensates its identified friction, and so does this feedforward (C++
    systems, no Python call per tick). Compensating exactly the plant's D
    leaves the closed loop as passive as on an undamped arm: it adds back
    only what the model's damping takes out. Without damping in the model
    the port is returned unchanged.

    Args:
        builder: the builder.
        control: the ``ArmControlPlant`` (its ``info`` has D).
        state_port: the arm's [q, v] (2n) output port.
        torque_port: the controller's joint torques (n) (N m).

    Returns:
        The output port to connect to the plant's actuation input.
    """
    damping = control.info.joint_damping_N_m_s_per_rad
    if not np.any(damping):
        return torque_port
    joints = damping.size
    gain = builder.AddNamedSystem(
        "joint_damping_compensation",
        MatrixGain(np.hstack((np.zeros((joints, joints)), np.diag(damping)))),
    )
    adder = builder.AddNamedSystem("actuation_with_damping_compensation", Adder(2, joints))
    builder.Connect(state_port, gain.get_input_port())
    builder.Connect(torque_port, adder.get_input_port(0))
    builder.Connect(gain.get_output_port(), adder.get_input_port(1))
    return adder.get_output_port()
