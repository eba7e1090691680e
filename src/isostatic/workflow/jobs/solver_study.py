"""The speed-accuracy study of the force solvers (chart 1) and of the null-space count: the
protocol is :mod:`isostatic.experiments.solver_study` (re-exported here for the rule's script,
``workflow/scripts/speed_accuracy.py``); this module adds the plain-JSON form of its records.
"""

from __future__ import annotations

import dataclasses
import math

from isostatic.experiments.solver_study import (
    RankRecord,
    SolverRecord,
    compare_rank_methods,
    compare_solvers,
    reference_forces,
    study_networks,
)

__all__ = [
    "RankRecord",
    "SolverRecord",
    "compare_rank_methods",
    "compare_solvers",
    "records_to_json",
    "reference_forces",
    "study_networks",
]


def records_to_json(records, references=None) -> dict:
    """Plain-JSON form of study records (NaN and infinities as null)."""

    def clean(value):
        if isinstance(value, float) and not math.isfinite(value):
            return None
        return value

    rows = [{k: clean(v) for k, v in dataclasses.asdict(r).items()} for r in records]
    return {"records": rows, "references": references or {}}
