"""Effective bulk and shear moduli of packs with a floor and a ceiling (paper Sec. V.A, Eqn.
IndividualModuli), and the power-law fit K, G = A N^-B (Fig. ModulusDecay).

Procedure
---------
A doubly periodic pack is cut along ``y = h`` (:func:`~isostatic.boundaries.floor_cut`) and the
boundary beads are fixed (:func:`~isostatic.boundaries.hard_ceiling`): they are the floor and,
through the periodic y axis, the ceiling, a height ``Ly`` above it. Every bead crossed by the
horizontal line through the middle, ``y = h + Ly / 2``, gets the same force: in total ``F = 1``
split equally over the ``n_line`` beads (the moduli are independent of the scale of F), along
``-y`` (compression load) or ``+x`` (shear load). The min-norm contact forces
(:class:`~isostatic.forces.ForceSolver`) are those of a network of springs of unit stiffness
``k = 1`` (``f = M^T u``, energy ``E = |f|^2 / (2k)``). The stress is averaged over the region
``0 <= x < Lx``, ``h + Ly/2 + margin Ly <= y < h + Ly/2 + (margin + region_height) Ly`` (defaults
0.1 and 0.3: the paper's L x 3L/10 between the line and the ceiling, excluding L/10 at each side).

Derivation (2-D linear elasticity, compression-positive stress)
-----------------------------------------------------------------
*Compression load.* Pushing the middle line down by delta strains the lower half by
``-2 delta / Ly`` and the upper half by ``+2 delta / Ly`` along y, with no lateral strain (the
periodic width is fixed): uniaxial strain ``eps_yy = e``, ``eps_xx = 0`` in both halves, so that
``sigma_yy = (K + G) e``, ``sigma_xx = (K - G) e`` and ``sigma_xx / sigma_yy = (K - G)/(K + G)``,
the 2-D Poisson ratio ``nu``. The elastic energy of the whole pack (area ``A = Lx Ly``, floor to
ceiling) is ``A sigma_yy^2 / (2 (K + G))``; equating it to ``|f|^2 / (2k)`` gives
``K + G = k A sigma_yy^2 / |f|^2`` and hence the paper's Eqn. IndividualModuli

    K = (k/2) A sigma_yy^2 / |f|^2 (1 + sigma_xx / sigma_yy),
    G = (k/2) A sigma_yy^2 / |f|^2 (1 - sigma_xx / sigma_yy),    nu = sigma_xx / sigma_yy,

with the paper's ``L^2`` the area ``A`` of the whole L x L pack.

*Shear load.* A force along x on the middle line shears both halves uniformly in opposite
senses (simple shear between the fixed floor and ceiling), ``sigma_xy = G gamma``; the energy is
``A sigma_xy^2 / (2 G)``, so ``G_shear = k A sigma_xy^2 / |f|^2``.

For a perfect triangular spring lattice (bond length 1) both loads give affine strains, every
horizontal bond stays unstretched, and the procedure returns the closed forms ``K = sqrt(3)/2``,
``G = G_shear = sqrt(3)/4``, ``nu = 1/3`` (per unit spring constant) up to round-off with the
default ``"segment"`` stress weighting (tests/test_moduli.py). The ``"point"`` weighting (a
contact counts when its contact point is in the region) discretises the region by rows of
contact points and is off by O(row spacing / region height) on lattices.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .boundaries import floor_cut, hard_ceiling, straight_floor_beads
from .errors import IsostaticError
from .forces import ForceSolver
from .joblog import job_logger
from .jsonfile import write_json_atomic
from .network import ContactNetwork
from .stress import region_average_stress

__all__ = [
    "PAPER_EXPONENTS",
    "Moduli",
    "PowerLawFit",
    "effective_moduli",
    "ensemble_moduli",
    "fit_power_law",
    "moduli_loads",
    "run_moduli_fit_job",
    "run_moduli_job",
    "with_floor_and_ceiling",
]

PAPER_EXPONENTS = {
    "K": {"B": 0.21, "B_err": 0.01},
    "G": {"B": 0.85, "B_err": 0.07},
    "nu_at_N500": 0.9,
    "source": "paper Sec. V.A, Fig. ModulusDecay (bidisperse alpha = 1.4)",
}
"""The paper's fitted exponents of K, G = A N^-B and its Poisson ratio at N = 500."""


