"""Analysis jobs that read stores only (I/O adapters of :mod:`isostatic.experiments.angle_table`,
``noise`` and ``hard_top``): the contact-angle against light-cone table (paper Table
AnglesVsPeakPositions), the light-cone figure and fit of each sweep point, the response map, the
noise function (Fig. NoiseFunction) and the hard-top response (Fig. HardTopResponse).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from isostatic.experiments import angle_table as table
from isostatic.experiments.hard_top import mean_profile, profile_summary
from isostatic.experiments.noise import SLOPE_ESTIMATOR, noise_record
from isostatic.experiments.phi_estimators import RESOLVED_ERROR_DEG
from isostatic.plotting import response as plots
from isostatic.plotting.light_cone_map import plot_response_map
from isostatic.workflow import stores
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.figures import save_figure
from isostatic.workflow.identity import point_expectation
from isostatic.workflow.jsonfile import write_csv_atomic, write_json_atomic, write_text_atomic
from isostatic.workflow.phi_file import read_phi_estimates, write_phi_estimates

__all__ = ["angle_table_job", "hard_top_job", "light_cone_job", "noise_function_job",
           "write_angle_table"]  # fmt: skip


def write_angle_table(rows: Sequence[Mapping[str, Any]], csv_path, md_path) -> None:
    """The angle table as CSV (all columns, full precision) and Markdown (rounded)."""
    write_csv_atomic(csv_path, rows, table.TABLE_COLUMNS)
    write_text_atomic(md_path, table.angle_table_markdown(rows))


def _responses(path) -> tuple[dict[str, Any], dict[str, Any], float, int]:
    """``(arrays, attrs, depth, realisations)`` of a response store."""
    arrays, attrs = stores.read_responses(path)
    return arrays, attrs, float(attrs["depth"]), int(np.asarray(arrays["profiles"]).shape[0])


def angle_table_job(points: Sequence[SweepPoint], ensemble_paths, response_paths, phi_paths,
                    csv_path, md_path, progress=None) -> list[dict[str, Any]]:  # fmt: skip
    """The contact-angle vs light-cone table of the sequential and lattice points (one
    :func:`~isostatic.experiments.angle_table.angle_table_row` per point, with the estimates of
    its phi-estimates file; ``progress(line)`` after each, e.g. the job's logger)."""
    rows = []
    for point, ens, resp, phi in zip(points, ensemble_paths, response_paths, phi_paths,
                                     strict=True):  # fmt: skip
        networks, pack_ids = stores.read_packs(ens, point_expectation(point))
        with stores.quiet_snakemake_marker():
            scalars = stores.read_scalars(ens)
        arrays, attrs = stores.read_responses(resp)
        est = read_phi_estimates(phi, point, resp, seed := attrs["config_seed"])
        rows.append(table.angle_table_row(point, networks, arrays, attrs, pack_ids=pack_ids,
                                          seed=seed, scalars=scalars, estimates=est))  # fmt: skip
        if progress is not None:
            progress(f"row {len(rows)} of {len(points)}: {point.id}")
    write_angle_table(rows, csv_path, md_path)
    return rows


def light_cone_job(point: SweepPoint, ensemble_path, response_path, phi_json, light_cone_png,
                   fit_json, response_map_png=None) -> None:  # fmt: skip
    """One sweep point's phi estimates (:mod:`isostatic.workflow.phi_file`), light-cone figure
    and fit (JSON) and, given ``response_map_png``, its map of ``-G_y(x, depth)``, from one pack
    bootstrap (:func:`~isostatic.experiments.angle_table.point_light_cone`)."""
    networks, pack_ids = stores.read_packs(ensemble_path, point_expectation(point))
    arrays, attrs = stores.read_responses(response_path)
    seed = attrs["config_seed"]
    made = table.point_light_cone(point, networks, arrays, attrs, seed=seed, pack_ids=pack_ids,
                                  response_map=response_map_png is not None)  # fmt: skip
    write_phi_estimates(phi_json, made.estimates, point, response_path, seed)
    _write_light_cone(point, made.figure, arrays, attrs, light_cone_png, fit_json)
    if made.response_map is not None:
        _write_response_map(point, made.response_map, arrays, response_map_png)


def _write_response_map(point: SweepPoint, rmap: table.ResponseMap, arrays, png_path) -> None:
    fit = rmap.fit
    ax = plot_response_map(
        rmap.depth_profiles, arrays["bin_centres"], arrays["depths"], statistic=rmap.statistic,
        phi=fit.phi if fit else None, phi_error=fit.phi_error if fit else None,
        phi_label=f"phi ({rmap.estimator},\nerror over {rmap.error_unit})",
        paper_phi=rmap.paper_phi,
        title=f"{point.id}: {rmap.statistic} of {rmap.depth_profiles.shape[0]} realisations"
        + (" (mean dominated by a few)" if rmap.dominated else ""),
    )  # fmt: skip
    save_figure(ax.figure, png_path)


def _write_light_cone(point: SweepPoint, fig: table.LightConeFigure, arrays, attrs, png_path,
                      json_path) -> None:  # fmt: skip
    paper, window = table.paper_values(point), fig.n_analysed < fig.n_stored
    depth = float(attrs["depth"])
    ax = plots.plot_light_cone(
        arrays["bin_centres"], fig.mean, fig.sem, depth, fig.cone,
        title=f"{point.id}: response at depth {depth:g} diameters" + (f"\n{fig.n_analysed} of "
              f"{fig.n_stored} realisations: forcings in the forcing window" if window else ""),
        paper_phi=paper[2], estimator=fig.estimator, error_unit=fig.error_unit,
        max_error=RESOLVED_ERROR_DEG, headline=fig.headline,
    )  # fmt: skip
    save_figure(ax.figure, png_path)
    write_json_atomic(json_path, table.light_cone_record(point, fig, attrs), safe=True)


def noise_function_job(labelled_paths: Sequence[tuple[str, str | os.PathLike]], seed: int,
                       n_splits: int, png_path, json_path) -> None:  # fmt: skip
    """Fig. NoiseFunction: c(N_R) of each store's G_y profiles, one curve each, with the slope
    of :func:`~isostatic.observables.noise.noise_slope`."""
    curves, record, depth = [], [], None
    for label, path in labelled_paths:
        arrays, attrs = stores.read_responses(path)
        depth = attrs["depth"]
        nf, entry = noise_record(label, arrays, seed, n_splits)
        entry.update(store=str(path), skipped=attrs.get("skipped", ""))
        if nf is not None:
            curves.append((label, nf))
        record.append(entry)
    title = f"Noise function of the response at depth {depth:g} diameters"
    save_figure(plots.plot_noise_function(curves, title=title).figure, png_path)
    record = {"n_splits": n_splits, "slope_estimator": SLOPE_ESTIMATOR, "curves": record}
    write_json_atomic(json_path, record, safe=True)


def hard_top_job(
    point: SweepPoint, ceiling_path, floor_path, png_path, json_path, hyperstatic_path=None
) -> None:
    """Fig. HardTopResponse: averaged profiles with a hard ceiling (isostatic and, given
    ``hyperstatic_path``, hyperstatic packs; each normalised to its maximum) and with a free top.
    The JSON holds per experiment :func:`~isostatic.experiments.hard_top.profile_summary` and
    the mean coordination Z = 2n/N."""
    record: dict[str, Any] = {"point": point.id}
    depth = math.nan

    def curve(label: str, key: str, path) -> plots.ProfileCurve:
        nonlocal depth
        arrays, attrs, depth, r = _responses(path)
        z = attrs.get("mean_coordination")
        record[key] = {
            "n_realisations": r, "n_failed": attrs.get("n_failed"),
            "skipped": attrs.get("skipped", ""), "mean_coordination": z,
            **profile_summary(arrays, depth),
        }  # fmt: skip
        mean, sem = mean_profile(arrays["profiles"])
        return plots.ProfileCurve(
            label, np.asarray(arrays["bin_centres"]), mean, sem, r,
            coordination=float(z) if isinstance(z, (int, float)) else None,
        )  # fmt: skip

    ceiling = [curve("isostatic, hard ceiling", "hard_ceiling", ceiling_path)]
    if hyperstatic_path is not None:
        ceiling += [curve("hyperstatic, hard ceiling", "hyperstatic_hard_ceiling",
                          hyperstatic_path)]  # fmt: skip
    free_top = curve("isostatic, free top", "free_top", floor_path)
    title = f"{point.id}: floor-cut packs, response at depth {depth:g} diameters "
    axes = plots.plot_hard_top(ceiling, free_top, depth, title=title + "(shaded: standard error)")
    save_figure(axes[0].figure, png_path)
    write_json_atomic(json_path, record, safe=True)
