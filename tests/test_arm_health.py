"""The arm job's health verdict (msea_drake.scenes.arm.health).

A UR10 given the UR5's home and base (0.25 m nearer the sweep than
arm_ur10.yaml's) folds into itself and through the table (the scene filters
the robot's collisions with the table and itself) and misses its task: the run
must be judged unhealthy, with named reasons, and ``msea-drake arm`` must
exit with its own code instead of 0. The shipped arms' runs are judged
healthy in tests/test_robot_claims.py and test_arm_control.py.
"""

import json
import math

import pytest
from test_robots import require_robot_data

from msea_drake.cli import main
from msea_drake.scenes.arm.commands import EXIT_UNHEALTHY
from msea_drake.scenes.arm.health import TRACKING_FLOOR_M, tracking_bound_m
from msea_drake.scenes.arm.scenario import CartesianReference, load_arm_scenario

UR10 = """extends: arm.yaml
name: ur10_with_the_ur5s_home
robot:
  model: package://example-robot-data/robots/ur_description/urdf/ur10_robot.urdf
  tcp_frame: tool0
  home_position_rad: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
  collision: convex_hull
"""


def test_the_tracking_bound_is_the_references_rms_excursion():
    reference = load_arm_scenario("arm").reference
    expected = math.sqrt((0.2**2 + 0.03**2) / 2.0)
    assert tracking_bound_m(reference) == pytest.approx(expected)
    assert tracking_bound_m(CartesianReference(amplitude_m=(0.0, 0.0, 0.0))) == TRACKING_FLOOR_M


def test_a_folded_ur10_is_unhealthy_and_the_command_says_so(tmp_path, capsys):
    require_robot_data()
    scenario = tmp_path / "ur10.yaml"
    scenario.write_text(UR10)
    out = tmp_path / "out"
    code = main(
        [
            "arm",
            "--scenario",
            str(scenario),
            "--controllers",
            "IC",
            "--duration",
            "1.5",
            "--no-replay",
            "--no-figures",
            "--out",
            str(out),
        ]
    )
    assert code == EXIT_UNHEALTHY
    verdict = json.loads((out / "summary.json").read_text())["health"]["IC"]
    assert verdict["verdict"] == "unhealthy"
    reasons = "\n".join(verdict["reasons"])
    assert "the task was not tracked" in reasons
    # With the gains from its model (docs/robots.md) the wrist no longer
    # spins, but the arm still folds: into itself within 1.5 s, and onto the
    # table later (0.84 s under MSEA over 6 s, measured).
    assert "the arm touched itself" in reasons or "the arm touched the table" in reasons
    printed = [
        line for line in capsys.readouterr().out.splitlines() if line.startswith("unhealthy")
    ]
    assert printed == [f"unhealthy: IC: {reason}" for reason in verdict["reasons"]]
