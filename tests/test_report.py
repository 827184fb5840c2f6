"""Figures a reader can trust: legends off the data, units, F_I >= 0, vector copies.

Uses the paper run of the session (``paper_result`` in conftest.py).
"""

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from msea_drake import report

STEMS = [stem for stem, _, _ in report.FIGURES] + ["safety_metric", "paper_figures"]


@pytest.mark.parametrize("stem", STEMS)
def test_each_figure_is_written_as_png_and_pdf(paper_result, stem):
    out_dir, _ = paper_result
    png = (out_dir / f"{stem}.png").read_bytes()
    pdf = (out_dir / f"{stem}.pdf").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    assert pdf[:5] == b"%PDF-" and len(pdf) > 5_000


def _figures(paper_result, paper_scenario):
    _, result = paper_result
    msea = result.summary["controllers"]["MSEA"]
    figures = {
        stem: report._single_figure(result.logs, msea, paper_scenario, title, panel)
        for stem, title, panel in [*report.FIGURES, report.METRIC_FIGURE]
    }
    figures["paper_figures"] = report._multi_panel_figure(result.logs, msea, paper_scenario)
    for figure in figures.values():
        FigureCanvasAgg(figure).draw()
    return figures


@pytest.fixture(scope="module")
def figures(paper_result, paper_scenario):
    return _figures(paper_result, paper_scenario)


def _overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


@pytest.mark.parametrize("stem", STEMS)
def test_legends_and_limit_labels_never_cover_the_data(figures, stem):
    figure = figures[stem]
    renderer = figure.canvas.get_renderer()
    axes_boxes = [axis.get_window_extent(renderer) for axis in figure.axes]
    legends = [axis.get_legend() for axis in figure.axes if axis.get_legend()] + figure.legends
    assert legends, "no legend"
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for axis_box in axes_boxes:
            assert not _overlaps(box, axis_box), (stem, box, axis_box)
    for axis, axis_box in zip(figure.axes, axes_boxes, strict=True):
        for text in axis.texts:  # the limit labels at the right edge
            assert text.get_window_extent(renderer).x0 >= axis_box.x1 - 1.0, text.get_text()


@pytest.mark.parametrize("stem", STEMS)
def test_every_axis_has_a_unit(figures, stem):
    for axis in figures[stem].axes:
        assert "[" in axis.get_ylabel() and "]" in axis.get_ylabel(), axis.get_ylabel()
    assert "[s]" in figures[stem].axes[-1].get_xlabel()


def test_interaction_force_is_plotted_as_eq_2_defines_it(figures, paper_result):
    """F_I = k_m (x_R - x_O) >= 0 (eq. 2); the plant's force on the robot is <= 0."""
    axis = figures["interaction_force"].axes[0]
    assert "eq. 2" in axis.get_ylabel() and "F_I" in axis.get_ylabel()
    curves = [line for line in axis.get_lines() if line.get_label() in ("IC", "SEA", "MSEA")]
    assert len(curves) == 3
    for line in curves:
        values = np.asarray(line.get_ydata())
        assert values.min() >= -1e-9 and values.max() > 5.0, line.get_label()
    _, result = paper_result
    peak = result.summary["controllers"]["IC"]["peak_interaction_force_N"]
    ic = next(line for line in curves if line.get_label() == "IC")
    assert np.max(ic.get_ydata()) == pytest.approx(peak)


def test_limits_do_not_share_a_controller_colour(figures):
    axis = figures["energy"].axes[0]
    controller_colours = {colour.lower() for colour in report.CONTROLLER_COLORS.values()}
    limits = [line for line in axis.get_lines() if line.get_label().startswith("_child")]
    horizontal = [line for line in limits if len(set(np.atleast_1d(line.get_ydata()))) == 1]
    assert len(horizontal) >= 3  # E_max, E_SAFE, SEA limit
    for line in horizontal:
        assert str(line.get_color()).lower() not in controller_colours


def test_multi_panel_figure_has_the_papers_five_panels(figures):
    titles = [axis.get_title(loc="left") for axis in figures["paper_figures"].axes]
    assert [title.split(":")[0] for title in titles] == [f"Fig. {n}" for n in range(8, 13)]


def test_report_renders_results_without_importing_the_jobs():
    """report.py is tables and figures; the jobs import it, never the reverse."""
    import subprocess
    import sys

    code = (
        "import sys, msea_drake.report; "
        "print(sorted(m for m in ('msea_drake.scenes.slider.job', 'msea_drake.doc_tables', "
        "'msea_drake.scenes.slider.diagram') if m in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert result.stdout.strip() == "[]"


def test_doc_tables_command_line():
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "msea_drake.doc_tables", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert "python -m msea_drake.doc_tables" in result.stdout
    assert "--update-readme" in result.stdout and "--check" in result.stdout


def test_the_old_report_command_names_the_doc_tables_one():
    """``python -m msea_drake.report`` no longer forwards (that import was a circle)."""
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "msea_drake.report", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 1
    assert "python -m msea_drake.doc_tables" in result.stderr
    assert "--update-readme" in result.stderr and "--check" in result.stderr
