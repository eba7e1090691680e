"""The paper's protocols, composed from the library: pure, in memory, callable from a notebook.

Each module is one protocol (an angle-table row, the null-stress test, pull at an angle, contact
swaps, annealing, the ensemble-size study, the cluster pull, the speed-accuracy study, ...). An
experiment takes networks or ensembles (lists of :class:`isostatic.ContactNetwork`) and typed
settings, and returns frozen dataclasses or :class:`xarray.Dataset` objects. Nothing here reads or
writes files, logs, starts Dask or draws: :mod:`isostatic.workflow` does that around it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["serial_map"]


def serial_map(func: Callable[..., Any], arguments: Sequence[tuple]) -> list[Any]:
    """``[func(*a) for a in arguments]``: the default ``map_fn`` of the experiments, one task after
    the other in order (the workflow passes :func:`isostatic.workflow.tasks.task_mapper`)."""
    return [func(*a) for a in arguments]
