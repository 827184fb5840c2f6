"""The installed package finds its models and scenarios outside a source checkout."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from msea_drake.models import urdf_directory

REPO = Path(__file__).resolve().parents[1]
MODELS = ("slider_robot.urdf", "obstacle.urdf", "panda.urdf")


def test_checkout_urdf_directory_holds_every_model():
    directory = urdf_directory()
    assert directory == REPO / "urdf"
    for name in MODELS:
        assert (directory / name).is_file(), name


@pytest.mark.slow
def test_wheel_ships_models_and_scenarios(tmp_path):
    # A regular (non-editable) install only sees what the wheel contains.
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(REPO)],
        check=True,
        timeout=300,
    )
    (wheel,) = tmp_path.glob("msea_drake-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for name in MODELS:
        assert f"msea_drake/urdf/{name}" in names
    assert "msea_drake/scenarios/paper.yaml" in names
    assert "msea_drake/models.py" in names


def test_every_subpackage_is_listed_for_the_wheel():
    """A package folder missing from pyproject's list would be left out of the wheel."""
    import tomllib

    listed = set(
        tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {
        ".".join(init.parent.relative_to(REPO).parts)
        for init in (REPO / "msea_drake").rglob("__init__.py")
    }
    assert found - listed == set()
