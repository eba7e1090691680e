"""The one "new figure with n panels" helper of the plotting functions."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

__all__ = ["panels"]


def panels(axes, nrows: int, ncols: int, *, figsize: tuple[float, float], name: str) -> np.ndarray:
    """The ``nrows x ncols`` Axes a plotting function draws into.

    Parameters
    ----------
    axes : None, Axes or array-like of Axes
        None: a new figure (constrained layout) of size ``figsize`` (inches) is created. Otherwise
        the caller's Axes, ``nrows * ncols`` of them in any nesting (row-major order).
    name : str
        The calling function, for the error message.

    Returns
    -------
    ndarray of Axes, shape (nrows, ncols)
    """
    if axes is None:
        # pyplot is imported here, not at module level: the workflow selects the Agg backend in
        # isostatic.workflow.figures before pyplot is first imported, and a notebook user keeps
        # their own backend.
        import matplotlib.pyplot as plt

        _, grid = plt.subplots(nrows, ncols, figsize=figsize, layout="constrained", squeeze=False)
        return grid
    grid = np.empty(1, dtype=object)
    grid[0] = axes
    if not isinstance(axes, Axes):
        grid = np.asarray(axes, dtype=object)
    if grid.size != nrows * ncols or not all(isinstance(a, Axes) for a in grid.flat):
        raise ValueError(
            f"{name} needs None or {nrows * ncols} matplotlib Axes ({nrows} x {ncols}); "
            f"got {grid.size} object(s) of types {sorted({type(a).__name__ for a in grid.flat})}"
        )
    return grid.reshape(nrows, ncols)
