"""Atomic result JSON files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from isostatic.workflow.jsonfile import json_safe, write_json_atomic


def test_json_safe_converts_numpy_and_non_finite_values():
    data = {1: np.float64(2.5), "a": (np.int64(3), float("nan")), "b": np.array([1.0, np.inf])}
    assert json_safe(data) == {"1": 2.5, "a": [3, None], "b": [1.0, None]}


def test_write_json_atomic_replaces_and_leaves_nothing_behind(tmp_path):
    path = tmp_path / "out" / "r.json"
    write_json_atomic(path, {"x": 1})
    write_json_atomic(path, {"x": float("nan")}, safe=True)
    assert json.loads(path.read_text()) == {"x": None}
    write_json_atomic(path, {"x": float("nan")})  # allowed by default: NaN token
    assert math.isnan(json.loads(path.read_text())["x"])
    with pytest.raises(ValueError):
        write_json_atomic(path, {"x": float("inf")}, allow_nan=False)
    assert math.isnan(json.loads(path.read_text())["x"])  # the old file is untouched
    with pytest.raises(TypeError):
        write_json_atomic(path, {"x": object()})
    assert [p.name for p in path.parent.iterdir()] == ["r.json"]  # no temporary left
