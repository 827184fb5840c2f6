"""``msea-drake arm`` and ``view arm`` on the command line: outputs and refused inputs."""

import json

import pytest

from msea_drake.cli import EXIT_BAD_INPUT, main

PAPER_FIELDS = (
    "peak_interaction_force_N",
    "contact_impulse_Ns",
    "tracking_rmse_m",
    "tracking_rmse_free_m",
    "max_energy_in_contact_J",
    "max_energy_stage3_J",
    "stage_time_s",
    "stage_switches",
    "min_tank_energy_J",
    "peak_control_force_N",
    "contact_intervals_s",
    "stage_intervals",
    "all_finite",
    "input_faults",
    "wall_time_s",
    "sim_time_s",
)


@pytest.mark.slow
def test_arm_job_writes_summary_and_figures(tmp_path, capsys):
    out = tmp_path / "arm"
    code = main(
        ["arm", "--out", str(out), "--duration", "0.3", "--controllers", "IC,MSEA", "--no-replay"]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "peak contact force (N)" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["contact_model"] == "hydroelastic_with_fallback"
    assert set(summary["controllers"]) == {"IC", "MSEA"}
    for metrics in summary["controllers"].values():
        for field in (*PAPER_FIELDS, "closing_speed_at_contact_m_per_s", "contacts"):
            assert field in metrics, field
        assert metrics["controller_ticks_per_step"] == 1.0
        assert metrics["sim_time_s"] == pytest.approx(0.3, abs=1e-9)
    assert summary["scenario"]["scene"]["human_path"]["period_s"] == 6.0
    for stem in ("tcp_tracking_error", "contact_force", "energy_along_u", "safety_metric"):
        assert (out / f"{stem}.png").stat().st_size > 1000
    assert not (out / "replay.html").exists()


@pytest.mark.parametrize(
    "argv, where",
    [
        (["arm", "--contact", "rubber"], "--contact"),
        (["arm", "--duration", "-1"], "--duration"),
        (["arm", "--scenario", "no_such_file.yaml"], "no_such_file.yaml"),
        (["view", "arm", "--scenario", "no_such_file.yaml"], "no_such_file.yaml"),
    ],
)
def test_refused_inputs_are_one_error_line(argv, where, capsys):
    assert main(argv) == EXIT_BAD_INPUT
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and where in lines[0], lines
