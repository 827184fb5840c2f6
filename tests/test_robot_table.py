"""The robot tables' rows (msea_drake.robot_tables), from hand-made claims."""

import json

from msea_drake import robot_tables
from msea_drake.marked_blocks import marked_block
from msea_drake.robot_tables import (
    ARMS_BLOCK_NAME,
    CLAIM_BOUNDS,
    CLAIM_SEEDS,
    arm_claims_failing,
    arm_row,
    seed_rows,
)


def test_seed_rows_give_the_median_and_the_worst_seed():
    claims = {
        seed: dict.fromkeys(CLAIM_BOUNDS, 0.1 * (seed + 1)) for seed in range(4)
    }  # 0.1, 0.2, 0.3, 0.4
    claims[2]["msea_peak_force_over_ic"] = 0.9  # above its 0.5 bound
    claims[3]["msea_free_rmse_over_ic"] = None  # not evaluated on one seed
    rows = {row.split(" | ")[1]: row for row in seed_rows("robot", claims)}
    assert set(rows) == set(CLAIM_BOUNDS)
    peak = rows["msea_peak_force_over_ic"]
    # median of 0.1, 0.2, 0.9, 0.4 = 0.3; worst 0.9 on seed 2, and it fails.
    assert "| 0.300 | 0.900 (2) | **no** |" in peak
    rmse = rows["msea_free_rmse_over_ic"]
    # seeds 0-2 only: median 0.2, worst 0.3 (seed 2), within 1.0.
    assert "| 0.200 | 0.300 (2) | yes |" in rmse


def test_seed_rows_say_when_a_claim_is_never_evaluated():
    claims = {0: dict.fromkeys(CLAIM_BOUNDS)}
    rows = seed_rows("robot", claims)
    assert len(rows) == len(CLAIM_BOUNDS)
    assert all(row.endswith("| - | - | not evaluated |") for row in rows)


def _summary(value: float, healthy: bool = True) -> dict:
    """A hand-made IC and MSEA ``summary.json``: every claim ``value``."""
    verdict = "healthy" if healthy else {"verdict": "unhealthy", "reasons": ["not tracked"]}
    return {
        "claims": dict.fromkeys(CLAIM_BOUNDS, value),
        "health": {"IC": "healthy", "MSEA": verdict},
    }


def test_arm_rows_judge_each_claim_on_its_worst_seed():
    summaries = {seed: _summary(0.1 * (seed + 1)) for seed in range(4)}  # 0.1 ... 0.4
    summaries[3]["claims"]["msea_closing_speed_over_ic"] = 0.7  # above its 0.5 bound
    summaries[2]["health"]["MSEA"] = {"verdict": "unhealthy", "reasons": ["not tracked"]}
    row = arm_row("robot", summaries, 6, 12.34)
    cells = row.strip("| ").split(" | ")
    assert cells[:4] == ["`robot`", "6", "12.3", "4/4 / 3/4"]
    peak, closing, energy, rmse = cells[4:8]
    # median of 0.1, 0.2, 0.3, 0.4 = 0.25; worst 0.4 on seed 3, within 0.5.
    assert peak == "0.250 / 0.400 (3)"
    # median of 0.1, 0.2, 0.3, 0.7 = 0.25; worst 0.7 on seed 3 breaks the bound.
    assert closing == "0.250 / **0.700** (3)"
    assert energy == rmse == "0.250 / 0.400 (3)"
    assert cells[8] == "fail: closing speed"
    assert cells[9] == "hold"
    assert arm_claims_failing(summaries) == (["closing speed"], [])


def test_arm_rows_name_the_catch_up_claims_and_the_unevaluated_ones():
    summaries = {seed: _summary(0.2) for seed in range(2)}
    for summary in summaries.values():
        summary["claims"]["msea_free_rmse_over_ic"] = None
    summaries[1]["claims"]["msea_stage1_near_closing_speed_over_ic"] = 1.5
    cells = arm_row("robot", summaries, 5, 1.6).strip("| ").split(" | ")
    assert cells[7] == "-"
    assert cells[8] == "not evaluated: free RMSE"
    assert cells[9] == "fail: catch-up closing speed **1.500** (1)"
    assert arm_claims_failing(summaries) == ([], ["free RMSE"])


def test_the_arms_block_is_written_from_summaries_and_then_current(tmp_path, monkeypatch):
    """``--arms --summaries DIR`` rewrites only its block and reruns nothing."""
    monkeypatch.setattr(robot_tables, "robot_scenarios", lambda: ("arm.yaml",))

    def no_runs(*_, **__):
        raise AssertionError("--summaries must not run the arm")

    monkeypatch.setattr(robot_tables, "run_summary", no_runs)
    folder = tmp_path / "runs"
    for seed in CLAIM_SEEDS:
        (folder / f"arm_seed{seed}").mkdir(parents=True)
        summary = _summary(0.3)
        (folder / f"arm_seed{seed}" / "summary.json").write_text(json.dumps(summary))
    docs = tmp_path / "arms.md"
    docs.write_text(
        f"# before\n<!-- {ARMS_BLOCK_NAME}:start -->\nold\n<!-- {ARMS_BLOCK_NAME}:end -->\nafter\n"
    )
    args = ["--arms", "--summaries", str(folder), "--docs", str(docs)]
    assert robot_tables.main([*args, "--check"]) == 1  # "old" is stale
    assert robot_tables.main(args) == 0
    text = docs.read_text()
    assert text.startswith("# before\n") and text.endswith("after\n")
    block = marked_block(text, ARMS_BLOCK_NAME)
    # Our Panda: 7 joints, 17.4 kg (docs/robots.md), healthy on all eight seeds.
    assert "| `arm` | 7 | 17.4 | 8/8 / 8/8 | 0.300 / 0.300 (0) |" in block
    assert block.endswith("on 1 of the 1 arms.")
    assert robot_tables.main([*args, "--check"]) == 0
