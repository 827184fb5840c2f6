"""Every example runs (shortened) and prints its results."""

import pathlib
import subprocess
import sys

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parents[1] / "examples").glob("*.py"))


@pytest.mark.parametrize("example", EXAMPLES, ids=[path.stem for path in EXAMPLES])
def test_example_runs(example):
    result = subprocess.run(
        [sys.executable, str(example), "--duration", "2.0"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "peak |F_I|" in result.stdout


def test_there_are_examples():
    assert EXAMPLES
