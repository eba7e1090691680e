"""Figures of the contact-swap experiments (paper Sec. VI, Fig. FixContactAngles; issue 15).

* :func:`figure_swap_light_cones`: the averaged response of every experiment with its light cone;
* :func:`plot_swap_noise`: the noise functions c(N_R) of the experiments;
* :func:`figure_fix_contact_angles`: original, target and final P(theta) of three swap stages;
* :func:`figure_swap_progress`: acceptance and distance against attempts of every stage;
* :func:`plot_message`: an empty panel that says why it is empty.

The arguments are what :mod:`isostatic.experiments.contact_swaps` returns (a ``SwapSummary``, read
through its attributes) and the swap records it writes (plain dicts). Every function draws into
Axes (a new figure when ``ax``/``axes`` is None) and returns them or their Figure; the caller
saves (:func:`isostatic.workflow.figures.save_figure`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from isostatic.plotting._figure import panels
from isostatic.plotting.angles import plot_fix_contact_angles, plot_swap_progress
from isostatic.plotting.response import plot_light_cone, plot_noise_function

__all__ = [
    "CONE_ESTIMATOR_LABEL",
    "figure_fix_contact_angles",
    "figure_swap_light_cones",
    "figure_swap_progress",
    "plot_message",
    "plot_swap_noise",
]

#: How the light-cone angle of these figures is estimated (printed on every panel).
CONE_ESTIMATOR_LABEL = "phi: peaks of the mean profile at one depth, error bootstrapped over"

#: The three panels of Fig. FixContactAngles: (record family, stage, legend labels).
_FIX_PANELS = (
    ("sequential_swaps", "sequential_flat",
     ("original (sequential)", "target (flat)", "after swaps")),
    ("sequential_swaps", "sequential_restored",
     ("flattened", "target (original)", "after swaps back")),
    ("isotropic_swaps", "isotropic_peaked",
     ("original (isotropic, ceiling)", "target (sequential ensemble)", "after swaps")),
)  # fmt: skip


def plot_message(text: str, *, ax: Axes | None = None) -> Axes:
    """An otherwise empty panel carrying ``text`` (why there is nothing to draw)."""
    ax = panels(ax, 1, 1, figsize=(6.0, 4.0), name="plot_message")[0, 0]
    ax.text(0.5, 0.5, text, ha="center", transform=ax.transAxes)
    return ax


def figure_swap_light_cones(summary: Any, *, ncol: int = 4) -> Figure:
    """Mean G_y profile and light cone of every experiment, ``ncol`` panels a row.

    ``summary``: a ``SwapSummary`` (its ``panels``, ``rows`` and the estimator's units).
    """
    names = list(summary.panels)
    nrow = max(1, math.ceil(len(names) / ncol))
    grid = panels(None, nrow, ncol, figsize=(5.2 * ncol, 3.9 * nrow), name="swap light cones")
    by_name = {r["experiment"]: r for r in summary.rows}
    for ax, name in zip(grid.flat, names, strict=False):
        panel = summary.panels[name]
        if panel is None:
            plot_message(f"{name}: fewer than 2 realisations", ax=ax)
            continue
        row = by_name[name]
        plot_light_cone(
            panel["x"], panel["mean"], panel["sem"], panel["depth"], panel["cone"],
            title=f"{name}\ntwo-peak significance {row['two_peak_significance']:.1f}, "
            f"noise slope {row['noise_slope']:.2f}\n{CONE_ESTIMATOR_LABEL} "
            f"{row.get('phi_error_unit', 'packs')}",
            ax=ax,
        )  # fmt: skip
        ax.title.set_fontsize(8)
    for ax in list(grid.flat)[len(names) :]:
        ax.set_visible(False)
    return grid[0, 0].figure


def plot_swap_noise(summary: Any, *, ax: Axes | None = None) -> Axes:
    """c(N_R) of every experiment with a noise function (``summary.noise``)."""
    return plot_noise_function(
        summary.noise, title="Noise function c(N_R) of the contact-swap experiments", ax=ax
    )


def _stage_records(data: Mapping[str, Any] | None, stage: str) -> list[Mapping[str, Any]]:
    """The successful records of one stage over the packs of a family's swap record."""
    if data is None:
        return []
    return [p["swaps"][stage] for p in data["packs"] if "attempts" in p["swaps"].get(stage, {})]


def figure_fix_contact_angles(swaps: Mapping[str, Any], *, axes: Any = None) -> Figure:
    """Fig. FixContactAngles: the first pack's flattening, restoring and isotropic swap.

    ``swaps``: the swap records by family (``sequential_swaps``, ``isotropic_swaps``).
    """
    grid = panels(axes, 1, 3, figsize=(16.5, 4.2), name="figure_fix_contact_angles")
    for ax, (source, stage, labels) in zip(grid.flat, _FIX_PANELS, strict=True):
        data = swaps.get(source)
        recs = _stage_records(data, stage)
        if not recs:
            plot_message(f"no {stage} run", ax=ax)
            continue
        r = recs[0]
        plot_fix_contact_angles(
            np.asarray(r["edges"]), r["initial_density"], r["target"], r["final_density"],
            labels=labels,
            title=f"{stage}, pack {data['packs'][0]['pack_index']}:\ndistance "
            f"{r['initial_distance']:.3f} -> {r['final_distance']:.3f} in {r['acceptances']} "
            f"accepted of {r['attempts']} attempts",
            ax=ax,
        )  # fmt: skip
    return grid[0, 0].figure


def figure_swap_progress(swaps: Mapping[str, Any]) -> Figure:
    """Acceptance rate and distance against attempts of the first pack of every stage."""
    runs = []
    for data in swaps.values():
        for stage in sorted({s for p in data["packs"] for s in p["swaps"]}):
            recs = _stage_records(data, stage)
            if recs:
                runs.append((f"{stage} (pack {data['packs'][0]['pack_index']})", recs[0]))
    return plot_swap_progress(runs)[0, 0].figure
