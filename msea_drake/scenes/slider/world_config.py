"""The slider scene's configuration: :class:`SliderSceneConfig`, :class:`SliderObstacle` and
the collision geometry's sizes.

What ``msea_drake.scenes.slider.world.add_slider_scene`` builds from: masses,
contact stiffness and model, the obstacles' paths, the PD gains, and the
robot's and obstacles' collision shapes (``ROBOT_SPHERE_RADIUS_M``,
``ROBOT_BOX_EDGE_M``, ``OBSTACLE_CUBE_EDGE_M``, ``MAX_CLEAN_PENETRATION_M``).
Moved from ``msea_drake.scenes.slider.world``, which re-exports them.
"""

import dataclasses

from msea_drake.core.contact import (
    CONTACT_MODELS,
    DISCRETE_CONTACT_APPROXIMATIONS,
    split_contact_stiffness_N_per_m,
)
from msea_drake.core.sinusoid import Sinusoid
from msea_drake.core.validation import (
    require_choice,
    require_finite,
    require_non_negative,
    require_positive,
)

#: Radius of the robot's collision sphere (m), centred at x_R - r (point contact).
ROBOT_SPHERE_RADIUS_M = 0.5
#: Edge of the robot's collision cube (m) with hydroelastic contact: a rigid
#: flat front face of area A = edge^2 at x_R.
ROBOT_BOX_EDGE_M = 0.5
#: Edge of the obstacle's collision cube (m), its left face at x_O.
OBSTACLE_CUBE_EDGE_M = 1.0
#: Penetration (m) up to which the contact stays a clean x-direction contact
#: with depth exactly x_R - x_O: the sphere centre must stay nearer the cube's
#: left face than any other face.
MAX_CLEAN_PENETRATION_M = ROBOT_SPHERE_RADIUS_M + 0.5 * OBSTACLE_CUBE_EDGE_M


@dataclasses.dataclass(frozen=True)
class SliderObstacle:
    """A further obstacle on the slider's x axis.

    Attributes:
        path: x_O(t) of its left face (must start right of the robot).
        mass_kg: its mass (kg), > 0.
    """

    path: Sinusoid = Sinusoid(offset_m=2.5, amplitude_m=-1.0)
    mass_kg: float = 5.0

    def __post_init__(self) -> None:
        if not isinstance(self.path, Sinusoid):
            raise ValueError(f"path = {self.path!r} is not allowed: it must be a Sinusoid")
        require_positive("mass_kg", self.mass_kg)


