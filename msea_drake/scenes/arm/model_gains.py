"""The arm's task-space gains from its own model: :func:`task_gains`.

A scenario that leaves a ``task`` gain unset (YAML ``null``, or absent as in
the shipped ``arm.yaml``) gets the nominal value of
:data:`NOMINAL_TASK_GAINS`, capped for the arm's smallest inertia along its
task: over :data:`GAIN_WAYPOINT_COUNT` postures that put the TCP on its
reference, one period of the slowest axis from t = 0 (q(0) first, each
solved by IK from the one before, as the pre-run checks do;
``msea_drake.core.discrete_gains`` has the rules). The gains do not depend
on the run's duration or seed. A gain the scenario sets
is applied as given, and the report says so. ``msea-drake describe`` prints
the report, and docs/robots.md, "Gains from the model", tabulates it for
every shipped arm.
"""

import dataclasses
import functools
import math

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from msea_drake.core.discrete_gains import CappedGain, EffectiveInertias, cap_gain
from msea_drake.core.discrete_gains import effective_inertias as inertias_from_matrices
from msea_drake.robots.model import RobotModelConfig
from msea_drake.scenes.arm.control_plant import ArmControlPlant, make_arm_control_plant
from msea_drake.scenes.arm.inverse_kinematics import tcp_path_postures

__all__ = [
    "GAIN_WAYPOINT_COUNT",
    "NOMINAL_TASK_GAINS",
    "TASK_GAIN_RULES",
    "TaskGains",
    "effective_inertias_at",
    "task_gains",
]

#: The gains before the model's caps: arm.yaml's values (N/m, N s/m,
#: N m/rad, N m s/rad), sized for the paper's impedance on a 7-joint arm.
NOMINAL_TASK_GAINS = {
    "stiffness_N_per_m": 1000.0,
    "damping_N_s_per_m": 100.0,
    "rotational_stiffness_N_m_per_rad": 60.0,
    "rotational_damping_N_m_s_per_rad": 4.0,
    "posture_stiffness_N_m_per_rad": 5.0,
    "posture_damping_N_m_s_per_rad": 2.0,
}

#: Postures along one period of the reference that the inertias are the
#: smallest over (the pre-run checks' count).
GAIN_WAYPOINT_COUNT = 16

#: Per gain key: which inertia of EffectiveInertias bounds it, and the rule.
TASK_GAIN_RULES = {
    "stiffness_N_per_m": ("translational_kg", "stiffness"),
    "damping_N_s_per_m": ("translational_kg", "damping"),
    "rotational_stiffness_N_m_per_rad": ("rotational_kg_m2", "stiffness"),
    "rotational_damping_N_m_s_per_rad": ("rotational_kg_m2", "damping"),
    "posture_stiffness_N_m_per_rad": ("posture_kg_m2", "stiffness"),
    "posture_damping_N_m_s_per_rad": ("posture_kg_m2", "damping"),
}


@dataclasses.dataclass(frozen=True)
class TaskGains:
    """The task gains one scenario gets, and where each comes from.

    Attributes:
        values: gain key -> the value applied.
        given: the keys the scenario set (applied as given).
        inertias: the arm's smallest effective inertias along the task.
        rules: gain key -> what the model's rule gives, for every key
            (set by the scenario or not).
    """

    values: dict
    given: tuple
    inertias: EffectiveInertias
    rules: dict

    @property
    def derived(self) -> dict:
        """Gain key -> the model's :class:`CappedGain`, for the keys the
        scenario left unset."""
        return {key: rule for key, rule in self.rules.items() if key not in self.given}

    def lines(self) -> list:
        """One line per gain, for ``describe`` (value, source, the rule's value)."""
        lines = []
        for key, value in self.values.items():
            rule: CappedGain = self.rules[key]
            inertia_name, kind = TASK_GAIN_RULES[key]
            if key not in self.derived:
                source = f"set by the scenario; the model's rule gives {rule.value:.4g}"
            elif rule.capped:
                source = f"the model's {kind} cap for {inertia_name} = {rule.inertia:.4g}"
            else:
                source = f"nominal; the model's cap is {rule.cap:.4g}"
            lines.append(f"task.{key} = {value:.4g} ({source})")
        return lines


