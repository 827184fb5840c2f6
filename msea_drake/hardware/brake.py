"""The robot side's brake: joint damping to rest, then a hold.

What the simulated station does when no valid command is fresh (command
silence longer than ``expire_s``, or before the first command), and what the
controller process commands when it has no valid status: gravity and the
bias forces compensated, the joint velocities decayed with the time
constant tau (commanded acceleration -v / tau, through the mass matrix, so
every joint stops alike), and, once every joint is slower than
``BRAKE_HOLD_SPEED_RAD_PER_S``, held where it stopped, critically damped
(acceleration (q_hold - q) / (4 tau^2) - v / tau). Clamped to the model's
effort limits, which may make it slower, never stronger.
"""

import numpy as np

#: Time constant (s) of the brake: the joint velocities decay as e^(-t/tau).
BRAKE_TIME_CONSTANT_S = 0.05
#: Joint speed (rad/s) under which the brake holds the arm where it is.
BRAKE_HOLD_SPEED_RAD_PER_S = 0.01


class Brake:
    """Damping to rest, then a hold, with gravity compensated (module doc).

    Args:
        control: the robot's ``ArmControlPlant`` (its model and limits).
    """

    def __init__(self, control):
        self._control = control
        self._plant = control.plant
        self._context = self._plant.CreateDefaultContext()
        self._limits = np.asarray(control.torque_limits_N_m, dtype=float)
        self._hold_rad = None

    @property
    def holding(self) -> bool:
        """Whether the arm came to rest and is held (since the last release)."""
        return self._hold_rad is not None

    def release(self) -> None:
        """A valid command arrived: the next brake starts by damping again."""
        self._hold_rad = None

    def torque(self, state) -> np.ndarray:
        """The brake's joint torque (N m) at [q, v], within the effort limits."""
        plant = self._plant
        n = plant.num_velocities()
        q, v = state[:n], state[n:]
        plant.SetPositionsAndVelocities(self._context, state)
        gravity = plant.CalcGravityGeneralizedForces(self._context)
        # The mass matrix itself as the gain: M vdot = -M v / tau decays every
        # joint with tau, whatever the coupling (a diagonal gain leaves slow
        # coupled modes). The bias C(q, v) v is compensated too.
        mass = plant.CalcMassMatrix(self._context)
        bias = plant.CalcBiasTerm(self._context)
        tau_s = BRAKE_TIME_CONSTANT_S
        acceleration = -v / tau_s
        if self._hold_rad is None and np.max(np.abs(v)) < BRAKE_HOLD_SPEED_RAD_PER_S:
            self._hold_rad = q.copy()
        if self._hold_rad is not None:
            # Critically damped about the stop: qddot = (q_hold - q) / (4 tau^2) - v / tau.
            acceleration = acceleration + (self._hold_rad - q) / (4.0 * tau_s**2)
        torque = mass @ acceleration + bias - gravity
        return np.clip(torque, -self._limits, self._limits)
