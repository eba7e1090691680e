"""Job of the rule ``angle_figures`` (Figs. PeakedPofTheta, VeryBidisperseAngles, KagomeAngles): an
I/O adapter around :func:`isostatic.experiments.contact_swaps.angle_figures`."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from isostatic.experiments.angle_table import light_cone_fit
from isostatic.experiments.contact_swaps import angle_figures
from isostatic.plotting.angles import plot_kagome_angles, plot_p_theta, plot_size_resolved
from isostatic.plotting.contact_swaps import plot_message
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_ensemble, read_responses

__all__ = ["angle_figures_job"]


def angle_figures_job(
    inputs: Mapping[str, Any], outputs: Mapping[str, Any], *, seed: int, log_path=None
) -> dict[str, Any]:
    """Body of ``angle_figures``: Figs. PeakedPofTheta, VeryBidisperseAngles, KagomeAngles.

    ``inputs`` keys (each optional except ``sequential``): ``sequential``, ``isotropic``,
    ``bidisperse_large`` (ensemble stores), ``kagome`` (list of (label, kind, ensemble, response
    store)). ``outputs``: ``peaked``, ``bidisperse``, ``kagome`` (PNG paths), ``json``.
    ``seed``: the config seed (bootstrap of the kagome light cones, fitted as the angle table
    fits them).
    """
    keys = ("sequential", "isotropic", "bidisperse_large")
    sources = {k: str(inputs[k]) for k in keys if inputs.get(k) is not None}
    ensembles = {k: read_ensemble(path) for k, path in sources.items()}
    kagome = []
    for label, kind, ens_path, resp_path in inputs.get("kagome", []):
        arrays, attrs = read_responses(resp_path)
        cone = light_cone_fit(arrays, attrs, int(seed), kind)
        kagome.append((label, kind, read_ensemble(ens_path), arrays, attrs, cone))
    figs = angle_figures(ensembles, kagome, sources=sources)
    with job_logger(log_path) as logger:
        title = "Contact-angle distribution P(theta) (Fig. PeakedPofTheta)"
        save_figure(plot_p_theta(figs.p_theta, title=title).figure, outputs["peaked"])
        if figs.size_resolved is not None:
            ax = plot_size_resolved(figs.size_resolved, title=figs.bidisperse_title)
        else:
            ax = plot_message("no bidisperse sequential point with large alpha in the sweep")
        save_figure(ax.figure, outputs["bidisperse"])
        fig = (plot_kagome_angles(figs.kagome)[0, 0].figure if figs.kagome
               else plot_message("no kagome point in the sweep").figure)  # fmt: skip
        save_figure(fig, outputs["kagome"])
        for _, kind, *_ in kagome:
            logger.info("%s: %s", kind, figs.record[kind])
        write_json_atomic(outputs["json"], figs.record, safe=True)
    return figs.record
