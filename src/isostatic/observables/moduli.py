"""Effective bulk and shear moduli of packs with a floor and a ceiling (paper Sec. V.A, Eqn.
IndividualModuli), and the power-law fit K, G = A N^-B (Fig. ModulusDecay).

Procedure
---------
A doubly periodic pack is cut along ``y = h`` (:func:`~isostatic.floors.cuts.floor_cut`) and the
boundary beads are fixed (:func:`~isostatic.floors.cuts.hard_ceiling`): they are the floor and,
through the periodic y axis, the ceiling, a height ``Ly`` above it. Every bead crossed by the
horizontal line through the middle, ``y = h + Ly / 2``, gets the same force: in total ``F = 1``
split equally over the ``n_line`` beads (the moduli are independent of the scale of F), along
``-y`` (compression load) or ``+x`` (shear load). The min-norm contact forces
(:class:`~isostatic.mechanics.solvers.ForceSolver`) are those of a network of springs of unit
stiffness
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
import math
import time
from collections.abc import Sequence

import numpy as np

from isostatic.errors import InvalidArgumentError, IsostaticError
from isostatic.floors.cuts import straight_floor_beads, with_floor_and_ceiling
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork
from isostatic.observables.stress import region_average_stress

__all__ = ["PAPER_EXPONENTS", "Moduli", "effective_moduli", "ensemble_moduli", "moduli_loads"]


PAPER_EXPONENTS = {
    "K": {"B": 0.21, "B_err": 0.01},
    "G": {"B": 0.85, "B_err": 0.07},
    "nu_at_N500": 0.9,
    "source": "paper Sec. V.A, Fig. ModulusDecay (bidisperse alpha = 1.4)",
}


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
            raise InvalidArgumentError(
                "line_height is required for a network without info['floor_height'] and a box"
            )
        line_height = float(network.info["floor_height"]) + 0.5 * network.box[1]
    beads = straight_floor_beads(network, line_height)
    if beads.size == 0:
        raise InvalidArgumentError(f"the line y = line_height = {line_height!r} crosses no bead")
    if np.any(network.fixed[beads]):
        raise InvalidArgumentError(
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
        raise InvalidArgumentError(
            f"{name} must be a number in (0, 1); got {name}={value!r}"
        ) from exc
    if not (math.isfinite(v) and 0 <= v < 1):
        raise InvalidArgumentError(f"{name} must be a number in [0, 1); got {name}={value!r}")
    return v


def _checked_region(margin, region_height) -> tuple[float, float]:
    """Validated ``margin`` and ``region_height`` of :func:`effective_moduli`."""
    margin = _check_fraction("margin", margin)
    region_height = _check_fraction("region_height", region_height)
    if region_height <= 0:
        raise InvalidArgumentError(
            f"region_height must be positive; got region_height={region_height!r}"
        )
    if 0.5 + margin + region_height > 1.0 + 1e-12:
        raise InvalidArgumentError(
            f"the averaging region (margin={margin!r}, region_height={region_height!r}) reaches "
            "beyond the ceiling: need 0.5 + margin + region_height <= 1"
        )
    return margin, region_height


def _failed(reason: str, method: str, base: dict) -> Moduli:
    """A ``status="failed"`` :class:`Moduli` with NaN moduli and the reason."""
    nan2 = np.full(2, np.nan)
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
        reason=reason,
        **base,
    )


def _moduli_from_stress(sigma, sol, area: float, base: dict) -> Moduli:
    """K, G, nu and G_shear from the region stresses of the two loads (module docstring)."""
    f = sol.forces  # (2, n)
    f2 = np.sum(f * f, axis=1)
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
        :class:`~isostatic.mechanics.solvers.ForceSolver` method.
    weighting : {"segment", "point"}
        :func:`~isostatic.observables.stress.region_average_stress` weighting; ``"segment"``
        (default) is
        exact for the region integral (module docstring).
    floor_height : float
        Cutting height for a network without boundary (mean diameters).

    Returns
    -------
    Moduli
        ``status="failed"`` with the reason (and NaN moduli) when the force problem has no
        verified solution (inconsistent load, residual above its bound, undecidable rank).
        Bad parameters raise InvalidArgumentError (a ValueError) instead.
    """
    margin, region_height = _checked_region(margin, region_height)
    net = with_floor_and_ceiling(network, floor_height=floor_height)
    lx, ly = net.box
    h = float(net.info["floor_height"])
    line = h + 0.5 * ly
    loads, beads = moduli_loads(net, line_height=line)
    region = (0.0, lx, line + margin * ly, line + (margin + region_height) * ly)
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
        return _failed(f"{type(exc).__name__}: {exc}", method, base)
    sigma = region_average_stress(net, sol.forces, region, weighting=weighting)  # (2, 2, 2)
    return _moduli_from_stress(sigma, sol, lx * ly, base)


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
        raise InvalidArgumentError(f"margin must be below 0.25; got margin={margin!r}")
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
