"""Shared fixtures: the paper scenario is simulated once per test session."""

import hypothesis
import pytest

from msea_drake.scenes.slider.scenario import load_scenario

# Property tests are deterministic (same examples every run, no database) and
# have no deadline: the machines are shared and timings are not tested.
hypothesis.settings.register_profile(
    "msea", derandomize=True, deadline=None, database=None, print_blob=True
)
hypothesis.settings.load_profile("msea")


@pytest.fixture(scope="session")
def paper_scenario():
    """The packaged Section V scenario."""
    return load_scenario()


@pytest.fixture(scope="session")
def paper_result(paper_scenario, tmp_path_factory):
    """IC, SEA and MSEA on the paper scenario, with figures and replay."""
    from msea_drake.scenes.slider.job import run_paper

    out_dir = tmp_path_factory.mktemp("paper")
    result = run_paper(paper_scenario, out_dir, printer=lambda *_: None)
    return out_dir, result
