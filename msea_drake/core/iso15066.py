"""ISO/TS 15066:2016 formulas and body-region limits (pure math, no Drake).

Two collaborative-operation modes of ISO/TS 15066 are covered:

* Speed and separation monitoring (SSM, clause 5.5.4): the protective
  separation distance

      S_p = S_h + S_r + S_s + C + Z_d + Z_r                       (ISO/TS 15066 eq. 1)

  with, for constant speeds and a constant braking deceleration a,
  S_h = v_h (T_r + T_s) (the human's travel while the robot reacts and stops),
  S_r = v_r T_r (robot travel during its reaction time), S_s = v_r^2 / (2 a)
  (its stopping distance), T_s = v_r / a (its stopping time), C the intrusion
  distance and Z_d, Z_r the sensor and robot position uncertainties. This is
  the closed form D - C >= v_r T_r + v_r^2 / (2 a) + v_h (T_r + v_r / a) used,
  for instance, by CNR-STIIMA-IRAS/ssm_safety. v_h defaults to the ISO 13855
  walking speed (1.6 m/s beyond 0.5 m, 2.0 m/s closer).
* Power and force limiting (PFL, clause 5.5.5 and Annex A): a transient
  contact between a robot of effective mass m_R and a body region of mass
  m_H and stiffness k (a linear spring) transfers E = F^2 / (2 k) at peak
  force F (Annex A eq. A.2), so the largest allowed relative speed is
  v = F_T / sqrt(mu k) with mu = (1/m_H + 1/m_R)^-1 (eqs. A.3 and A.6).

This module holds the one body-region table of the package
(:data:`BODY_REGION_TABLE`); every other view is derived from it:

* :data:`BODY_REGIONS` (here): the regions where ISO/TS 15066 permits
  transient contact, as :class:`BodyRegion` entries with their force and
  energy limits, under the one name of each region ("hand", "forearm",
  "upper_arm", "chest", ...; :data:`BODY_REGION_ISO_NAMES` gives the ISO
  label each stands for, "hand_fingers", "forearm_wrist", ...);
* ``msea_drake.core.bubble.ISO_TS_15066_BODY_REGIONS``: (k, m_H) of every
  region, including those without a transient limit, for eq. (10)'s K_m and
  K_s.

Sources of the numbers (ISO/TS 15066:2016 Annex A, Tables A.2 and A.3, as
reproduced in public code; the standard itself is not freely available, so
verify against it before relying on them):

* stiffness k and effective mass m_H: ignc-research/IR-DRL ``collision.py``
  ("Based on ISO/TS 15066"); the effective masses agree with other public
  ISO/TS 15066 tables;
* quasi-static force limits, and transient = 2 x quasi-static: the public
  ISO 10218-2:2025 Annex A PFL calculators (same values as ISO/TS 15066
  Table A.2; ISO 10218-2:2025 carries over the ISO/TS 15066 body model);
* energy limits: JakobThumm/sara-shield configuration ("From ISO/TS
  15066:2016") where it gives one (chest 1.6 J, upper arm 1.5 J, forearm
  1.3 J, hand 0.49 J); the others are E = F_T^2 / (2 k) (marked "derived"),
  which agrees with the sara-shield values within 7 % (hand 0.52 J against
  0.49 J, forearm 1.28 J against 1.3 J, chest 1.57 J against 1.6 J).

The skull, face and neck carry no transient limit here (ISO/TS 15066 does not
permit transient contact with them; the public quasi-static figures found
for them are unconfirmed), nor do the thighs and lower legs (no confirmed
force limit found): they keep k and m_H only, for the bubble.
"""

import dataclasses
import math
from types import MappingProxyType
from typing import NamedTuple

from msea_drake.core.validation import (
    require_choice,
    require_non_negative,
    require_positive,
)

#: ISO 13855 approach speed of a walking human beyond 0.5 m (m/s).
HUMAN_WALKING_SPEED_M_PER_S = 1.6
#: ISO 13855 approach speed within 0.5 m (hand/arm movement, m/s).
HUMAN_REACHING_SPEED_M_PER_S = 2.0
#: Separation below which ISO 13855 uses the reaching speed (m).
HUMAN_REACHING_DISTANCE_M = 0.5


