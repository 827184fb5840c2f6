"""The tables of shipped robots in docs/robots.md and docs/arms_judged.md, from their runs.

``python -m msea_drake.robot_tables`` runs IC, SEA and MSEA on every packaged
arm scenario that brings a robot (:func:`robot_scenarios`; the third-party
arms need the ``robots`` extra) and rewrites the marked block of
docs/robots.md: one row per robot with its joint count, mass, m_u at the
fastest contact, the peak forces and closing speeds of the three
controllers, the free-motion TCP RMSE and the claims. ``--check`` only
reports whether the block is current; ``--summaries DIR`` reads
``DIR/<scenario>/summary.json`` files (written by ``msea-drake arm --out
DIR/<scenario>``) instead of running. About a minute per robot. ``--seeds``
writes the second block instead: every transient claim over the sensor seeds
:data:`CLAIM_SEEDS`, its median and its worst (eight runs per robot).

``--gains`` writes docs/robots.md's "Gains from the model" block: per
shipped robot its smallest effective inertias at q(0) and the six task gains
it runs with, each marked as nominal, capped by the model, or set by its
file (``msea_drake.scenes.arm.model_gains``). No simulation: seconds.

``--arms`` writes the block of docs/arms_judged.md (its default ``--docs``):
one row per robot, judged with IC and MSEA (:data:`ARM_CONTROLLERS`) over
the seeds :data:`CLAIM_SEEDS`: its health on every seed, and each of the
arm claims :data:`ARM_CLAIMS` (and the catch-up claims
:data:`CATCH_UP_CLAIMS`) as the median and the worst seed, the worst being
what the claim is judged on. ``--summaries DIR`` then reads
``DIR/<scenario>_seed<S>/summary.json`` (``msea-drake arm --controllers
IC,MSEA --seed S --out DIR/<scenario>_seed<S>``). About 10-40 s per run,
eight runs per robot.
"""

import argparse
import json
import sys
from pathlib import Path

from msea_drake.controllers.registry import IC, MSEA, SEA
from msea_drake.robots.model import RobotModelConfig
from msea_drake.scenes.arm.cases import CASE_CLAIM_BOUNDS, claims_hold

BLOCK_NAME = "robot-table"

#: (claim, bound) as the issue states them; tests/test_robot_claims.py asserts
#: the same bounds.
CLAIM_BOUNDS = CASE_CLAIM_BOUNDS["transient"]


def robot_mass_kg(scenario) -> float:
    """The arm's total mass (kg), from its model."""
    from msea_drake.scenes.arm.world import make_arm_control_plant

    control = make_arm_control_plant(scenario.robot)
    plant = control.plant
    return float(
        sum(
            plant.get_body(index).default_mass()
            for index in plant.GetBodyIndices(control.robot_model)
        )
    )


def _cell(value, fmt: str) -> str:
    return "-" if value is None else fmt.format(value)


def robot_row(name: str, summary: dict, joints: int, mass_kg: float) -> str:
    """One markdown row of the table."""
    controllers = summary["controllers"]
    ic, sea, msea = (controllers.get(key, {}) for key in (IC, SEA, MSEA))
    claims = summary.get("claims") or {}
    held = claims_hold("transient", claims)
    failed = [key for key, value in held.items() if value is False]
    return (
        "| "
        + " | ".join(
            [
                f"`{name}`",
                str(joints),
                f"{mass_kg:.1f}",
                _cell(msea.get("effective_mass_at_contact_kg"), "{:.2f}"),
                " / ".join(
                    _cell(c.get("peak_interaction_force_N"), "{:.1f}") for c in (ic, sea, msea)
                ),
                " / ".join(
                    _cell(c.get("closing_speed_at_contact_m_per_s"), "{:.2f}")
                    for c in (ic, sea, msea)
                ),
                " / ".join(_cell(c.get("tracking_rmse_free_m"), "{:.3f}") for c in (ic, sea, msea)),
                _cell(claims.get("msea_stage3_energy_over_safe"), "{:.2f}"),
                "all" if not failed else "fails: " + ", ".join(failed),
            ]
        )
        + " |"
    )


TABLE_HEADER = (
    "| scenario | joints | mass [kg] | m_u at contact [kg] | peak force IC / SEA / MSEA [N] "
    "| closing speed IC / SEA / MSEA [m/s] | free TCP RMSE IC / SEA / MSEA [m] "
    "| MSEA E_III / E_SAFE | claims |\n|---|---|---|---|---|---|---|---|---|"
)


