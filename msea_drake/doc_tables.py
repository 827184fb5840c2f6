"""Regenerating the docs' tables: rerun the paper scenario, rewrite the marked blocks.

``python -m msea_drake.doc_tables --update-readme --update-docs`` reruns the
paper job (and the MSEA variants the docs compare) and rewrites the
generated blocks of README.md and docs/*.md, the text between
``<!-- NAME:start -->`` and ``<!-- NAME:end -->``; ``--check`` only reports
stale blocks (exit status 1). ``tests/test_docs.py`` fails when a block
differs from the current output.

Layers: this module sits at the top, with ``msea_drake.cli``. It runs the
paper job (:mod:`msea_drake.scenes.slider.job`, which imports the report) and
renders with :mod:`msea_drake.report`, which only turns results into tables
and figures; neither of them imports this module
(``tests/test_import_layers.py`` checks the package has no import circle).
"""

import argparse
import json
import sys
from pathlib import Path

from msea_drake.controllers.registry import MSEA

# Re-exported: the docs tests and older scripts read them from here.
from msea_drake.marked_blocks import marked_block as marked_block
from msea_drake.marked_blocks import replace_marked_block
from msea_drake.metrics import run_metrics
from msea_drake.report import (
    INTERPRETATION_OPTIONS,
    iso_regions_table_markdown,
    options_table_markdown,
    paper_parameters_table_markdown,
    parameters_table_markdown,
    results_table_markdown,
    stiffness_table_markdown,
)
from msea_drake.scenes.slider.diagram import build_slider_diagram, simulate
from msea_drake.scenes.slider.job import run_paper
from msea_drake.scenes.slider.scenario import load_scenario


def run_msea(scenario) -> dict:
    """Runs MSEA on a scenario and returns its metrics (as in ``summary.json``)."""
    log = simulate(build_slider_diagram(scenario, MSEA))
    return run_metrics(log, scenario.robot.control_period_s)


def same_stiffness_changes(scenario) -> dict:
    """Scenario values giving MSEA the free-motion stiffness k_M = k_0 of IC."""
    return {"msea.free_motion_stiffness_N_per_m": scenario.msea.contact_stiffness_N_per_m}


def option_rows(scenario, default_metrics: dict | None = None) -> list:
    """(label, changes, metrics) of MSEA under every reading of INTERPRETATION_OPTIONS.

    Args:
        scenario: the base scenario.
        default_metrics: the MSEA metrics of ``scenario`` if already run.
    """
    rows = []
    for label, changes in INTERPRETATION_OPTIONS:
        if not changes and default_metrics is not None:
            metrics = default_metrics
        else:
            metrics = run_msea(scenario.with_values(changes))
        rows.append((label, changes, metrics))
    return rows


def generated_blocks(summary: dict, scenario, *, same_stiffness_metrics=None, options=None) -> dict:
    """Every generated block, by file (relative to the repository) and block name.

    Args:
        summary: ``summary.json`` of IC, SEA and MSEA on ``scenario``.
        scenario: the scenario the summary was run on.
        same_stiffness_metrics: MSEA metrics with k_M = k_0 (run if None).
        options: :func:`option_rows` (run if None).
    """
    if same_stiffness_metrics is None:
        same_stiffness_metrics = run_msea(scenario.with_values(same_stiffness_changes(scenario)))
    if options is None:
        options = option_rows(scenario, summary["controllers"][MSEA])
    return {
        "README.md": {"paper-table": results_table_markdown(summary)},
        "docs/parameters.md": {
            "paper-parameters-table": paper_parameters_table_markdown(scenario),
            "parameters-table": parameters_table_markdown(scenario),
            "stiffness-table": stiffness_table_markdown(summary, same_stiffness_metrics, scenario),
            "iso-regions-table": iso_regions_table_markdown(),
        },
        "docs/interpretation.md": {"options-table": options_table_markdown(options)},
    }


def _repository_root() -> Path:
    return Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    """``python -m msea_drake.doc_tables``: regenerate or check the generated doc blocks."""
    parser = argparse.ArgumentParser(
        prog="python -m msea_drake.doc_tables",
        description=(
            "Rerun the paper scenario and rewrite the generated tables of README.md "
            "(--update-readme) and docs/*.md (--update-docs), or report stale ones (--check)."
        ),
    )
    parser.add_argument("--update-readme", action="store_true", help="rewrite README.md's table")
    parser.add_argument(
        "--update-docs", action="store_true", help="rewrite the tables of docs/*.md"
    )
    parser.add_argument(
        "--check", action="store_true", help="exit 1 if a block differs (writes nothing)"
    )
    parser.add_argument(
        "--summary",
        type=Path,
        default=None,
        help="an existing summary.json for the README table (default: run the scenario)",
    )
    parser.add_argument(
        "--root", type=Path, default=_repository_root(), help="the repository folder"
    )
    args = parser.parse_args(argv)
    if not (args.update_readme or args.update_docs or args.check):
        parser.error("give --update-readme, --update-docs and/or --check")

    scenario = load_scenario()
    if args.summary is not None:
        summary = json.loads(args.summary.read_text())
    else:
        summary = run_paper(
            scenario,
            Path(args.root) / "out" / "report",
            replay=False,
            figures=False,
            printer=lambda *_: None,
        ).summary
    wanted = set()
    if args.update_readme or args.check:
        wanted.add("README.md")
    if args.update_docs or args.check:
        wanted |= {"docs/parameters.md", "docs/interpretation.md"}
    if wanted == {"README.md"}:
        blocks = {"README.md": {"paper-table": results_table_markdown(summary)}}
    else:
        blocks = generated_blocks(summary, scenario)
    stale = []
    for relative, named in blocks.items():
        if relative not in wanted:
            continue
        path = Path(args.root) / relative
        text = path.read_text()
        new_text = text
        for name, block in named.items():
            new_text = replace_marked_block(new_text, name, block)
        if new_text != text:
            stale.append(relative)
            if not args.check:
                path.write_text(new_text)
                print(f"updated {relative}")
    if args.check:
        for relative in stale:
            print(f"stale: {relative}")
        return 1 if stale else 0
    if not stale:
        print("already up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
