"""The robot tables' rows (msea_drake.robot_tables), from hand-made claims."""

from msea_drake.robot_tables import CLAIM_BOUNDS, seed_rows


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
