"""The arm's figures a user can read (issue 27, section 5).

``msea_drake.scenes.arm.figures``: every figure has a title, a legend entry
for every line (and for MSEA's shaded stages), and each limit (the ISO/TS
15066 force limits of the touched regions, MSEA's E_max and E_SAFE, SEA's
energy limit, MSEA's b_sat) is a line with its label at the line and in the
legend. Built from one short run (1.4 s of the default scenario: the hand is
first touched at 1.256 s) and from summaries made up for the cases a short
run does not reach.
"""

import pytest
from matplotlib.lines import Line2D

from msea_drake.scenes.arm.figures import PANELS, arm_figures, iso_limits, write_figures
from msea_drake.scenes.arm.scenario import load_arm_scenario

CONTROLLERS = ("IC", "SEA", "MSEA")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """(scenario, logs, summary) of a 1.4 s run of IC, SEA and MSEA."""
    from msea_drake.scenes.arm.job import run_arm

    scenario = load_arm_scenario().with_values({"duration_s": 1.4})
    result = run_arm(
        scenario,
        tmp_path_factory.mktemp("arm"),
        controllers=CONTROLLERS,
        replay=False,
        figures=False,
        printer=lambda *args, **kwargs: None,
    )
    return scenario, result.logs, result.summary


def _legend_labels(axis) -> list[str]:
    return [text.get_text() for text in axis.get_legend().get_texts()]


def _texts(axis) -> list[str]:
    return [text.get_text() for text in axis.texts]


def _limit_values(axis, label: str) -> list[float]:
    """The y of each horizontal line labelled ``label``."""
    return [
        float(line.get_ydata()[0])
        for line in axis.get_lines()
        if line.get_label() == label and len(set(line.get_ydata())) == 1
    ]


@pytest.mark.slow
def test_every_figure_has_a_title_and_a_legend_entry_for_every_line(run):
    scenario, logs, summary = run
    figures = arm_figures(logs, summary, scenario)
    assert list(figures) == [stem for stem, _, _ in PANELS] + ["safety_metric"]
    for stem, figure in figures.items():
        (axis,) = figure.axes
        assert axis.get_title().endswith(f"({scenario.name})"), stem
        assert len(axis.get_title()) > len(scenario.name) + 10, stem
        labels = _legend_labels(axis)
        lines = [line for line in axis.get_lines() if isinstance(line, Line2D)]
        assert lines, stem
        for line in lines:
            assert not line.get_label().startswith("_"), (stem, line.get_label())
            assert line.get_label() in labels, (stem, line.get_label())
        if stem != "safety_metric":
            assert set(CONTROLLERS) <= set(labels), (stem, labels)
        # MSEA braked (Stage II) and touched (Stage III) in these 1.4 s.
        assert {"MSEA Stage II", "MSEA Stage III"} <= set(labels), (stem, labels)


@pytest.mark.slow
def test_the_limits_are_labelled_on_their_lines(run):
    scenario, logs, summary = run
    figures = arm_figures(logs, summary, scenario)
    force = figures["contact_force"].axes[0]
    hand = "ISO/TS 15066 hand, transient 280 N"
    assert hand in _texts(force) and hand in _legend_labels(force)
    assert _limit_values(force, hand) == [280.0]
    energy = figures["energy_along_u"].axes[0]
    e_safe = f"MSEA $E_{{SAFE}}$ = {scenario.msea.safe_energy_J:g} J"
    e_max = f"MSEA $E_{{max}}$ = {scenario.msea.max_energy_J:g} J"
    sea = f"SEA energy limit {scenario.sea.energy_limit_J:g} J"
    for label in (e_safe, e_max, sea):
        assert label in _texts(energy) and label in _legend_labels(energy), label
    assert _limit_values(energy, e_safe) == [scenario.msea.safe_energy_J]
    damping = figures["damping_along_u"].axes[0]
    assert any("b_{sat}" in text for text in _texts(damping))
    # Each label sits at its line's height.
    for axis in (force, energy, damping):
        for text in axis.texts:
            assert _limit_values(axis, text.get_text()) == [text.xy[1]]


@pytest.mark.slow
def test_write_figures_writes_one_png_per_figure(run, tmp_path):
    scenario, logs, summary = run
    paths = write_figures(logs, summary, tmp_path, scenario)
    assert [path.name for path in paths] == [f"{stem}.png" for stem, _, _ in PANELS] + [
        "safety_metric.png"
    ]
    assert all(path.stat().st_size > 10_000 for path in paths)


def test_iso_limits_name_the_region_its_phase_and_value():
    scenario = load_arm_scenario()
    clamp = {
        "body_region": "forearm",
        "transient_force_limit_N": 320.0,
        "quasi_static_force_limit_N": 160.0,
        "clamped": True,
        "held_peak_force_N": 90.0,
    }
    touch = {**clamp, "body_region": "hand", "transient_force_limit_N": 280.0}
    touch.update(clamped=False, held_peak_force_N=None, quasi_static_force_limit_N=140.0)
    summary = {"controllers": {"IC": {"contacts": [touch, clamp]}, "MSEA": {"contacts": [touch]}}}
    assert iso_limits(summary, scenario) == [
        (280.0, "ISO/TS 15066 hand, transient 280 N", "transient"),
        (320.0, "ISO/TS 15066 forearm, transient 320 N", "transient"),
        (160.0, "ISO/TS 15066 forearm, quasi-static 160 N", "quasi_static"),
    ]
    # Nothing touched: the limits of the person's parts, which would apply.
    untouched = {"controllers": {"IC": {"contacts": []}}}
    assert [label for _, label, _ in iso_limits(untouched, scenario)] == [
        "ISO/TS 15066 hand, transient 280 N",
        "ISO/TS 15066 forearm, transient 320 N",
    ]
