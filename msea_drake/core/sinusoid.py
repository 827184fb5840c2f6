"""A sinusoidal path x(t) = offset + amplitude sin(omega t + phase).

Used for the reference x_V(t) and the obstacle path x_O(t) of the paper's
Section V (2 sin t and 2.5 - sin t). ``position_m`` and ``velocity_m_per_s``
take a float (plain ``math``, fast enough for a per-step Drake source) or a
numpy array.
"""

import dataclasses
import math

import numpy as np

from msea_drake.core.validation import require_finite


@dataclasses.dataclass(frozen=True)
class Sinusoid:
    """x(t) = offset + amplitude sin(omega t + phase).

    Attributes:
        offset_m: mean position (m), finite.
        amplitude_m: amplitude (m), finite; negative flips the phase
            (Section V's obstacle: offset 2.5, amplitude -1).
        angular_frequency_rad_per_s: omega (rad/s), finite.
        phase_rad: phase (rad), finite.
    """

    offset_m: float = 0.0
    amplitude_m: float = 2.0
    angular_frequency_rad_per_s: float = 1.0
    phase_rad: float = 0.0

    def __post_init__(self):
        for field in dataclasses.fields(self):
            require_finite(field.name, getattr(self, field.name))

    def position_m(self, time_s):
        """x(t) in m."""
        if isinstance(time_s, float | int):
            angle = self.angular_frequency_rad_per_s * time_s + self.phase_rad
            return self.offset_m + self.amplitude_m * math.sin(angle)
        angle = self.angular_frequency_rad_per_s * np.asarray(time_s) + self.phase_rad
        return self.offset_m + self.amplitude_m * np.sin(angle)

    def velocity_m_per_s(self, time_s):
        """xdot(t) in m/s."""
        omega = self.angular_frequency_rad_per_s
        if isinstance(time_s, float | int):
            return self.amplitude_m * omega * math.cos(omega * time_s + self.phase_rad)
        return self.amplitude_m * omega * np.cos(omega * np.asarray(time_s) + self.phase_rad)

    @property
    def max_speed_m_per_s(self) -> float:
        """max |xdot| over time, in m/s."""
        return abs(self.amplitude_m * self.angular_frequency_rad_per_s)
