"""summary.json values: what JSON cannot hold is mapped, the rest kept."""

import json
import math

import numpy as np

from msea_drake.summary_json import jsonable, write_summary_json


def test_non_finite_and_numpy_values_become_json_values(tmp_path):
    value = {
        "a": math.nan,
        "b": [np.float64(1.5), np.int64(2), np.bool_(True), np.inf],
        "c": np.array([0.5, np.nan]),
        3: (1.0, "x"),
    }
    expected = {"a": None, "b": [1.5, 2, True, None], "c": [0.5, None], "3": [1.0, "x"]}
    assert jsonable(value) == expected
    path = write_summary_json(tmp_path / "summary.json", value)
    # Strict JSON: NaN or Infinity would make this raise.
    assert json.loads(path.read_text(), parse_constant=lambda name: 1 / 0) == expected
