"""``msea-drake arm`` and ``describe arm``: the arm scene's command-line hooks.

The scene's row (``msea_drake.scenes.registry.ARM``) declares the job
subcommand's options; the command line loads the scenario and calls
``run_arm_command``, and ``describe`` adds ``describe_lines``.
"""

#: The exit code of an arm run that finished but is unhealthy (summary.json's
#: ``health``, msea_drake.scenes.arm.health): its results are written, and a
#: script must not take them as a success.
EXIT_UNHEALTHY = 3


def run_arm_command(args, scenario) -> int:
    """Runs the arm job (``run_arm``) with the parsed options; returns the exit code.

    Args:
        args: the parsed options (``out``, ``contact``, ``controllers``,
            ``no_replay``, ``no_figures``); ``--contact hydroelastic`` means
            hydroelastic with point fallback.
        scenario: the loaded ArmScenario (``--scenario``, ``--seed``,
            ``--duration`` applied).

    Returns:
        0, or ``EXIT_UNHEALTHY`` when a controller's run is unhealthy (its
        reasons printed, one line each).
    """
    from msea_drake.scenes.arm.job import run_arm

    contact = args.contact
    if contact == "hydroelastic":
        contact = "hydroelastic_with_fallback"
    result = run_arm(
        scenario,
        args.out,
        controllers=args.controllers,
        contact_model=contact,
        replay=not args.no_replay,
        figures=not args.no_figures,
    )
    unhealthy = {
        name: verdict["reasons"]
        for name, verdict in result.summary["health"].items()
        if verdict != "healthy"
    }
    for name, reasons in unhealthy.items():
        for reason in reasons:
            print(f"unhealthy: {name}: {reason}")
    return EXIT_UNHEALTHY if unhealthy else 0


def describe_lines(scenario) -> list:
    """What the arm's model says, for ``describe``: its joints, the locked ones, torque
    limits and the task gains (each the scenario's or the model's, docs/robots.md)."""
    from msea_drake.robots.model import joint_plan
    from msea_drake.scenes.arm.world import make_arm_control_plant

    config = scenario.robot
    info = make_arm_control_plant(config).info
    plan = joint_plan(config)
    locked = ", ".join(
        f"{name} = {value!r}" + (" (by default)" if name in plan.defaulted else "")
        for name, value in plan.locked_joints_rad
    )
    return [
        f"joints = {', '.join(info.joint_names)}",
        f"locked joints = {locked or 'none'} (robot.locked_joints_rad; docs/robot_checks.md)",
        f"torque limits = {[float(v) for v in info.torque_limits_N_m]} N m",
        *scenario.task_gains().lines(),
    ]
