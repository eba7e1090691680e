"""Public readers of everything the workflow writes: stores, tables and JSON results.

One reader per kind of output (layout: ``docs/store_schema.md``):

* ``results/ensembles/<family>/<point>.zarr``: :func:`open_ensemble` (list of
  ``ContactNetwork``) or :func:`open_ensemble_tree` (``xarray.DataTree``, labelled arrays);
* ``results/responses/.../<point>.zarr``: :func:`open_responses` (``xarray.Dataset`` of the
  realisations) and :func:`open_response_failures` (the failed ones);
* ``results/null_stress/*.zarr`` (the stress maps): :func:`open_stress_maps` (``DataTree``);
* any store: :func:`open_store` (``xarray.DataTree``, one node per group);
* ``results/tables/*.csv`` and the ``*.tsv`` benchmark tables: :func:`open_table`
  (``pandas.DataFrame``);
* ``results/fits/phi_estimates/<family>/<point>.json``: :func:`open_phi_estimates` (the
  point's :class:`~isostatic.experiments.phi_estimators.PhiEstimates`, resamples included);
* ``results/**/*.json``: :func:`open_result` (dict).

Every store reader checks the store as the workflow does (completion marker, manifest, every
chunk's CRC-32C and every array's content hash): a damaged store raises
:class:`~isostatic.workflow.stores.CorruptStoreError`, never reads as data. Given ``expect`` (a
mapping of identity fields such as ``{"point_id": ..., "config_seed": 2012}``), a reader
refuses a file made for something else with
:class:`~isostatic.workflow.identity.StoreIdentityError`. The arrays are loaded into memory
(numpy-backed xarray objects); ``xarray.open_zarr(path)`` opens the same stores lazily, without
these checks.

Lengths are in mean bead diameters; array ``units`` attributes say so per array.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from isostatic.network import ContactNetwork
from isostatic.workflow.jsonfile import read_json
from isostatic.workflow.stores import (
    ENSEMBLE_SCHEMA,
    NULL_STRESS_SCHEMA,
    RESPONSE_SCHEMA,
    group_names,
    read_attrs,
    read_ensemble,
    read_group,
)

if TYPE_CHECKING:  # xarray and pandas are imported when a reader runs
    import pandas
    import xarray

    from isostatic.experiments.phi_estimators import PhiEstimates

__all__ = [
    "open_ensemble",
    "open_ensemble_tree",
    "open_phi_estimates",
    "open_response_failures",
    "open_responses",
    "open_result",
    "open_store",
    "open_stress_maps",
    "open_table",
]

Expect = Mapping[str, Any] | None


def _require_schema(path: str | os.PathLike, schema: str, expect: Expect) -> None:
    found = read_attrs(path, expect=expect).get("schema")
    if found != schema:
        raise ValueError(f"{str(path)!r} is a {found!r} store, not {schema!r}")


def _dataset(path: str | os.PathLike, group: str, expect: Expect) -> xarray.Dataset:
    """One group of a store as a Dataset: index coordinates (arrays named as their dimension)
    and the coordinates the arrays' ``coordinates`` attributes name, the rest data variables."""
    import xarray as xr

    arrays, attrs = read_group(path, group, expect=expect)
    coord_names = {name for name, (dims, _, _) in arrays.items() if dims == (name,)}
    for _, _, a in arrays.values():
        coord_names.update(n for n in str(a.get("coordinates", "")).split() if n in arrays)
    variables = {
        name: xr.Variable(dims, data, {k: v for k, v in a.items() if k != "coordinates"})
        for name, (dims, data, a) in arrays.items()
    }
    return xr.Dataset(
        {n: v for n, v in variables.items() if n not in coord_names},
        coords={n: v for n, v in variables.items() if n in coord_names},
        attrs={**attrs, "store": str(path), "group": group},
    )


def open_store(path: str | os.PathLike, *, expect: Expect = None) -> xarray.DataTree:
    """Any store of the workflow as an ``xarray.DataTree``, one node per group (checked).

    Parameters
    ----------
    path : path-like
        The ``.zarr`` store directory.
    expect : mapping, optional
        Identity fields the store must record (see the module docstring).

    Returns
    -------
    xarray.DataTree
        ``tree["/"]`` the root arrays, ``tree["scalars"]``, ``tree["failures"]`` ... the
        subgroups'; dims as ``docs/store_schema.md`` lists them; the store's root attributes
        (without the manifest) on every node.
    """
    import xarray as xr

    groups = {"": None, **dict.fromkeys(group_names(path))}
    nodes = {f"/{g}": _dataset(path, g, expect) for g in groups}
    return xr.DataTree.from_dict(nodes)


def open_ensemble(path: str | os.PathLike, *, expect: Expect = None) -> list[ContactNetwork]:
    """The packs of an ensemble store, as the library's networks (checked).

    Parameters
    ----------
    path : path-like
        ``results/ensembles/<family>/<point>.zarr``.
    expect : mapping, optional
        Identity fields, e.g. ``{"point_id": "sequential/bidisperse_alpha1.4_N512"}``.

    Returns
    -------
    list of ContactNetwork
        In pack order; ``info`` holds each pack's build metadata (``status``, ``phi``, ...).
        Pack p's index in the requested ensemble is ``open_ensemble_tree(path)["pack"][p]``.
    """
    return read_ensemble(path, expect=expect)


