"""Cluster pulls (paper Sec. IV.B, Fig. ClusterPull), in memory: one floor-cut pack forced on a
cluster of beads, and the cluster sizes and point projections of isotropic floor responses.

The drawn pack
--------------
From the isotropic sweep point nearest ``n_beads``, the first ``packs`` packs (store order) are
cut with :func:`~isostatic.floors.cuts.floor_cut` (free top) at heights 0, ``height_step``,
... below L_y, and k = dim null M^T of each cut comes from
:func:`~isostatic.mechanics.rank.rank_analysis` (M is square, so k is also dim null M). The scan
stops at the first cut with an unambiguous rank and k equal to ``null_space`` (the paper's
example has 16); otherwise the cut with k nearest ``null_space`` is used (unambiguous ranks
first, then scan order). The candidates for the forcing bead are those of the isotropic
response rule (:func:`~isostatic.forcing.forcing_candidates`: at least depth + margin above the
floor, in the upper half). They are tried in order of distance from the middle of that band
(x = L_x / 2, y halfway between its lowest and highest candidate); with ``require_cluster`` the
first whose unit downward point force is not balanceable alone (needs at least 2 beads) is
drawn, as in the paper's figure; without it, the nearest candidate.

The statistics
--------------
Over every realisation of every isotropic floor response (the arrays of a response store:
``point_projection``, ``floppy_modes`` and ``cluster_beads`` per realisation, failures with their
projections): the
distribution of beads needed against the paper's cap ``ceil((k + 2) / 2)`` (k + 2 force
components), per k; quantiles of the point projections ``|V^T F| / |F|`` of the loads accepted
as single-bead loads, of those that needed a cluster and of the unreachable ones, with the gap
between the largest accepted alone and the smallest that needed more; the fraction accepted
alone. The acceptance rule is :func:`~isostatic.mechanics.cluster_forces.cluster_force`'s
(:data:`ACCEPTANCE_RULE`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.floors.cuts import floor_cut
from isostatic.forcing import DOWN, ResponseSettings, forcing_candidates
from isostatic.mechanics.cluster_forces import ClusterForce, cluster_cap, cluster_force
from isostatic.mechanics.rank import rank_analysis
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork

__all__ = [
    "ACCEPTANCE_RULE",
    "CARRYING",
    "PAPER",
    "PROJECTION_FLOOR",
    "PROJECTION_QUANTILES",
    "ClusterPullResult",
    "choose_cut",
    "cluster_pull",
    "projection_groups",
    "pull_cluster",
    "response_columns",
    "response_statistics",
    "response_summary",
    "scan_floor_cuts",
]

#: Projections below this (exact zeros included) count as this (log10 of the gap, the figure).
PROJECTION_FLOOR = 1e-17

#: The paper's example (Sec. IV.B, Fig. ClusterPull).
PAPER = {
    "k": 16,
    "beads": 8,
    "statement": "k/2 beads (x and y forces) make a load balanceable, k + 2 "
    "independent forces fix its magnitude and direction; typically far fewer than "
    "k + 2 forces suffice",
}

#: Quantiles reported for the projection distributions.
PROJECTION_QUANTILES = (0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0)

#: A cluster bead "carries" force when its applied force exceeds this fraction of |F_net|.
CARRYING = 1e-6

#: cluster_force's acceptance rule, in words (stored with the statistics).
ACCEPTANCE_RULE = (
    "cluster_force adds beads nearest first (at most ceil((k + 2) / 2), the paper's k + 2 force "
    "components) and accepts the first load F (the bare point force for one bead) whose min-norm "
    "forces f = M^+ P F leave a force-balance residual |M f - F| (>= |V^T F|, the floppy "
    "projection) within rounding: backward_tol (|M|_2 |f| + |F|) + eps_V |F| (backward_tol = "
    "1e-13, eps_V = |M^T V|_2 / s_min the computed floppy basis' accuracy) plus, for a cluster, "
    "the rounding of its construction; with max |f| <= 1e10 |F_net| (1 / RANK_RTOL), the net "
    "force met, and the solver's own residual / backward-error bounds passed. A point force is "
    "thus accepted alone exactly when its floppy projection is at the level of rounding "
    "(about 1e-13 (|M|_2 |f| / |F| + 1) + eps_V), never by a fixed tolerance."
)


def scan_floor_cuts(
    networks: Sequence[ContactNetwork],
    pack_index: Sequence[int],
    *,
    packs: int,
    height_step: float,
    null_space: int,
    progress: Callable[[Mapping[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """k of floor cuts of the first ``packs`` packs at heights 0, ``height_step``, ... < L_y.

    Returns one row per cut (``pack`` position in the store, ``pack_index``, ``height``, ``k``,
    ``self_stress``, ``ambiguous``, ``status``, ``reason``, ``seconds``), in scan order; the scan
    stops after the first unambiguous cut with ``k == null_space``. ``progress(row)`` is called
    after each cut (the workflow logs it).
    """
    if not (
        isinstance(height_step, int | float) and math.isfinite(height_step) and height_step > 0
    ):
        raise ValueError(f"height_step must be a finite positive number; got {height_step!r}")
    rows: list[dict[str, Any]] = []
    for pos, (net, p) in enumerate(zip(networks[:packs], pack_index[:packs], strict=True)):
        for height in np.arange(0.0, float(net.box[1]), float(height_step)):
            start = time.perf_counter()
            row = {"pack": pos, "pack_index": int(p), "height": float(height)}
            try:
                ra = rank_analysis(floor_cut(net, float(height)))
            except (IsostaticError, ValueError) as exc:  # a line through no bead, no rank
                row.update(
                    k=None,
                    self_stress=None,
                    ambiguous=None,
                    status="failed",
                    reason=f"{type(exc).__name__}: {exc}",
                )
            else:
                row.update(
                    k=int(ra.floppy_mode_count),
                    self_stress=int(ra.null_space_dimension),
                    ambiguous=bool(ra.ambiguous),
                    status="ok",
                    reason="",
                )
            row["seconds"] = time.perf_counter() - start
            rows.append(row)
            if progress is not None:
                progress(row)
            if row["status"] == "ok" and not row["ambiguous"] and row["k"] == null_space:
                return rows
    return rows


def choose_cut(rows: Sequence[Mapping[str, Any]], null_space: int) -> Mapping[str, Any]:
    """The scanned cut to draw: unambiguous ranks first, then k nearest ``null_space``, then
    scan order."""
    ok = [(i, r) for i, r in enumerate(rows) if r["status"] == "ok"]
    if not ok:
        raise IsostaticError(f"no floor cut of the {len(rows)} scanned has a rank")
    return min(ok, key=lambda ir: (bool(ir[1]["ambiguous"]), abs(ir[1]["k"] - null_space), ir[0]))[
        1
    ]


def pull_cluster(
    network: ContactNetwork,
    settings: ResponseSettings,
    *,
    require_cluster: bool = True,
    net_force=DOWN,
) -> tuple[ClusterForce, np.ndarray, dict[str, Any]]:
    """The cluster pull drawn (module docstring): ``(cluster, forces, info)``.

    ``forces`` (n,) are the contact forces of :meth:`ForceSolver.solve` for ``cluster.applied``
    (per unit net force, f > 0 compressive); ``info`` holds the candidates tried, how many were
    accepted alone, the solve's residual and backward error.
    """
    candidates = forcing_candidates(network, settings)
    if candidates.size == 0:
        raise IsostaticError("no forcing candidate on this floor cut (pack too small)")
    y = network.positions[candidates, 1]
    centre = np.array([0.5 * network.box[0], 0.5 * (y.min() + y.max())])
    d = network.positions[candidates] - centre
    order = candidates[np.lexsort((candidates, np.hypot(d[:, 0], d[:, 1])))]
    solver = ForceSolver(network)
    tried, alone, unreachable = 0, 0, 0
    chosen = None
    for bead in order:
        tried += 1
        try:
            cf = cluster_force(network, int(bead), net_force, solver=solver)
        except IsostaticError:  # unreachable within the cap: try the next candidate
            unreachable += 1
            continue
        if cf.n_beads == 1:
            alone += 1
        if chosen is None and not require_cluster:
            chosen = cf
        if cf.n_beads >= 2 and chosen is None:
            chosen = cf
        if chosen is not None:
            break
    if chosen is None:
        raise IsostaticError(
            f"none of {tried} forcing candidates needed a cluster ({alone} balanceable alone, "
            f"{unreachable} unreachable); set cluster_pull.require_cluster: false"
        )
    sol = solver.solve(chosen.applied)
    info = {
        "candidates": int(candidates.size),
        "candidates_tried": tried,
        "tried_accepted_alone": alone,
        "tried_unreachable": unreachable,
        "solver_floppy_modes": int(solver.floppy_basis().shape[1]),
        "residual": float(sol.residual),
        "backward_error": float(sol.backward_error),
        "max_abs_force": float(sol.max_abs_force),
        "method": sol.method,
    }
    return chosen, np.asarray(sol.forces, dtype=np.float64), info


# ------------------------------------------------------------------------------ statistics
def _quantiles(values: np.ndarray) -> dict[str, float] | None:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return None
    q = np.quantile(v, PROJECTION_QUANTILES)
    return {
        f"q{round(100 * p):02d}": float(x) for p, x in zip(PROJECTION_QUANTILES, q, strict=True)
    }


def response_columns(
    label: str, arrays: Mapping[str, Any], source: str = ""
) -> dict[str, np.ndarray]:
    """The columns :func:`response_summary` reads from one response store's arrays; pack
    indices are prefixed with ``label`` (packs are told apart by store when pooling).

    Raises
    ------
    IsostaticError
        The arrays lack ``point_projection`` or ``floppy_modes`` (a store written before
        response stores kept them).
    """
    missing = [n for n in ("point_projection", "floppy_modes") if n not in arrays]
    if missing:
        raise IsostaticError(
            f"{source or label!r} has no {missing}: written before response stores kept them; "
            "rebuild it (snakemake --forcerun respond_isotropic)"
        )
    return {
        "b": np.asarray(arrays["cluster_beads"], dtype=np.int64),
        "k": np.asarray(arrays["floppy_modes"], dtype=np.int64),
        "p": np.asarray(arrays["point_projection"], dtype=np.float64),
        # packs are told apart by store as well as pack index when pooling
        "pi": np.char.add(f"{label}:", np.asarray(arrays["pack_index"]).astype(str)),
        "fp": np.asarray(arrays["failures/point_projection"], dtype=np.float64),
        "fk": np.asarray(arrays["failures/floppy_modes"], dtype=np.int64),
        "fs": np.asarray(arrays["failures/status"], dtype=str),
        "fpi": np.char.add(f"{label}:", np.asarray(arrays["failures/pack_index"]).astype(str)),
    }


def response_statistics(
    responses: Mapping[str, tuple[Mapping[str, Any], Mapping[str, Any]]],
) -> dict[str, Any]:
    """Cluster sizes against k and point projections of isotropic floor responses.

    Parameters
    ----------
    responses : mapping label -> (arrays, attrs)
        The arrays and attributes of response stores
        (:func:`~isostatic.workflow.stores.read_responses`) with ``point_projection``
        and ``floppy_modes``; ``attrs`` may carry ``path``.

    Returns
    -------
    dict
        ``per_store`` (one summary per label) and ``pooled`` (all realisations): counts
        (``n_ok``, ``n_unreachable``, ``n_failed``, ``n_decided``: ok + unreachable, the loads
        cluster_force decided), ``single_bead_fraction`` (accepted alone / decided),
        ``beads_histogram``, ``by_k`` (per k: loads, cap, mean/median/max beads, fraction alone,
        fraction at the cap), ``components_over_k_plus_2`` (2 b / (k + 2): mean and quantiles
        over the ok loads), the projection quantiles ``projection_alone``,
        ``projection_cluster``, ``projection_unreachable``, and ``gap``: the largest projection
        accepted alone, the smallest that needed a cluster or was unreachable, and their ratio
        in decades (None when a side is empty).
    """
    keys = ("b", "k", "p", "pi", "fp", "fk", "fs", "fpi")
    columns: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    per_store = {}
    for label, (arrays, attrs) in responses.items():
        one = response_columns(label, arrays, str(attrs.get("path", "")))
        for key, value in one.items():
            columns[key].append(value)
        per_store[label] = {
            "path": str(attrs.get("path", "")),
            "point_id": attrs.get("point_id"),
            "n_beads": (attrs.get("parameters") or {}).get("n_beads"),
            "n_packs": attrs.get("n_packs"),
            **response_summary(**one),
        }
    pooled = response_summary(
        **{k: np.concatenate(v) if v else np.zeros(0) for k, v in columns.items()}
    )
    return {"per_store": per_store, "pooled": pooled}


def _largest_gap(logs: np.ndarray) -> tuple[float, float] | None:
    """The widest empty interval between consecutive sorted values (log10), or None."""
    v = np.sort(logs)
    if v.size < 2:
        return None
    i = int(np.argmax(np.diff(v)))
    return float(v[i]), float(v[i + 1])


def _by_k(b: np.ndarray, k: np.ndarray, fk: np.ndarray) -> dict[str, dict[str, Any]]:
    """Per floppy-mode count k: loads, unreachable loads, cap and the beads needed."""
    by_k = {}
    for kk in sorted(set(k.tolist()) | set(fk.tolist())):
        sel = k == kk
        bb = b[sel]
        by_k[str(kk)] = {
            "loads": int(sel.sum()),
            "unreachable": int((fk == kk).sum()),
            "cap": cluster_cap(kk) if kk >= 0 else None,
            "mean_beads": float(bb.mean()) if bb.size else None,
            "median_beads": float(np.median(bb)) if bb.size else None,
            "max_beads": int(bb.max()) if bb.size else None,
            "fraction_alone": float((bb == 1).mean()) if bb.size else None,
            "fraction_at_cap": float((bb == cluster_cap(kk)).mean())
            if bb.size and kk >= 0
            else None,
        }
    return by_k


def _gap(p, alone, pi, fp, fpi) -> dict[str, Any]:
    """The largest projection accepted alone, the smallest that needed more, and the widest
    empty interval of log10 projection over every decided load (``fp``, ``fpi``: the
    unreachable loads)."""
    cluster = p[~alone]
    above = np.concatenate([cluster[np.isfinite(cluster)], fp[np.isfinite(fp)]])
    alone_p = p[alone & np.isfinite(p)]
    gap: dict[str, Any] = {
        "largest_alone": float(alone_p.max()) if alone_p.size else None,
        "smallest_needing_more": float(above.min()) if above.size else None,
        "lower": None,
        "upper": None,
        "decades": None,
    }
    # The widest empty interval: the gap between the balanceable and the unbalanceable side of
    # the (bimodal) distribution.
    ok_p = np.isfinite(p)
    logs_ok = np.log10(np.maximum(p[ok_p], PROJECTION_FLOOR))
    logs_un = np.log10(np.maximum(fp[np.isfinite(fp)], PROJECTION_FLOOR))
    edges = _largest_gap(np.concatenate([logs_ok, logs_un]))
    if edges is None:
        return gap
    lower, upper = edges
    below_ok = logs_ok <= lower
    below_un = logs_un <= lower
    alone_ok = alone[ok_p]
    rejected_below = np.concatenate(
        [pi[ok_p][below_ok & ~alone_ok], fpi[np.isfinite(fp)][below_un]]
    )
    gap.update(
        lower=10.0**lower,
        upper=10.0**upper,
        decades=upper - lower,
        alone_below=int((below_ok & alone_ok).sum()),
        alone_above=int((~below_ok & alone_ok).sum()),
        cluster_below=int((below_ok & ~alone_ok).sum()),
        cluster_above=int((~below_ok & ~alone_ok).sum()),
        unreachable_below=int(below_un.sum()),
        unreachable_above=int((~below_un).sum()),
        # Loads below the gap that were still refused alone: rejected for their forces'
        # accuracy (an ill-conditioned pack), not for their projection.
        rejected_below_packs=int(np.unique(rejected_below).size),
    )
    return gap


def response_summary(b, k, p, pi, fp, fk, fs, fpi) -> dict[str, Any]:
    """The summary of :func:`response_statistics` for one set of columns.

    Parameters
    ----------
    b, k, p, pi : array_like, shape (m,)
        Per accepted load: beads used, floppy-mode count of its pack, point projection,
        pack label.
    fp, fk, fs, fpi : array_like, shape (f,)
        Per failed load: point projection, k, status (``"unreachable"`` and others), pack label.
    """
    b = np.asarray(b, dtype=np.int64)
    k = np.asarray(k, dtype=np.int64)
    p = np.asarray(p, dtype=np.float64)
    unreachable = np.asarray(fs, dtype=str) == "unreachable"
    fp = np.asarray(fp, dtype=np.float64)[unreachable]
    fk = np.asarray(fk, dtype=np.int64)[unreachable]
    fpi = np.asarray(fpi, dtype=str)[unreachable]
    pi = np.asarray(pi, dtype=str)
    n_ok, n_un = int(b.size), int(unreachable.sum())
    decided = n_ok + n_un
    alone = b == 1
    caps = np.array([cluster_cap(int(x)) for x in k], dtype=np.int64) if k.size else k
    ratio = 2.0 * b / (k + 2.0) if b.size else np.zeros(0)
    hist_values, hist_counts = np.unique(b, return_counts=True) if b.size else ([], [])
    return {
        "n_ok": n_ok,
        "n_unreachable": n_un,
        "n_failed": int(np.asarray(fs).size),
        "n_decided": decided,
        "n_alone": int(alone.sum()),
        "single_bead_fraction": float(alone.sum() / decided) if decided else None,
        "mean_k": float(k.mean()) if k.size else None,
        "mean_beads": float(b.mean()) if b.size else None,
        "mean_cap": float(caps.mean()) if caps.size else None,
        "fraction_below_cap": float((b < caps).mean()) if b.size else None,
        "cluster_mean_beads": float(b[~alone].mean()) if np.any(~alone) else None,
        "beads_histogram": {
            str(int(v)): int(c) for v, c in zip(hist_values, hist_counts, strict=True)
        },
        "components_over_k_plus_2": {
            "mean": float(ratio.mean()) if ratio.size else None,
            **(_quantiles(ratio) or {}),
        },
        "by_k": _by_k(b, k, fk),
        "projection_alone": _quantiles(p[alone]),
        "projection_cluster": _quantiles(p[~alone]),
        "projection_unreachable": _quantiles(fp),
        "gap": _gap(p, alone, pi, fp, fpi),
    }


def projection_groups(responses: Mapping[str, Mapping[str, Any]]) -> dict[str, np.ndarray]:
    """Point projections of all responses (label -> arrays), by outcome: accepted alone,
    cluster, unreachable."""
    alone, cluster, unreachable = [], [], []
    for a in responses.values():
        b = np.asarray(a["cluster_beads"])
        p = np.asarray(a["point_projection"], dtype=np.float64)
        alone.append(p[b == 1])
        cluster.append(p[b > 1])
        fails = np.asarray(a["failures/status"], dtype=str) == "unreachable"
        unreachable.append(np.asarray(a["failures/point_projection"], dtype=np.float64)[fails])

    def cat(x):
        return np.concatenate(x) if x else np.zeros(0)

    return {
        "accepted alone": cat(alone),
        "needed a cluster": cat(cluster),
        "unreachable within the cap": cat(unreachable),
    }


# ------------------------------------------------------------------------------ the experiment
@dataclasses.dataclass(frozen=True)
class ClusterPullResult:
    """What :func:`cluster_pull` found.

    Attributes
    ----------
    cut : ContactNetwork
        The drawn floor cut.
    cluster : ClusterForce
        Its cluster pull.
    forces : ndarray, shape (n,)
        Contact forces balancing ``cluster.applied`` (per unit net force, f > 0 compressive).
    chosen : mapping
        The scan row of the drawn cut.
    groups : dict label -> ndarray
        Point projections by outcome (:func:`projection_groups`).
    record : dict
        The JSON record (scan, drawn cut, statistics; without the workflow's paths and timing).
    """

    cut: ContactNetwork
    cluster: ClusterForce
    forces: np.ndarray
    chosen: Mapping[str, Any]
    groups: dict[str, np.ndarray]
    record: dict[str, Any]


def _drawn(chosen, cut: ContactNetwork, cluster: ClusterForce, info) -> dict[str, Any]:
    k = int(cluster.floppy_mode_count)
    return {
        "pack_index": chosen["pack_index"],
        "floor_height": chosen["height"],
        "k": k,
        "k_scan": chosen["k"],
        "self_stress": chosen["self_stress"],
        "ambiguous_rank": chosen["ambiguous"],
        "n_beads_in_pack": int(cut.n_beads),
        "centre_bead": int(cluster.beads[0]),
        "centre_position": cut.positions[int(cluster.beads[0])].tolist(),
        "beads_needed": int(cluster.n_beads),
        "cap": int(cluster.max_beads),
        "force_components": 2 * int(cluster.n_beads),
        "k_plus_2": k + 2,
        # The min |f|^2 load can leave some cluster beads unloaded: the nearest-first search
        # needs them in the cluster, the energy does not use them.
        "beads_carrying_force": int(
            np.count_nonzero(
                np.hypot(*cluster.bead_forces.T) > CARRYING * np.hypot(*cluster.net_force)
            )
        ),
        "beads": cluster.beads.tolist(),
        "bead_forces": cluster.bead_forces.tolist(),
        "net_force": cluster.net_force.tolist(),
        "radius": float(cluster.radius),
        "point_projection": float(cluster.point_projection),
        "projection": float(cluster.projection),
        "basis_error": float(cluster.basis_error),
        **info,
    }


def cluster_pull(
    networks: Sequence[ContactNetwork],
    pack_index: Sequence[int],
    responses: Mapping[str, tuple[Mapping[str, Any], Mapping[str, Any]]],
    *,
    settings: ResponseSettings,
    null_space: int,
    packs: int,
    height_step: float,
    require_cluster: bool,
    progress: Callable[[Mapping[str, Any]], None] | None = None,
) -> ClusterPullResult:
    """Fig. ClusterPull in memory (module docstring).

    Parameters
    ----------
    networks : sequence of ContactNetwork
        The packs of the isotropic point drawn from, in store order.
    pack_index : sequence of int
        Their pack indices.
    responses : mapping label -> (arrays, attrs)
        Isotropic floor responses (:func:`response_statistics`).
    settings : ResponseSettings
        The isotropic response settings (forcing candidates).
    null_space, packs, height_step, require_cluster
        The ``cluster_pull`` config (schema descriptions).
    progress : callable, optional
        ``progress(row)`` after each scanned cut.
    """
    for name, v in (("null_space", null_space), ("packs", packs)):
        if isinstance(v, bool) or not isinstance(v, int) or v < (0 if name == "null_space" else 1):
            raise ValueError(f"{name} must be an integer >= {int(name != 'null_space')}; got {v!r}")
    if not networks:
        raise IsostaticError("the ensemble holds no pack")
    rows = scan_floor_cuts(
        networks,
        pack_index,
        packs=packs,
        height_step=height_step,
        null_space=null_space,
        progress=progress,
    )
    chosen = choose_cut(rows, null_space)
    cut = floor_cut(networks[chosen["pack"]], chosen["height"])
    cluster, forces, info = pull_cluster(cut, settings, require_cluster=require_cluster)
    record = {
        "config": {
            "null_space": null_space,
            "packs": packs,
            "height_step": height_step,
            "require_cluster": require_cluster,
            "forcing_rule": settings.describe(),
        },
        "paper": PAPER,
        "scan": rows,
        "drawn": _drawn(chosen, cut, cluster, info),
        "acceptance_rule": ACCEPTANCE_RULE,
        "statistics": response_statistics(responses),
        "units": {
            "length": "mean bead diameter",
            "force": "per unit applied net force, f > 0 compressive",
            "projection": "|V^T F| / |F| of the unit point force, V orthonormal floppy modes",
        },
    }
    groups = projection_groups({label: arrays for label, (arrays, _) in responses.items()})
    return ClusterPullResult(cut, cluster, forces, chosen, groups, record)