def effective_inertias_at(
    control: ArmControlPlant, q_rad, control_period_s: float
) -> EffectiveInertias:
    """The smallest task-space inertias a law sampled at T_R sees at ``q_rad``.

    Of M(q) + T_R D, with D the joints' own damping (the model's ``<dynamics
    damping>``): the discrete plant applies it implicitly.
    """
    plant = control.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, control.robot_model, q_rad)
    jacobian = plant.CalcJacobianSpatialVelocity(
        context,
        JacobianWrtVariable.kV,
        control.tcp_frame,
        [0.0, 0.0, 0.0],
        plant.world_frame(),
        plant.world_frame(),
    )
    # Drake's discrete plant applies the joints' own damping D implicitly:
    # (M + T_R D) v' = M v + T_R tau. So a sampled damper acts on M + T_R D.
    damping = np.zeros(plant.num_velocities())
    for index in plant.GetJointIndices(control.robot_model):
        joint = plant.get_joint(index)
        if joint.num_velocities() > 0:
            start = joint.velocity_start()
            damping[start : start + joint.num_velocities()] = joint.default_damping_vector()
    mass_matrix = plant.CalcMassMatrix(context) + control_period_s * np.diag(damping)
    return inertias_from_matrices(mass_matrix, jacobian)


def _task_postures(control: ArmControlPlant, reference) -> list:
    """q (rad) at GAIN_WAYPOINT_COUNT points of one reference period, q(0) first.

    Raises:
        ValueError: when q(0) cannot be reached. A later waypoint the IK
            misses is left out (the pre-run checks report it by name).
    """
    omegas = [w for w in reference.angular_frequency_rad_per_s if w > 0.0]
    times_s = (
        np.linspace(0.0, 2.0 * math.pi / min(omegas), GAIN_WAYPOINT_COUNT, endpoint=False)
        if omegas
        else np.zeros(1)
    )
    postures = [q for _, _, q in tcp_path_postures(control, reference, times_s)]
    if isinstance(postures[0], ValueError):
        raise postures[0]
    return [q for q in postures if not isinstance(q, ValueError)]


@functools.lru_cache(maxsize=32)
def _cached_task_gains(robot, reference, given: tuple, control_period_s: float) -> TaskGains:
    control = make_arm_control_plant(robot)
    every = [
        effective_inertias_at(control, q, control_period_s)
        for q in _task_postures(control, reference)
    ]
    inertias = EffectiveInertias(
        *(
            min(getattr(one, field.name) for one in every)
            for field in dataclasses.fields(EffectiveInertias)
        )
    )
    given = dict(given)
    rules = {}
    for key, nominal in NOMINAL_TASK_GAINS.items():
        inertia_name, kind = TASK_GAIN_RULES[key]
        rules[key] = cap_gain(nominal, getattr(inertias, inertia_name), control_period_s, kind)
    unset = [key for key in NOMINAL_TASK_GAINS if given.get(key) is None]
    return TaskGains(
        values={
            key: rules[key].value if key in unset else float(given[key])
            for key in NOMINAL_TASK_GAINS
        },
        given=tuple(key for key in NOMINAL_TASK_GAINS if key not in unset),
        inertias=inertias,
        rules=rules,
    )


def task_gains(
    robot: RobotModelConfig,
    reference,
    given: dict,
    control_period_s: float,
) -> TaskGains:
    """The task gains of one scenario (module doc); cached per arguments.

    Args:
        robot: the arm's model keys (its control plant is
            :func:`make_arm_control_plant`'s).
        reference: the TCP's ``CartesianReference``.
        given: gain key -> the scenario's value, None where unset.
        control_period_s: T_R (s).

    Returns:
        The values, with the report of where each comes from (the caller
        must not change it: it is shared).

    Raises:
        ValueError: when q(0) cannot be reached (the pre-run checks name
            the reference then).
    """
    return _cached_task_gains(
        robot, reference, tuple(sorted(given.items())), float(control_period_s)
    )