def with_floor_and_ceiling(network: ContactNetwork, *, floor_height: float = 0.0) -> ContactNetwork:
    """The network with a floor and a hard ceiling, as the moduli procedure needs it.

    A doubly periodic network without boundary is cut at ``floor_height`` and its boundary beads
    fixed; a floor-cut network gets its ceiling; a ``"floor+ceiling"`` network is returned as is.
    """
    boundary = network.info.get("boundary")
    if boundary == "floor+ceiling":
        if "floor_height" not in network.info:
            raise ValueError(
                "the moduli procedure needs a floor-cut network (info['floor_height'] missing); "
                "sequential packs with a ceiling are not supported"
            )
        return network
    if boundary == "floor":
        return hard_ceiling(network)
    if boundary is None:
        return hard_ceiling(floor_cut(network, floor_height))
    raise ValueError(f"unsupported boundary info['boundary']={boundary!r}")


def moduli_loads(
    network: ContactNetwork, *, line_height: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The two loads of the moduli procedure on a floor-cut network.

    Parameters
    ----------
    network : ContactNetwork
        A floor-cut network (``info["floor_height"]``), usually with its ceiling.
    line_height : float, optional
        Height of the loaded line (mean diameters); default ``floor_height + Ly / 2``.

    Returns
    -------
    loads : ndarray, shape (2, N, 2)
        ``loads[0]``: ``-1 / n_line`` along y on each line bead (total force 1, downward);
        ``loads[1]``: ``+1 / n_line`` along x on each line bead (total force 1). Units of the
        applied force.
    beads : ndarray, shape (n_line,), int64
        The beads crossed by the line.

    Raises
    ------
    ValueError
        When the line crosses no bead or crosses a fixed bead.
    """
    if line_height is None:
        if "floor_height" not in network.info or network.box is None:
            raise ValueError(
                "line_height is required for a network without info['floor_height'] and a box"
            )
        line_height = float(network.info["floor_height"]) + 0.5 * network.box[1]
    beads = straight_floor_beads(network, line_height)
    if beads.size == 0:
        raise ValueError(f"the line y = line_height = {line_height!r} crosses no bead")
    if np.any(network.fixed[beads]):
        raise ValueError(
            f"the line y = line_height = {line_height!r} crosses fixed beads "
            f"{np.flatnonzero(network.fixed[beads]).tolist()[:10]}; its force would be absorbed"
        )
    loads = np.zeros((2, network.n_beads, 2))
    loads[0, beads, 1] = -1.0 / beads.size
    loads[1, beads, 0] = 1.0 / beads.size
    return loads, beads


@dataclasses.dataclass(frozen=True)
class Moduli:
    """Effective moduli of one pack (per unit spring constant; 2-D, force per length).

    Attributes
    ----------
    K, G : float
        Bulk and shear moduli from the compression load (Eqn. IndividualModuli).
    nu : float
        2-D Poisson ratio ``sigma_xx / sigma_yy`` of the compression load.
    G_shear : float
        Shear modulus from the shear load, ``A sigma_xy^2 / |f|^2``.
    sigma : ndarray, shape (2, 2, 2)
        Region-averaged stress of the compression (0) and shear (1) loads, compression-positive,
        per unit total applied force.
    f2 : ndarray, shape (2,)
        ``|f|^2`` of the two min-norm solutions.
    L : (float, float)
        Box (Lx, Ly); the energy area is ``A = Lx Ly``.
    n_line_beads : int
    n_beads, n_contacts : int
    region : (float, float, float, float)
        Averaging region (x0, x1, y0, y1) in the cut frame.
    residual : ndarray, shape (2,)
        Relative force-balance residuals of the two solves.
    method : str
        Force-solver method used.
    status : str
        ``"ok"`` or ``"failed"`` (then every modulus is NaN).
    reason : str
        Why it failed ("" when ok).
    """

    K: float
    G: float
    nu: float
    G_shear: float
    sigma: np.ndarray
    f2: np.ndarray
    L: tuple[float, float]
    n_line_beads: int
    n_beads: int
    n_contacts: int
    region: tuple[float, float, float, float]
    residual: np.ndarray
    method: str
    status: str
    reason: str = ""

    def scalars(self) -> dict:
        """JSON-ready scalars (NaN as None)."""

        def clean(v):
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "K": clean(self.K),
            "G": clean(self.G),
            "nu": clean(self.nu),
            "G_shear": clean(self.G_shear),
            "sigma_compression": [[clean(v) for v in row] for row in self.sigma[0]],
            "sigma_shear": [[clean(v) for v in row] for row in self.sigma[1]],
            "f2": [clean(v) for v in self.f2],
            "L": [float(self.L[0]), float(self.L[1])],
            "n_line_beads": int(self.n_line_beads),
            "n_beads": int(self.n_beads),
            "n_contacts": int(self.n_contacts),
            "residual": [clean(v) for v in self.residual],
            "method": self.method,
            "status": self.status,
            "reason": self.reason,
        }


def _check_fraction(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number in (0, 1); got {name}={value!r}") from exc
    if not (math.isfinite(v) and 0 <= v < 1):
        raise ValueError(f"{name} must be a number in [0, 1); got {name}={value!r}")
    return v


def effective_moduli(
    network: ContactNetwork,
    *,
    margin: float = 0.1,
    region_height: float = 0.3,
    method: str = "auto",
    weighting: str = "segment",
    floor_height: float = 0.0,
) -> Moduli:
    """K, G, nu and G_shear of one pack by the paper's Sec. V.A procedure (module docstring).

    Parameters
    ----------
    network : ContactNetwork
        Doubly periodic (cut at ``floor_height`` and given a ceiling here), floor-cut, or
        floor-cut with its ceiling.
    margin : float
        Gap between the loaded line and the averaging region, fraction of Ly (default 0.1).
    region_height : float
        Height of the averaging region, fraction of Ly (default 0.3); the region must end below
        the ceiling: ``0.5 + margin + region_height <= 1``.
    method : str
        :class:`~isostatic.forces.ForceSolver` method.
    weighting : {"segment", "point"}
        :func:`~isostatic.stress.region_average_stress` weighting; ``"segment"`` (default) is
        exact for the region integral (module docstring).
    floor_height : float
        Cutting height for a network without boundary (mean diameters).

    Returns
    -------
    Moduli
        ``status="failed"`` with the reason (and NaN moduli) when the force problem has no
        verified solution (inconsistent load, residual above its bound, undecidable rank).
        Bad parameters raise ValueError instead.
    """
    margin = _check_fraction("margin", margin)
    region_height = _check_fraction("region_height", region_height)
    if region_height <= 0:
        raise ValueError(f"region_height must be positive; got region_height={region_height!r}")
    if 0.5 + margin + region_height > 1.0 + 1e-12:
        raise ValueError(
            f"the averaging region (margin={margin!r}, region_height={region_height!r}) reaches "
            "beyond the ceiling: need 0.5 + margin + region_height <= 1"
        )
    net = with_floor_and_ceiling(network, floor_height=floor_height)
    lx, ly = net.box
    h = float(net.info["floor_height"])
    line = h + 0.5 * ly
    loads, beads = moduli_loads(net, line_height=line)
    region = (0.0, lx, line + margin * ly, line + (margin + region_height) * ly)
    nan2 = np.full(2, np.nan)
    base = dict(
        L=(lx, ly),
        n_line_beads=int(beads.size),
        n_beads=net.n_beads,
        n_contacts=net.n_contacts,
        region=region,
    )
    try:
        solver = ForceSolver(net, method=method)
        sol = solver.solve(loads)
    except (IsostaticError, RuntimeError, np.linalg.LinAlgError) as exc:
        return Moduli(
            K=np.nan,
            G=np.nan,
            nu=np.nan,
            G_shear=np.nan,
            sigma=np.full((2, 2, 2), np.nan),
            f2=nan2,
            residual=nan2,
            method=method,
            status="failed",
            reason=f"{type(exc).__name__}: {exc}",
            **base,
        )
    f = sol.forces  # (2, n)
    sigma = region_average_stress(net, f, region, weighting=weighting)  # (2, 2, 2)
    f2 = np.sum(f * f, axis=1)
    area = lx * ly
    s_xx, s_yy = sigma[0, 0, 0], sigma[0, 1, 1]
    s_xy = sigma[1, 0, 1]
    status, reason = "ok", ""
    if not (f2[0] > 0 and s_yy != 0 and f2[1] > 0):
        status, reason = "failed", "zero stress or zero forces in the averaging region"
    ratio = s_xx / s_yy if s_yy != 0 else np.nan
    scale = 0.5 * area * s_yy**2 / f2[0] if f2[0] > 0 else np.nan
    k_mod = scale * (1.0 + ratio)
    g_mod = scale * (1.0 - ratio)
    g_shear = area * s_xy**2 / f2[1] if f2[1] > 0 else np.nan
    if status != "ok":
        k_mod = g_mod = ratio = g_shear = np.nan
    return Moduli(
        K=float(k_mod),
        G=float(g_mod),
        nu=float(ratio),
        G_shear=float(g_shear),
        sigma=np.asarray(sigma),
        f2=f2,
        residual=np.asarray(sol.residual, dtype=np.float64),
        method=sol.method,
        status=status,
        reason=reason,
        **base,
    )


# ---------------------------------------------------------------------------------- fitting
@dataclasses.dataclass(frozen=True)
class PowerLawFit:
    """Fit of ``value = A N^-B`` to per-size means.

    Attributes
    ----------
    A, B : float
        Least-squares fit of ``log mean(value)`` against ``log N`` (weighted by the standard
        error of the log mean when every size has >= 2 packs, else unweighted).
    A_err, B_err : float
        Standard deviations of A and B over bootstrap resamples of the packs within each size.
    chi2_dof : float
        Chi-square per degree of freedom of the weighted fit (NaN when unweighted or with fewer
        than 3 sizes).
    r2 : float
        Coefficient of determination of the fit on log-log axes.
    sizes : ndarray (S,)
        Distinct N used, ascending.
    counts : ndarray (S,)
        Packs used at each size (finite values).
    means, sems : ndarray (S,)
        Per-size mean and standard error of the mean (NaN for a single pack).
    n_excluded : int
        Non-finite values (failed packs) left out.
    n_bootstrap : int
        Bootstrap resamples drawn.
    n_bootstrap_rejected : int
        Resamples left out because a per-size mean was not positive (no logarithm).
    weighted : bool
    """

    A: float
    B: float
    A_err: float
    B_err: float
    chi2_dof: float
    r2: float
    sizes: np.ndarray
    counts: np.ndarray
    means: np.ndarray
    sems: np.ndarray
    n_excluded: int
    n_bootstrap: int
    n_bootstrap_rejected: int
    weighted: bool

    def as_dict(self) -> dict:
        def clean(v):
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "A": clean(self.A),
            "B": clean(self.B),
            "A_err": clean(self.A_err),
            "B_err": clean(self.B_err),
            "chi2_dof": clean(self.chi2_dof),
            "r2": clean(self.r2),
            "sizes": [int(s) for s in self.sizes],
            "counts": [int(c) for c in self.counts],
            "means": [clean(v) for v in self.means],
            "sems": [clean(v) for v in self.sems],
            "n_excluded": int(self.n_excluded),
            "n_bootstrap": int(self.n_bootstrap),
            "n_bootstrap_rejected": int(self.n_bootstrap_rejected),
            "weighted": bool(self.weighted),
        }


def _line_fit(x: np.ndarray, y: np.ndarray, w: np.ndarray | None) -> tuple[float, float]:
    """Intercept and slope of a (weighted) straight-line fit."""
    if w is None:
        w = np.ones_like(x)
    sw = w.sum()
    xm, ym = (w * x).sum() / sw, (w * y).sum() / sw
    slope = (w * (x - xm) * (y - ym)).sum() / (w * (x - xm) ** 2).sum()
    return float(ym - slope * xm), float(slope)


def fit_power_law(
    n_beads: Sequence[float],
    values: Sequence[float],
    *,
    n_bootstrap: int = 1000,
    seed: int = 0,
) -> PowerLawFit:
    """Fit ``value = A N^-B`` with bootstrap uncertainties over packs within each size.

    Parameters
    ----------
    n_beads : array-like, shape (P,)
        Size of each pack (the paper's N).
    values : array-like, shape (P,)
        The quantity of each pack (e.g. K); non-finite entries (failed packs) are excluded and
        counted.
    n_bootstrap : int
        Resamples (>= 10): packs are drawn with replacement within each size, the per-size means
        recomputed and the fit repeated.
    seed : int
        Seed of the bootstrap generator.

    Returns
    -------
    PowerLawFit

    Raises
    ------
    ValueError
        Fewer than two sizes, a non-positive per-size mean (no power law on log axes), or bad
        parameters.
    """
    n = np.asarray(n_beads, dtype=np.float64).ravel()
    v = np.asarray(values, dtype=np.float64).ravel()
    if n.shape != v.shape:
        raise ValueError(f"n_beads and values must have the same length; got {n.size}, {v.size}")
    if int(n_bootstrap) != n_bootstrap or n_bootstrap < 10:
        raise ValueError(f"n_bootstrap must be an integer >= 10; got n_bootstrap={n_bootstrap!r}")
    if not np.all(np.isfinite(n) & (n > 0)):
        raise ValueError("n_beads must be finite and positive")
    good = np.isfinite(v)
    n_excluded = int(np.count_nonzero(~good))
    n, v = n[good], v[good]
    sizes = np.unique(n)
    if sizes.size < 2:
        raise ValueError(f"need at least two sizes with finite values; got sizes {sizes.tolist()}")
    groups = [v[n == s] for s in sizes]
    counts = np.array([g.size for g in groups])
    means = np.array([g.mean() for g in groups])
    sems = np.array([g.std(ddof=1) / math.sqrt(g.size) if g.size > 1 else np.nan for g in groups])
    if np.any(means <= 0):
        raise ValueError(
            f"per-size means must be positive for a power-law fit; got {means.tolist()} at "
            f"sizes {sizes.tolist()}"
        )
    x = np.log(sizes)
    y = np.log(means)
    weighted = bool(np.all(counts > 1) and np.all(sems > 0))
    w = 1.0 / (sems / means) ** 2 if weighted else None
    intercept, slope = _line_fit(x, y, w)
    pred = intercept + slope * x
    ss_res = float(((y - pred) ** 2).sum())
    ss_tot = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else np.nan
    dof = sizes.size - 2
    chi2_dof = float((w * (y - pred) ** 2).sum() / dof) if weighted and dof > 0 else np.nan
    rng = np.random.Generator(np.random.PCG64(seed))
    boot = []
    for _ in range(int(n_bootstrap)):
        bm = np.array([rng.choice(g, size=g.size, replace=True).mean() for g in groups])
        if np.any(bm <= 0):
            continue
        bi, bs = _line_fit(x, np.log(bm), w)
        boot.append((math.exp(bi), -bs))
    boot = np.array(boot).reshape(-1, 2)
    a_err, b_err = boot.std(axis=0, ddof=1) if boot.shape[0] > 1 else (np.nan, np.nan)
    return PowerLawFit(
        A=math.exp(intercept),
        B=-slope,
        A_err=float(a_err),
        B_err=float(b_err),
        chi2_dof=chi2_dof,
        r2=float(r2),
        sizes=sizes,
        counts=counts,
        means=means,
        sems=sems,
        n_excluded=n_excluded,
        n_bootstrap=int(n_bootstrap),
        n_bootstrap_rejected=int(n_bootstrap) - int(boot.shape[0]),
        weighted=weighted,
    )


# ---------------------------------------------------------------------------------- workflow
def ensemble_moduli(
    networks: Sequence[ContactNetwork], *, margin: float = 0.1, method: str = "auto"
) -> list[dict]:
    """Per-pack moduli records (JSON-ready) of an ensemble of doubly periodic packs.

    Each record holds the pack's position in the list (``pack``), its ``info["pack_index"]``
    when present, the number of beads and contacts, and :meth:`Moduli.scalars`. A pack whose
    procedure fails (or raises a package error) is kept with ``status="failed"`` and the reason.
    """
    region_height = 0.5 - 2.0 * _check_fraction("margin", margin)
    if region_height <= 0:
        raise ValueError(f"margin must be below 0.25; got margin={margin!r}")
    records = []
    for p, net in enumerate(networks):
        start = time.perf_counter()
        try:
            m = effective_moduli(net, margin=margin, region_height=region_height, method=method)
            rec = m.scalars()
        except (IsostaticError, ValueError) as exc:  # parameters were checked above
            rec = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
            for key in ("K", "G", "nu", "G_shear"):
                rec[key] = None
        rec["pack"] = p
        if "pack_index" in net.info:
            rec["pack_index"] = int(net.info["pack_index"])
        rec["n_beads"] = net.n_beads
        rec["seconds"] = round(time.perf_counter() - start, 6)
        records.append(rec)
    return records


def run_moduli_job(
    store_path: str | os.PathLike,
    output_path: str | os.PathLike,
    *,
    point_id: str,
    parameters: dict,
    margin: float = 0.1,
    log_path: str | os.PathLike | None = None,
) -> dict:
    """Moduli of every pack of an isotropic ensemble store, written as one JSON file.

    The JSON holds ``point_id``, ``parameters`` (of the sweep point: ``n_beads`` requested,
    ``alpha``), ``margin`` and ``region_height`` (fractions of Ly), ``packs`` (per-pack records of
    :func:`ensemble_moduli`: K, G, nu, G_shear per unit spring constant, status, reason, ...),
    ``n_ok``, ``n_failed``, ``build_failures`` (packs the builder could not make, from the
    store's attributes) and the package version. Written atomically.
    """
    from . import __version__
    from .store import read_attrs, read_ensemble

    with job_logger(log_path, mode="w") as logger:
        start = time.perf_counter()
        networks = read_ensemble(store_path)
        attrs = read_attrs(store_path)
        logger.info("%s: %d packs from %s", point_id, len(networks), store_path)
        records = ensemble_moduli(networks, margin=margin)
        for rec in records:
            logger.info(
                "pack %d: status=%s K=%s G=%s nu=%s G_shear=%s %s",
                rec["pack"],
                rec["status"],
                rec["K"],
                rec["G"],
                rec["nu"],
                rec["G_shear"],
                rec.get("reason", ""),
            )
        n_ok = sum(r["status"] == "ok" for r in records)
        out = {
            "point_id": point_id,
            "parameters": dict(parameters),
            "margin": float(margin),
            "region_height": 0.5 - 2.0 * float(margin),
            "units": "moduli per unit spring constant k = 1 (2-D: force per length)",
            "procedure": (
                "isostatic.moduli.effective_moduli (paper Sec. V.A, Eqn. IndividualModuli)"
            ),
            "packs": records,
            "n_ok": int(n_ok),
            "n_failed": len(records) - int(n_ok),
            "build_failures": attrs.get("failures", []),
            "package_version": __version__,
            "seconds": round(time.perf_counter() - start, 3),
        }
        write_json_atomic(output_path, out, indent=1, allow_nan=False)
        logger.info("wrote %s (%d ok, %d failed)", output_path, n_ok, len(records) - n_ok)
        return out


def _collect(point_files: Sequence[str | os.PathLike]) -> dict[str, np.ndarray]:
    sizes, vals = [], {k: [] for k in ("K", "G", "nu", "G_shear")}
    for path in point_files:
        with open(path) as fh:
            data = json.load(fh)
        n_req = int(data["parameters"]["n_beads"])
        for rec in data["packs"]:
            if rec["status"] != "ok":
                continue
            sizes.append(n_req)
            for k in vals:
                vals[k].append(np.nan if rec[k] is None else float(rec[k]))
    out = {k: np.array(v, dtype=np.float64) for k, v in vals.items()}
    out["n_beads"] = np.array(sizes, dtype=np.float64)
    return out


def run_moduli_fit_job(
    point_files: Sequence[str | os.PathLike],
    output_path: str | os.PathLike,
    figure_path: str | os.PathLike,
    *,
    n_bootstrap: int = 1000,
    seed: int = 0,
    log_path: str | os.PathLike | None = None,
) -> dict:
    """Fit K, G (and G_shear) = A N^-B over the per-point moduli files; JSON and a PNG figure.

    N is the sweep point's requested bead count (the paper's N; rattlers removed by the builder
    are not subtracted). Only packs with ``status == "ok"`` enter. A quantity whose fit is
    impossible (fewer than two sizes, a non-positive mean) gets ``status="failed"`` and the
    reason instead of A and B. The JSON also holds the paper's values (:data:`PAPER_EXPONENTS`)
    and the mean Poisson ratio per size.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with job_logger(log_path, mode="w") as logger:
        data = _collect(point_files)
        fits: dict[str, dict] = {}
        for key in ("K", "G", "G_shear"):
            try:
                fit = fit_power_law(data["n_beads"], data[key], n_bootstrap=n_bootstrap, seed=seed)
                fits[key] = {"status": "ok", **fit.as_dict()}
            except ValueError as exc:
                fits[key] = {"status": "failed", "reason": str(exc)}
            logger.info("%s: %s", key, fits[key])
        sizes = np.unique(data["n_beads"])
        nu = []
        for s in sizes:
            v = data["nu"][(data["n_beads"] == s) & np.isfinite(data["nu"])]
            nu.append(
                {
                    "n_beads": int(s),
                    "count": int(v.size),
                    "mean": float(v.mean()) if v.size else None,
                    "sem": float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else None,
                }
            )
        out = {
            "model": "value = A * N**-B, least squares on log(mean) vs log(N)",
            "fits": fits,
            "poisson_ratio": nu,
            "paper": PAPER_EXPONENTS,
            "inputs": [str(p) for p in point_files],
            "n_bootstrap": int(n_bootstrap),
            "seed": int(seed),
        }

        fig, ax = plt.subplots(figsize=(5.5, 4.2), dpi=120)
        styles = {
            "K": ("C0", "o", "K"),
            "G": ("C3", "s", "G (Eqn. IndividualModuli)"),
            "G_shear": ("C2", "^", "G (shear forcing)"),
        }
        for key, (color, marker, label) in styles.items():
            means, sems, xs = [], [], []
            for s in sizes:
                v = data[key][(data["n_beads"] == s) & np.isfinite(data[key])]
                if v.size == 0 or v.mean() <= 0:
                    continue
                xs.append(s)
                means.append(v.mean())
                sems.append(v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else 0.0)
            if xs:
                ax.errorbar(xs, means, yerr=sems, fmt=marker, color=color, capsize=3, label=label)
            f = fits[key]
            if f["status"] == "ok":
                grid = np.geomspace(sizes.min(), sizes.max(), 50)
                ax.plot(
                    grid,
                    f["A"] * grid ** -f["B"],
                    "--",
                    color=color,
                    label=f"{key} fit: B = {f['B']:.2f} ± {f['B_err'] or float('nan'):.2f}",
                )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("number of beads N")
        ax.set_ylabel("modulus / spring constant k")
        paper = PAPER_EXPONENTS
        counts = [int(np.count_nonzero(data["n_beads"] == s)) for s in sizes]
        ax.set_title(
            f"paper: B_K = {paper['K']['B']} ± {paper['K']['B_err']}, "
            f"B_G = {paper['G']['B']} ± {paper['G']['B_err']}\n"
            f"packs per size: {', '.join(map(str, counts))} (mean ± s.e.m.)",
            fontsize=9,
        )
        ax.legend(fontsize=7)
        fig.tight_layout()
        figure_path = Path(figure_path)
        figure_path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(
            prefix=f".{figure_path.name}.", suffix=".png", dir=figure_path.parent
        )
        os.close(fd)
        try:
            fig.savefig(tmp, format="png")
            os.replace(tmp, figure_path)
        finally:
            plt.close(fig)
            if os.path.exists(tmp):
                os.unlink(tmp)
        write_json_atomic(output_path, out, indent=1, allow_nan=False)
        logger.info("wrote %s and %s", output_path, figure_path)
        return out