def table(rows: list[str]) -> str:
    """The markdown table."""
    return "\n".join([TABLE_HEADER, *rows])


SEEDS_BLOCK_NAME = "robot-claims-over-seeds"

#: Sensor-noise seeds the claims are judged over (docs/robots.md).
CLAIM_SEEDS = tuple(range(8))


def seed_rows(name: str, claims_by_seed: dict) -> list[str]:
    """Markdown rows (one per claim) of a scenario's claims over seeds.

    Args:
        name: the scenario's name.
        claims_by_seed: seed -> its ``summary.json`` ``claims``.

    Returns:
        ``| scenario | claim | bound | median | worst (seed) | holds on all |``
        rows, the worst being the largest figure (every bound is an upper
        one).
    """
    import statistics

    rows = []
    for claim, bound in CLAIM_BOUNDS.items():
        figures = {
            seed: claims[claim]
            for seed, claims in claims_by_seed.items()
            if claims.get(claim) is not None
        }
        if not figures:
            rows.append(f"| `{name}` | {claim} | {bound:g} | - | - | not evaluated |")
            continue
        worst_seed = max(figures, key=figures.get)
        held = claims_hold("transient", {claim: figures[worst_seed]})[claim]
        rows.append(
            f"| `{name}` | {claim} | {bound:g} | {statistics.median(figures.values()):.3f} |"
            f" {figures[worst_seed]:.3f} ({worst_seed}) | {'yes' if held else '**no**'} |"
        )
    return rows


SEEDS_TABLE_HEADER = (
    "| scenario | claim | bound | median | worst (seed) | holds on all |\n|---|---|---|---|---|---|"
)


def run_summary(scenario, controllers: tuple[str, ...] | None = None) -> dict:
    """The ``summary.json`` of ``msea-drake arm`` on ``scenario``, written nowhere.

    Args:
        scenario: the arm scenario.
        controllers: the controllers to run (default the job's: IC, SEA,
            MSEA).
    """
    import tempfile

    from msea_drake.scenes.arm.job import run_arm

    chosen = {} if controllers is None else {"controllers": tuple(controllers)}
    with tempfile.TemporaryDirectory() as out:
        return run_arm(
            scenario, Path(out), replay=False, figures=False, printer=lambda *_: None, **chosen
        ).summary


def _seed_claims(name: str, seeds, folder: Path | None) -> dict:
    """seed -> claims of ``name`` run with that sensor seed (or read from ``folder``)."""
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    claims = {}
    for seed in seeds:
        if folder is not None:
            path = folder / f"{Path(name).stem}_seed{seed}" / "summary.json"
            claims[seed] = json.loads(path.read_text())["claims"]
        else:
            scenario = load_arm_scenario(name).with_values({"seed": seed})
            claims[seed] = run_summary(scenario)["claims"]
    return claims


def _summaries(names, folder: Path | None):
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    for name in names:
        scenario = load_arm_scenario(name)
        if folder is not None:
            summary = json.loads((folder / Path(name).stem / "summary.json").read_text())
        else:
            summary = run_summary(scenario)
        yield name, scenario, summary


ARMS_BLOCK_NAME = "arms-judged"

#: The arm claims every shipped robot is judged on (docs/arms_judged.md, issue
#: 27 section 4), with the bounds of :data:`CLAIM_BOUNDS`: MSEA/IC peak force,
#: MSEA/IC closing speed at contact, MSEA's Stage III energy over E_SAFE, and
#: MSEA/IC free-motion TCP RMSE on the ticks free in both runs.
ARM_CLAIMS = (
    "msea_peak_force_over_ic",
    "msea_closing_speed_over_ic",
    "msea_stage3_energy_over_safe",
    "msea_free_rmse_over_ic",
)
#: The two claims of the catch-up after Stage II (docs/robots.md), reported
#: beside the arm claims with the same bounds.
CATCH_UP_CLAIMS = (
    "msea_stage1_near_energy_over_ic",
    "msea_stage1_near_closing_speed_over_ic",
)
#: The controllers the arms are judged with: none of the claims above reads SEA.
ARM_CONTROLLERS = (IC, MSEA)