@dataclasses.dataclass(frozen=True)
class BodyRegion:
    """Biomechanical limits of one body region (ISO/TS 15066 Annex A).

    Attributes:
        name: the region's name, e.g. "hand" (``BodyRegionRow.name``; the
            ISO/TS 15066 label is ``BODY_REGION_ISO_NAMES[name]``).
        effective_mass_kg: m_H, the region's effective mass (Table A.3), > 0.
        stiffness_N_per_m: k, its effective spring constant (Table A.3), > 0.
        quasi_static_force_N: the quasi-static (clamping) force limit (Table
            A.2), > 0.
        transient_force_N: the transient (free-recoil) force limit, > 0; twice
            the quasi-static one for the regions listed here.
        energy_limit_J: the transferable energy limit, > 0.
    """

    name: str
    effective_mass_kg: float
    stiffness_N_per_m: float
    quasi_static_force_N: float
    transient_force_N: float
    energy_limit_J: float

    def __post_init__(self):
        if not self.name or not isinstance(self.name, str):
            raise ValueError(f"name = {self.name!r} is not allowed: it must be a non-empty str")
        for field in dataclasses.fields(self):
            if field.name != "name":
                require_positive(f"{self.name}.{field.name}", getattr(self, field.name))

    @property
    def quasi_static_force_limit_N(self) -> float:
        """The quasi-static force limit (N), the arm scene's name for it."""
        return self.quasi_static_force_N

    @property
    def transient_force_limit_N(self) -> float:
        """The transient force limit F_T (N), the arm scene's name for it."""
        return self.transient_force_N

    @property
    def safe_energy_J(self) -> float:
        """E = F_T^2 / (2 k): the energy the region's spring stores at F_T (J).

        The E_SAFE a scenario derives from the region
        (scenario option ``body_region.safe_energy``).
        """
        return transferred_energy_J(self.transient_force_N, self.stiffness_N_per_m)


class BodyRegionRow(NamedTuple):
    """One row of :data:`BODY_REGION_TABLE` (units as stored in the sources).

    Attributes:
        name: the region's one name in this package ("hand", "forearm", ...):
            scenario files, campaigns and reports use it.
        iso_name: the ISO/TS 15066 body region it stands for, as a label
            ("hand_fingers": hand and fingers), never as a key.
        stiffness_N_per_mm: k (N/mm, as Table A.3 gives it).
        effective_mass_kg: m_H (kg).
        quasi_static_force_N: quasi-static limit (N), or None (no transient
            contact permitted, or no confirmed figure).
        energy_limit_J: energy limit (J) from sara-shield, or None (derived
            as F_T^2 / (2 k) when the region has a force limit).
    """

    name: str
    iso_name: str
    stiffness_N_per_mm: float
    effective_mass_kg: float
    quasi_static_force_N: float | None
    energy_limit_J: float | None


#: The one body-region table (sources: see the module docstring).
BODY_REGION_TABLE = (
    BodyRegionRow("skull", "skull_forehead", 150.0, 4.4, None, None),
    BodyRegionRow("face", "face", 75.0, 4.4, None, None),
    BodyRegionRow("neck", "neck", 50.0, 1.2, None, None),
    BodyRegionRow("back_shoulders", "back_shoulders", 35.0, 40.0, 210.0, None),  # E derived
    BodyRegionRow("chest", "chest", 25.0, 40.0, 140.0, 1.6),
    BodyRegionRow("abdomen", "abdomen", 10.0, 40.0, 110.0, None),  # E derived
    BodyRegionRow("pelvis", "pelvis", 25.0, 40.0, 180.0, None),  # E derived
    BodyRegionRow("upper_arm", "upper_arm_elbow", 30.0, 3.0, 150.0, 1.5),
    BodyRegionRow("forearm", "forearm_wrist", 40.0, 2.0, 160.0, 1.3),
    BodyRegionRow("hand", "hand_fingers", 75.0, 0.6, 140.0, 0.49),
    BodyRegionRow("thigh", "thigh", 50.0, 75.0, None, None),
    BodyRegionRow("lower_leg", "lower_leg", 60.0, 75.0, None, None),
)

_N_PER_MM = 1e3


def transferred_energy_J(force_N: float, stiffness_N_per_m: float) -> float:
    """E = F^2 / (2 k): the energy a linear spring k stores at force F (eq. A.2).

    Args:
        force_N: peak contact force F (N), any sign.
        stiffness_N_per_m: body-region stiffness k (N/m), > 0.

    Returns:
        E in J.
    """
    stiffness_N_per_m = require_positive("stiffness_N_per_m", stiffness_N_per_m)
    return force_N * force_N / (2.0 * stiffness_N_per_m)


def _region(row: BodyRegionRow, name: str) -> BodyRegion:
    stiffness_N_per_m = row.stiffness_N_per_mm * _N_PER_MM
    transient_N = 2.0 * row.quasi_static_force_N
    energy_J = row.energy_limit_J
    if energy_J is None:  # derived: E = F_T^2 / (2 k)
        energy_J = transferred_energy_J(transient_N, stiffness_N_per_m)
    return BodyRegion(
        name,
        row.effective_mass_kg,
        stiffness_N_per_m,
        row.quasi_static_force_N,
        transient_N,
        energy_J,
    )


#: (k in N/m, m_H in kg) of every region of the table, by ISO-style name.
BODY_REGION_MODELS = MappingProxyType(
    {
        row.name: (row.stiffness_N_per_mm * _N_PER_MM, row.effective_mass_kg)
        for row in BODY_REGION_TABLE
    }
)