def open_ensemble_tree(path: str | os.PathLike, *, expect: Expect = None) -> xarray.DataTree:
    """An ensemble store as labelled arrays (checked).

    Returns
    -------
    xarray.DataTree
        Root: ``positions`` (bead, xy), ``radii`` (bead), ``contacts`` (contact, end), ``box``
        (pack, xy), offsets (pack_boundary), with the ``pack`` index coordinate;
        ``tree["scalars"]``: per-pack build metadata (pack); ``tree["timings"]``: timings, s.
    """
    _require_schema(path, ENSEMBLE_SCHEMA, expect)
    return open_store(path, expect=expect)


def open_responses(path: str | os.PathLike, *, expect: Expect = None) -> xarray.Dataset:
    """The successful realisations of a response store (checked).

    Parameters
    ----------
    path : path-like
        ``results/responses/<family>/<point>.zarr`` or ``.../isotropic_<experiment>/...``.
    expect : mapping, optional
        Identity fields the store must record.

    Returns
    -------
    xarray.Dataset
        ``profiles`` (realisation, bin_centres, component): the response G_x, G_y per unit
        applied force per mean bead diameter at the store's ``depth``; ``bin_centres`` (x of
        the bin relative to the forcing bead, mean bead diameters) and ``pack_index`` (per
        realisation) are coordinates; ``depth_profiles`` (realisation, depths, bin_centres,
        component) where the store has extra depths; diagnostics (``residual``, ...) per
        realisation. Root attributes (``depth``, ``bin_width``, ``identity``, ...) as ``attrs``.
        The mean response is ``ds.profiles.mean("realisation")``.
    """
    _require_schema(path, RESPONSE_SCHEMA, expect)
    return _dataset(path, "", expect)


def open_response_failures(path: str | os.PathLike, *, expect: Expect = None) -> xarray.Dataset:
    """The failed realisations of a response store: dimension ``failure`` (checked).

    Returns
    -------
    xarray.Dataset
        ``status`` (why), ``reason`` (the message), ``forcing_bead``, ``floppy_modes``,
        ``point_projection``, with the ``pack_index`` coordinate.
    """
    _require_schema(path, RESPONSE_SCHEMA, expect)
    return _dataset(path, "failures", expect)


def open_stress_maps(path: str | os.PathLike, *, expect: Expect = None) -> xarray.DataTree:
    """The null-stress map store (checked).

    Returns
    -------
    xarray.DataTree
        One node per map (``isotropic_ceiling``, ``sequential_ceiling``, ``elastic_strip``):
        ``sigma`` (y, x, i, j), the mean coarse-grained stress tensor per unit applied force
        (compression positive) on the grid ``x``, ``y`` (mean bead diameters, index
        coordinates), and ``count`` (y, x), the realisations averaged at each grid point.
    """
    _require_schema(path, NULL_STRESS_SCHEMA, expect)
    return open_store(path, expect=expect)


def open_table(path: str | os.PathLike) -> pandas.DataFrame:
    """A table the workflow writes (``results/tables/*.csv``; ``*.tsv`` benchmark tables).

    Returns
    -------
    pandas.DataFrame
        One row per table row, columns as in the file's header (empty cells as NaN).
    """
    import pandas as pd

    path = Path(path)
    return pd.read_csv(path, sep="\t" if path.suffix == ".tsv" else ",")


def open_result(path: str | os.PathLike, *, expect: Expect = None) -> Any:
    """A JSON result (fits, summaries); with ``expect``, its identity is checked first.

    Returns
    -------
    object
        The parsed JSON (a dict for every result the workflow writes).
    """
    return read_json(path, expect=expect)


def open_phi_estimates(
    path: str | os.PathLike, *, expect: Expect = None, responses: str | os.PathLike | None = None
) -> PhiEstimates | None:
    """A sweep point's phi estimates, as its light-cone job wrote them (identity checked).

    Parameters
    ----------
    path : path-like
        ``results/fits/phi_estimates/<family>/<point>.json``.
    expect : mapping, optional
        Identity fields the file must record (``point_id``, ``config_seed``, ...).
    responses : path-like, optional
        The response store the estimates must have been computed from, as it is now (its
        fingerprint is compared; ``StoreIdentityError`` when it differs).

    Returns
    -------
    PhiEstimates or None
        Every estimator of :data:`~isostatic.experiments.phi_estimators.ESTIMATORS` (degrees)
        with its pack-bootstrap samples; :func:`~isostatic.experiments.phi_estimators.
        headline_phi` gives the angle table's headline. None where the point has no estimates
        (no multi-depth profiles of >= 2 packs).
    """
    from isostatic.experiments.phi_estimators import phi_estimates_from_record
    from isostatic.workflow.identity import check_identity
    from isostatic.workflow.stores import store_fingerprint

    data = read_json(path, expect=expect)
    if responses is not None:
        check_identity(path, data, {"responses": {"sha256": store_fingerprint(responses)}})
    return phi_estimates_from_record(data["phi"])