#: Short names of the claims in the table's cells.
CLAIM_LABELS = {
    "msea_peak_force_over_ic": "peak force",
    "msea_closing_speed_over_ic": "closing speed",
    "msea_stage3_energy_over_safe": "E_III",
    "msea_free_rmse_over_ic": "free RMSE",
    "msea_stage1_near_energy_over_ic": "catch-up energy",
    "msea_stage1_near_closing_speed_over_ic": "catch-up closing speed",
}


def claim_over_seeds(claim: str, summaries_by_seed: dict):
    """A claim's figures over seeds: (median, worst, worst seed, holds) or None.

    Args:
        claim: a key of :data:`CLAIM_BOUNDS`.
        summaries_by_seed: seed -> that run's ``summary.json``.

    Returns:
        None when no seed evaluated it; else the median, the largest figure
        (every bound is an upper one), the seed that gave it (the lowest of
        equal ones) and whether that worst figure holds the bound.
    """
    import statistics

    figures = {
        seed: summary["claims"][claim]
        for seed, summary in sorted(summaries_by_seed.items())
        if summary["claims"].get(claim) is not None
    }
    if not figures:
        return None
    worst_seed = max(figures, key=figures.get)
    worst = figures[worst_seed]
    held = claims_hold("transient", {claim: worst})[claim]
    return statistics.median(figures.values()), worst, worst_seed, held


def _claim_cell(judged) -> str:
    """``median / worst (seed)``, the worst in bold when it breaks the bound."""
    if judged is None:
        return "-"
    median, worst, seed, held = judged
    shown = f"{worst:.3f}" if held else f"**{worst:.3f}**"
    return f"{median:.3f} / {shown} ({seed})"


def healthy_seeds(controller: str, summaries_by_seed: dict) -> int:
    """On how many of the seeds the controller's run was judged healthy."""
    return sum(
        1
        for summary in summaries_by_seed.values()
        if summary.get("health", {}).get(controller) == "healthy"
    )


def arm_claims_failing(summaries_by_seed: dict) -> tuple[list[str], list[str]]:
    """The arm claims (:data:`ARM_CLAIMS`) that fail on their worst seed, and those never evaluated.

    Returns:
        (the failing claims' labels, the unevaluated claims' labels), in the
        order of :data:`ARM_CLAIMS`; both empty when every arm claim holds.
    """
    failed, missing = [], []
    for claim in ARM_CLAIMS:
        judged = claim_over_seeds(claim, summaries_by_seed)
        if judged is None:
            missing.append(CLAIM_LABELS[claim])
        elif not judged[3]:
            failed.append(CLAIM_LABELS[claim])
    return failed, missing


def arm_row(name: str, summaries_by_seed: dict, joints: int, mass_kg: float) -> str:
    """One markdown row of the arms table (docs/arms_judged.md).

    Args:
        name: the scenario's name.
        summaries_by_seed: seed -> the ``summary.json`` of IC and MSEA on it.
        joints: the joints of q.
        mass_kg: the arm's mass (kg), locked links included.

    Returns:
        ``| scenario | joints | mass | healthy IC / MSEA | one cell per arm
        claim | the arm claims | the catch-up claims |``.
    """
    count = len(summaries_by_seed)
    failed, missing = arm_claims_failing(summaries_by_seed)
    verdict = "; ".join(
        part
        for part in (
            "fail: " + ", ".join(failed) if failed else "",
            "not evaluated: " + ", ".join(missing) if missing else "",
        )
        if part
    )
    catch_up = []
    for claim in CATCH_UP_CLAIMS:
        judged = claim_over_seeds(claim, summaries_by_seed)
        if judged is None:
            catch_up.append(f"{CLAIM_LABELS[claim]} not evaluated")
        elif not judged[3]:
            catch_up.append(f"{CLAIM_LABELS[claim]} **{judged[1]:.3f}** ({judged[2]})")
    cells = [
        f"`{name}`",
        str(joints),
        f"{mass_kg:.1f}",
        f"{healthy_seeds(IC, summaries_by_seed)}/{count} / "
        f"{healthy_seeds(MSEA, summaries_by_seed)}/{count}",
        *(_claim_cell(claim_over_seeds(claim, summaries_by_seed)) for claim in ARM_CLAIMS),
        verdict or "hold",
        "fail: " + ", ".join(catch_up) if catch_up else "hold",
    ]
    return "| " + " | ".join(cells) + " |"


