"""Saving the figures that :mod:`isostatic.plotting` draws (the workflow's side of the figures).

The plotting functions draw into Axes and return them; the jobs save the figure here. This module
is the only place that chooses a matplotlib backend: it selects the non-interactive ``Agg``
backend once, when it is imported, before :mod:`matplotlib.pyplot` is imported by anything in
the workflow (jobs run without a display, under Snakemake or on Dask workers). A library user
who imports :mod:`isostatic.plotting` in a notebook keeps their own backend.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

# Before pyplot: the figure jobs never open windows, and a worker without a display must not
# try to load an interactive backend.
matplotlib.use("Agg")

import matplotlib.pyplot as plt  # after the backend is chosen
from matplotlib.figure import Figure

from isostatic.workflow.jsonfile import atomic_path

__all__ = ["FIGURE_DPI", "save_figure"]

#: Resolution of every saved figure (dots per inch).
FIGURE_DPI = 120


def save_figure(fig: Figure, path: str | os.PathLike, *, dpi: int = FIGURE_DPI) -> Path:
    """Write ``fig`` to ``path`` atomically, then close it.

    The figure is written to a temporary file in the same directory and renamed onto ``path``, so
    a reader (or Snakemake after a killed job) never sees a half-written image. The format is
    taken from the suffix of ``path`` (``.png``, ``.pdf``, ``.svg``, ...). The figure is closed
    afterwards (pyplot keeps every open figure alive otherwise).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to save; for Axes ``ax`` returned by a plotting function pass ``ax.figure``.
    path : path-like
        Output file; its parent directories are created.
    dpi : int
        Resolution (dots per inch).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    if not isinstance(fig, Figure):
        raise TypeError(
            f"save_figure needs a matplotlib Figure (for Axes pass ax.figure); got {type(fig)!r}"
        )
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    if not fmt:
        raise ValueError(f"path must end in a figure format suffix such as .png; got {str(path)!r}")
    try:
        with atomic_path(path, suffix=path.suffix) as tmp:
            # Tight: a label or legend reaching past the figure's edge is kept, not cut off.
            fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path
