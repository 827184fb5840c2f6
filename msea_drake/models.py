"""Where the robot and obstacle models (URDF files) are found.

The repository keeps them in its top-level ``urdf/`` folder; a wheel ships the
same files as the data package ``msea_drake.urdf`` (see ``pyproject.toml``).
"""

from pathlib import Path


def urdf_directory() -> Path:
    """Returns the folder holding ``slider_robot.urdf``, ``obstacle.urdf`` and ``panda.urdf``.

    A source checkout (also an editable install) uses its ``urdf/`` folder;
    an installed wheel uses the copy inside the package.
    """
    package = Path(__file__).resolve().parent
    checkout = package.parent / "urdf"
    if (checkout / "panda.urdf").is_file():
        return checkout
    return package / "urdf"