ARMS_TABLE_HEADER = (
    "| scenario | joints | mass [kg] | healthy seeds IC / MSEA "
    + "".join(
        f"| {CLAIM_LABELS[claim]} <= {CLAIM_BOUNDS[claim]:g}: median / worst (seed) "
        for claim in ARM_CLAIMS
    )
    + "| the arm claims | the catch-up claims |\n"
    + "|---" * (6 + len(ARM_CLAIMS))
    + "|"
)


def arms_table(rows: list[str], holding: int) -> str:
    """The arms block: the table and how many arms hold every arm claim."""
    return "\n".join(
        [
            ARMS_TABLE_HEADER,
            *rows,
            "",
            f"The arm claims hold on the worst of seeds {CLAIM_SEEDS[0]}-{CLAIM_SEEDS[-1]} on "
            f"{holding} of the {len(rows)} arms.",
        ]
    )


def _arm_summaries(name: str, seeds, folder: Path | None) -> dict:
    """seed -> the IC and MSEA ``summary.json`` of ``name`` (run, or read from ``folder``)."""
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    summaries = {}
    for seed in seeds:
        if folder is not None:
            path = folder / f"{Path(name).stem}_seed{seed}" / "summary.json"
            summaries[seed] = json.loads(path.read_text())
        else:
            scenario = load_arm_scenario(name).with_values({"seed": seed})
            summaries[seed] = run_summary(scenario, ARM_CONTROLLERS)
    return summaries


def _arms_block(folder: Path | None) -> str:
    """The arms block over every shipped robot (:func:`robot_scenarios`)."""
    from msea_drake.scenes.arm.scenario import load_arm_scenario
    from msea_drake.scenes.arm.world import make_arm_control_plant

    rows = []
    holding = 0
    for name in robot_scenarios():
        scenario = load_arm_scenario(name)
        summaries = _arm_summaries(name, CLAIM_SEEDS, folder)
        joints = make_arm_control_plant(scenario.robot).info.num_joints
        rows.append(arm_row(Path(name).stem, summaries, joints, robot_mass_kg(scenario)))
        holding += arm_claims_failing(summaries) == ([], [])
    return arms_table(rows, holding)


GAINS_BLOCK_NAME = "gains-table"

#: The task gains' columns: (key, header).
GAIN_COLUMNS = (
    ("stiffness_N_per_m", "k_p (N/m)"),
    ("damping_N_s_per_m", "b_p (N s/m)"),
    ("rotational_stiffness_N_m_per_rad", "K_r (N m/rad)"),
    ("rotational_damping_N_m_s_per_rad", "B_r (N m s/rad)"),
    ("posture_stiffness_N_m_per_rad", "k_q (N m/rad)"),
    ("posture_damping_N_m_s_per_rad", "b_q (N m s/rad)"),
)


def _gain_cell(key: str, gains) -> str:
    """A gain's value, marked: plain nominal, ``**capped**`` by the model, ``file``-set."""
    value = f"{gains.values[key]:.4g}"
    if key in gains.given:
        return f"{value} (file; rule {gains.rules[key].value:.3g})"
    return f"**{value}** (cap)" if gains.derived[key].capped else value


def gains_row(name: str, gains) -> str:
    """One robot's row of the gains table (value per gain, the inertias)."""
    inertias = gains.inertias
    posture = inertias.posture_kg_m2
    cells = [
        name,
        f"{inertias.translational_kg:.3g}",
        f"{inertias.rotational_kg_m2 * 1e3:.3g}",
        "none" if posture == float("inf") else f"{posture * 1e3:.3g}",
        *(_gain_cell(key, gains) for key, _ in GAIN_COLUMNS),
    ]
    return "| " + " | ".join(cells) + " |"


def gains_table(rows: list[str]) -> str:
    """The gains block: header, rows and the legend."""
    header = (
        "| robot | m_min (kg) | I_min (g m^2) | null-space I_min (g m^2) | "
        + " | ".join(title for _, title in GAIN_COLUMNS)
        + " |"
    )
    rule = "|" + "---|" * (4 + len(GAIN_COLUMNS))
    legend = (
        "Plain: the nominal value (no cap active). **Bold** (cap): the model's cap "
        "sets it. (file; rule X): the scenario file sets it, the rule would give X. "
        "Inertias: the smallest over the 16 postures, of M + T_R D; null-space none: "
        "six joints or fewer."
    )
    return "\n".join([header, rule, *rows, "", legend])


