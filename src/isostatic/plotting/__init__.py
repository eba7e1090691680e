"""Figures of the paper and of the project's studies, in the matplotlib/freud convention.

Every function draws one figure from plain arrays or library result objects: single-panel
figures are ``plot_x(data..., ax=None) -> Axes``, multi-panel ones ``plot_x(data..., axes=None)
-> ndarray of Axes``. A new figure is created only when no Axes are given; nothing is saved and
no backend is chosen here (the workflow saves with :func:`isostatic.workflow.figures.save_figure`).
Axes carry units: lengths in mean bead diameters, forces per unit applied force.

Modules: :mod:`~isostatic.plotting.response` (light cones, noise function, hard-top response),
:mod:`~isostatic.plotting.spectrum` (densities of states), :mod:`~isostatic.plotting.null_space`
(null vectors of straight floors), :mod:`~isostatic.plotting.moduli` (elastic moduli against N),
:mod:`~isostatic.plotting.annealing` (annealed floors), :mod:`~isostatic.plotting.speed_accuracy`
(solver, null-space-count, ensemble-size and pack-building studies).
"""

# matplotlib is imported here so that this package, and only this package of the library side,
# depends on it (pyplot itself is imported only when a function creates a figure).
import matplotlib  # noqa: F401