#: The regions with a transient force limit, by name.
BODY_REGIONS = MappingProxyType(
    {
        row.name: _region(row, row.name)
        for row in BODY_REGION_TABLE
        if row.quasi_static_force_N is not None
    }
)

#: name -> the ISO/TS 15066 region label it stands for ("hand" -> "hand_fingers").
BODY_REGION_ISO_NAMES = MappingProxyType({row.name: row.iso_name for row in BODY_REGION_TABLE})


def body_region(name: str) -> BodyRegion:
    """The ``BODY_REGIONS`` entry of ``name``.

    Raises:
        ValueError: naming the allowed regions, for an unknown name (and the
            name to use, for an ISO/TS 15066 label such as "hand_fingers").
    """
    if name in BODY_REGIONS:
        return BODY_REGIONS[name]
    renamed = {iso: short for short, iso in BODY_REGION_ISO_NAMES.items() if iso != short}
    if name in renamed:
        raise ValueError(
            f"body_region = {name!r} is not allowed: it must be one of {tuple(BODY_REGIONS)} "
            f"(the region {name!r} is called {renamed[name]!r})"
        )
    require_choice("body_region", name, tuple(BODY_REGIONS))
    return BODY_REGIONS[name]


def reduced_mass_kg(human_mass_kg: float, robot_mass_kg: float) -> float:
    """mu = (1/m_H + 1/m_R)^-1, the two-body effective mass (eq. A.3), in kg."""
    human_mass_kg = require_positive("human_mass_kg", human_mass_kg)
    robot_mass_kg = require_positive("robot_mass_kg", robot_mass_kg)
    return human_mass_kg * robot_mass_kg / (human_mass_kg + robot_mass_kg)


def max_transient_speed_m_per_s(
    force_limit_N: float, reduced_mass_kg: float, stiffness_N_per_m: float
) -> float:
    """v = F_T / sqrt(mu k): the largest relative speed of a transient contact (eq. A.6).

    Args:
        force_limit_N: F_T, the region's transient force limit (N), >= 0.
        reduced_mass_kg: mu (kg), > 0 (see ``reduced_mass_kg``).
        stiffness_N_per_m: k (N/m), > 0.

    Returns:
        The relative speed (m/s) at which the contact force just reaches F_T.
    """
    force_limit_N = require_non_negative("force_limit_N", force_limit_N)
    reduced_mass_kg = require_positive("reduced_mass_kg", reduced_mass_kg)
    stiffness_N_per_m = require_positive("stiffness_N_per_m", stiffness_N_per_m)
    return force_limit_N / math.sqrt(reduced_mass_kg * stiffness_N_per_m)


def iso13855_human_speed_m_per_s(separation_m: float) -> float:
    """v_h of ISO 13855: 2.0 m/s within 0.5 m, 1.6 m/s beyond (NaN: 2.0, the worst)."""
    if separation_m > HUMAN_REACHING_DISTANCE_M:
        return HUMAN_WALKING_SPEED_M_PER_S
    return HUMAN_REACHING_SPEED_M_PER_S


def protective_separation_distance_m(
    robot_speed_m_per_s: float,
    human_speed_m_per_s: float,
    reaction_time_s: float,
    deceleration_m_per_s2: float,
    intrusion_distance_m: float = 0.0,
    sensor_uncertainty_m: float = 0.0,
    robot_uncertainty_m: float = 0.0,
) -> float:
    """S_p of ISO/TS 15066 eq. (1) for constant speeds and a constant deceleration.

    S_p = v_h (T_r + v_r / a) + v_r T_r + v_r^2 / (2 a) + C + Z_d + Z_r.

    Args:
        robot_speed_m_per_s: v_r, the robot's speed towards the human (m/s);
            a negative one (moving away) counts as 0.
        human_speed_m_per_s: v_h, the human's speed towards the robot (m/s);
            a negative one counts as 0.
        reaction_time_s: T_r, from detection to the start of braking (s), >= 0.
        deceleration_m_per_s2: a, the robot's guaranteed braking deceleration
            (m/s^2), > 0.
        intrusion_distance_m: C (m), >= 0.
        sensor_uncertainty_m: Z_d (m), >= 0.
        robot_uncertainty_m: Z_r (m), >= 0.

    Returns:
        S_p in m.
    """
    v_r = max(robot_speed_m_per_s, 0.0)
    v_h = max(human_speed_m_per_s, 0.0)
    stopping_time_s = v_r / deceleration_m_per_s2
    return (
        v_h * (reaction_time_s + stopping_time_s)
        + v_r * reaction_time_s
        + v_r * v_r / (2.0 * deceleration_m_per_s2)
        + intrusion_distance_m
        + sensor_uncertainty_m
        + robot_uncertainty_m
    )