def _gains_block() -> str:
    from msea_drake.scenes.arm.scenario import load_arm_scenario

    rows = [
        gains_row(Path(name).stem, load_arm_scenario(name).task_gains())
        for name in robot_scenarios()
    ]
    return gains_table(rows)


def robot_scenarios() -> tuple[str, ...]:
    """The shipped arm scenarios that each bring a robot.

    ``arm.yaml`` (the default Panda) and every other one whose own file sets
    ``robot.model`` (a scenario that only changes the person or the task is
    not a robot). Reads the files' text only, so it works without the
    optional models installed.
    """
    from msea_drake.config import load_data, packaged_folder
    from msea_drake.scenes.arm.scenario import packaged_arm_scenarios

    names = []
    for name in packaged_arm_scenarios():
        data = load_data((packaged_folder() / name).read_text(), packaged_folder())
        model = (data.get("robot") or {}).get("model")
        if name == "arm.yaml" or model != RobotModelConfig().model:
            names.append(name)
    return tuple(names)


def main(argv: list[str] | None = None) -> int:
    """Regenerates (or checks) a robot table of docs/robots.md or docs/arms_judged.md."""
    from msea_drake.scenes.arm.world import make_arm_control_plant

    parser = argparse.ArgumentParser(prog="python -m msea_drake.robot_tables")
    parser.add_argument("--check", action="store_true", help="only report a stale table")
    parser.add_argument("--summaries", type=Path, default=None, help="read DIR/<name>/summary.json")
    parser.add_argument(
        "--docs",
        type=Path,
        default=None,
        help="the file to rewrite (default docs/robots.md; with --arms docs/arms_judged.md)",
    )
    which = parser.add_mutually_exclusive_group()
    which.add_argument(
        "--seeds",
        action="store_true",
        help=f"the claims over seeds {CLAIM_SEEDS[0]}-{CLAIM_SEEDS[-1]} instead (median and"
        " worst; --summaries then reads DIR/<name>_seed<S>/summary.json); 8 runs per robot",
    )
    which.add_argument(
        "--arms",
        action="store_true",
        help=f"the arms judged with IC and MSEA over seeds {CLAIM_SEEDS[0]}-{CLAIM_SEEDS[-1]}"
        " (health, each arm claim's median and worst seed) into docs/arms_judged.md;"
        " --summaries then reads DIR/<name>_seed<S>/summary.json; 8 runs per robot",
    )
    which.add_argument(
        "--gains",
        action="store_true",
        help="the task gains each robot runs with (nominal, capped by its model, or set"
        " by its file) into docs/robots.md; no simulation",
    )
    args = parser.parse_args(argv)
    if args.docs is None:
        args.docs = Path("docs/arms_judged.md" if args.arms else "docs/robots.md")
    if args.gains:
        return _write_block(args, GAINS_BLOCK_NAME, _gains_block())
    if args.arms:
        return _write_block(args, ARMS_BLOCK_NAME, _arms_block(args.summaries))
    if args.seeds:
        rows = []
        for name in robot_scenarios():
            rows += seed_rows(Path(name).stem, _seed_claims(name, CLAIM_SEEDS, args.summaries))
        return _write_block(args, SEEDS_BLOCK_NAME, "\n".join([SEEDS_TABLE_HEADER, *rows]))
    rows = []
    for name, scenario, summary in _summaries(robot_scenarios(), args.summaries):
        joints = make_arm_control_plant(scenario.robot).info.num_joints
        rows.append(robot_row(Path(name).stem, summary, joints, robot_mass_kg(scenario)))
    return _write_block(args, BLOCK_NAME, table(rows))


def _write_block(args, block_name: str, block: str) -> int:
    from msea_drake.marked_blocks import marked_block, replace_marked_block

    text = args.docs.read_text()
    if args.check:
        stale = marked_block(text, block_name).strip() != block.strip()
        print(f"{args.docs}: {'stale' if stale else 'current'}")
        return 1 if stale else 0
    args.docs.write_text(replace_marked_block(text, block_name, block))
    print(f"wrote {args.docs}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