@dataclasses.dataclass(frozen=True)
class SliderSceneConfig:
    """Parameters of the Section V scene (defaults: the paper's numbers).

    Attributes:
        robot_mass_kg: m_R (kg), eq. (1).
        max_force_N: F_m (N), the robot actuator's effort limit; the discrete
            plant clamps the actuation input to +-F_m.
        contact_stiffness_N_per_m: k_m (N/m), eqs. (2)-(3).
        robot_to_obstacle_stiffness_ratio: k_R / k_O; k_R and k_O are chosen
            so that their series combination (eq. (3)) is exactly k_m.
        contact_dissipation_s_per_m: Hunt-Crossley dissipation d (s/m) used by
            the "lagged" and "similar" approximations, written on both
            geometries so the combined value is d. The force becomes
            k delta (1 + d deltadot): the default 1e-3 s/m changes it by 0.3 %
            at 3 m/s approach speed and not at all at the force peak
            (deltadot = 0). The paper's eq. (2) has none; the solver converged
            in every case tried with 0 too, but Drake advises some.
        contact_model: "point" (default, the paper's), "hydroelastic" or
            "hydroelastic_with_fallback" (Drake's MultibodyPlantConfig names).
        hydroelastic_modulus_Pa: the obstacles' hydroelastic modulus E (Pa);
            None: E = k_m h / A, the flat-contact stiffness k_m (see module
            docstring).
        contact_relaxation_time_s: SAP's dissipation time scale tau (s), used
            only by "sap" (force k (delta + tau deltadot)); half is written on
            each geometry because Drake adds them.
        discrete_contact_approximation: "lagged" (default), "similar" or "sap".
        plant_time_step_s: Discrete plant period (s).
        robot_initial_position_m: x_R(0) (m).
        robot_initial_velocity_m_per_s: xdot_R(0) (m/s), applied by
            ``SliderScene.set_initial_state``.
        obstacle_mass_kg: m_O (kg); barely matters under the stiff PD.
        obstacle_path: x_O(t) (Section V: 2.5 - sin t); its offset is also
            the obstacle joint's reference x_ref (q_O = x_O - x_ref).
        obstacle_position_gain_N_per_m: Obstacle PD proportional gain (N/m).
        obstacle_velocity_gain_N_s_per_m: Obstacle PD derivative gain (N s/m).
        extra_obstacles: further obstacles (``SliderObstacle``), each driven
            along its own path; all approach from the right (+x).
        reference: x_V(t), the robot's reference (Section V: 2 sin t).
    """

    robot_mass_kg: float = 1.0
    max_force_N: float = 100.0
    contact_stiffness_N_per_m: float = 100.0
    robot_to_obstacle_stiffness_ratio: float = 1.0
    contact_dissipation_s_per_m: float = 1e-3
    contact_model: str = "point"
    hydroelastic_modulus_Pa: float | None = None
    contact_relaxation_time_s: float = 1e-4
    discrete_contact_approximation: str = "lagged"
    plant_time_step_s: float = 1e-3
    robot_initial_position_m: float = 0.0
    robot_initial_velocity_m_per_s: float = 0.0
    obstacle_mass_kg: float = 5.0
    obstacle_path: Sinusoid = Sinusoid(offset_m=2.5, amplitude_m=-1.0)
    obstacle_position_gain_N_per_m: float = 1e7
    obstacle_velocity_gain_N_s_per_m: float = 1e4
    extra_obstacles: tuple = ()
    reference: Sinusoid = Sinusoid()

    def __post_init__(self) -> None:
        require_positive("robot_mass_kg", self.robot_mass_kg)
        require_positive("max_force_N", self.max_force_N)
        require_positive("contact_stiffness_N_per_m", self.contact_stiffness_N_per_m)
        require_positive(
            "robot_to_obstacle_stiffness_ratio",
            self.robot_to_obstacle_stiffness_ratio,
        )
        require_non_negative("contact_dissipation_s_per_m", self.contact_dissipation_s_per_m)
        require_non_negative("contact_relaxation_time_s", self.contact_relaxation_time_s)
        require_choice("contact_model", self.contact_model, CONTACT_MODELS)
        if self.hydroelastic_modulus_Pa is not None:
            require_positive("hydroelastic_modulus_Pa", self.hydroelastic_modulus_Pa)
        require_choice(
            "discrete_contact_approximation",
            self.discrete_contact_approximation,
            DISCRETE_CONTACT_APPROXIMATIONS,
        )
        require_positive("plant_time_step_s", self.plant_time_step_s)
        require_finite("robot_initial_position_m", self.robot_initial_position_m)
        require_finite("robot_initial_velocity_m_per_s", self.robot_initial_velocity_m_per_s)
        require_positive("obstacle_mass_kg", self.obstacle_mass_kg)
        require_positive("obstacle_position_gain_N_per_m", self.obstacle_position_gain_N_per_m)
        require_positive("obstacle_velocity_gain_N_s_per_m", self.obstacle_velocity_gain_N_s_per_m)
        if not isinstance(self.obstacle_path, Sinusoid):
            raise ValueError(
                f"obstacle_path = {self.obstacle_path!r} is not allowed: it must be a Sinusoid"
            )
        if not isinstance(self.reference, Sinusoid):
            raise ValueError(
                f"reference = {self.reference!r} is not allowed: it must be a Sinusoid"
            )
        if not isinstance(self.extra_obstacles, tuple) or not all(
            isinstance(extra, SliderObstacle) for extra in self.extra_obstacles
        ):
            raise ValueError(
                f"extra_obstacles = {self.extra_obstacles!r} is not allowed: it must be a "
                "tuple of SliderObstacle"
            )
        for path in self.obstacle_paths:
            initial_gap_m = path.position_m(0.0) - self.robot_initial_position_m
            if initial_gap_m <= -MAX_CLEAN_PENETRATION_M:
                raise ValueError(
                    f"robot_initial_position_m = {self.robot_initial_position_m!r} is "
                    f"out of range: it must be < x_O(0) + {MAX_CLEAN_PENETRATION_M} = "
                    f"{path.position_m(0.0) + MAX_CLEAN_PENETRATION_M!r} (deeper "
                    "initial penetration is not a clean x-direction contact)"
                )

    @property
    def obstacle_paths(self) -> tuple[Sinusoid, ...]:
        """The path of every obstacle, the first one first."""
        return (self.obstacle_path, *(extra.path for extra in self.extra_obstacles))

    @property
    def obstacle_masses_kg(self) -> tuple[float, ...]:
        """The mass of every obstacle (kg), the first one first."""
        return (self.obstacle_mass_kg, *(extra.mass_kg for extra in self.extra_obstacles))

    def contact_stiffnesses_N_per_m(self) -> tuple[float, float]:
        """(k_R, k_O) in N/m whose series combination is k_m (eq. (3))."""
        return split_contact_stiffness_N_per_m(
            self.contact_stiffness_N_per_m, self.robot_to_obstacle_stiffness_ratio
        )
