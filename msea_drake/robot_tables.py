"""The table of shipped robots in docs/robots.md, generated from their runs.

``python -m msea_drake.robot_tables`` runs IC, SEA and MSEA on every packaged
arm scenario (``msea_drake/scenarios/arm*.yaml``; the third-party arms need
the ``robots`` extra) and rewrites the marked block of docs/robots.md: one
row per robot with its joint count, mass, m_u at the fastest contact, the
peak forces and closing speeds of the three controllers, the free-motion
TCP RMSE and the claims. ``--check`` only reports whether the block is
current; ``--summaries DIR`` reads ``DIR/<scenario>/summary.json`` files
(written by ``msea-drake arm --out DIR/<scenario>``) instead of running.
About a minute per robot. ``--seeds`` writes the second block instead: every
transient claim over the sensor seeds :data:`CLAIM_SEEDS`, its median and its
worst (eight runs per robot).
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

    control = make_arm_control_plant(scenario.robot.model_config())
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


def run_summary(scenario) -> dict:
    """The ``summary.json`` of ``msea-drake arm`` on ``scenario``, written nowhere."""
    import tempfile

    from msea_drake.scenes.arm.job import run_arm

    with tempfile.TemporaryDirectory() as out:
        return run_arm(
            scenario, Path(out), replay=False, figures=False, printer=lambda *_: None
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
    """Regenerates (or checks) the robot table of docs/robots.md."""
    from msea_drake.scenes.arm.world import make_arm_control_plant

    parser = argparse.ArgumentParser(prog="python -m msea_drake.robot_tables")
    parser.add_argument("--check", action="store_true", help="only report a stale table")
    parser.add_argument("--summaries", type=Path, default=None, help="read DIR/<name>/summary.json")
    parser.add_argument("--docs", type=Path, default=Path("docs/robots.md"))
    parser.add_argument(
        "--seeds",
        action="store_true",
        help=f"the claims over seeds {CLAIM_SEEDS[0]}-{CLAIM_SEEDS[-1]} instead (median and"
        " worst; --summaries then reads DIR/<name>_seed<S>/summary.json); 8 runs per robot",
    )
    args = parser.parse_args(argv)
    if args.seeds:
        rows = []
        for name in robot_scenarios():
            rows += seed_rows(Path(name).stem, _seed_claims(name, CLAIM_SEEDS, args.summaries))
        return _write_block(args, SEEDS_BLOCK_NAME, "\n".join([SEEDS_TABLE_HEADER, *rows]))
    rows = []
    for name, scenario, summary in _summaries(robot_scenarios(), args.summaries):
        joints = make_arm_control_plant(scenario.robot.model_config()).info.num_joints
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
