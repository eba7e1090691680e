"""The plausible readings of the paper's ``<theta>`` and of "about 15 % of small beads carry force".

The paper (Sec. VI) compares phi with "the PDF for the downward propagation from the large beads
only", and says "typically about 80 % of the large beads in a pack experience some nonzero contact
force, only about 15 % of the small beads do", without the exact rule. Its text admits several
readings; :func:`contact_angle_readings` measures each on the same packs and point loads, with a
bootstrap over packs, so that a table can say which (if any) gives the paper's column.

Angle readings (degrees, folded on [0, 90] from the vertical):

``all_contacts``
    Every contact between free beads (the plain ``<theta>``).
``large_downward``
    Contacts going down from a large bead (the package's rule, ``mean_downward_angle``).
``large_downward_with_floor``
    The same, counting contacts with the floor beads.
``force_weighted``
    Every contact weighted by ``sum |f|`` over the pack's point loads.
``force_carrying``
    Contacts that carry ``|f| > force_tol`` under at least one point load.
``force_carrying_large_downward``
    Contacts going down from a large bead that carry force under at least one point load.

Fraction readings (of small / of large free beads with a contact force above ``force_tol``):

``per_load``
    Under one point load, averaged over the loads (most beads lie outside the load's cone).
``any_load``
    Under at least one of the pack's point loads.
``uniform_top_load``
    Under a unit downward force on every top-surface bead at once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from isostatic.floors.cuts import top_surface_beads
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork
from isostatic.observables.angles import contact_angles, large_beads, mean_downward_angle
from isostatic.resampling import BootstrapEstimate, bootstrap
from isostatic.seeding import derive_rng

__all__ = [
    "ANGLE_READINGS",
    "FRACTION_READINGS",
    "AngleReadings",
    "contact_angle_readings",
    "pack_readings",
    "readings_against_paper",
    "readings_of_responses",
    "readings_over_packs",
]

ANGLE_READINGS = (
    "all_contacts",
    "large_downward",
    "large_downward_with_floor",
    "force_weighted",
    "force_carrying",
    "force_carrying_large_downward",
)
FRACTION_READINGS = ("per_load", "any_load", "uniform_top_load")


@dataclass(frozen=True)
class AngleReadings:
    """Every reading of ``<theta>`` and of the force-carrying fractions, over packs.

    Attributes
    ----------
    angles : mapping of str to BootstrapEstimate
        Degrees; the per-pack values averaged over packs (packs weighted equally).
    small_fraction, large_fraction : mapping of str to BootstrapEstimate
        Fractions of small and of large free beads carrying force, per reading.
    force_tol : float
        Threshold on |f| per unit applied force.
    n_packs : int
    """

    angles: dict
    small_fraction: dict
    large_fraction: dict
    force_tol: float
    n_packs: int


def _folded_mean(theta: np.ndarray, weights: np.ndarray | None = None) -> float:
    if theta.size == 0 or (weights is not None and not np.any(weights > 0)):
        return float("nan")
    return float(np.degrees(np.average(theta, weights=weights)))


def _large_downward_carrying(net: ContactNetwork, carrying: np.ndarray) -> float:
    """Mean angle with the downward vertical of force-carrying contacts below large beads."""
    d = net.contact_vectors()  # from contacts[:, 0] to contacts[:, 1]
    large = large_beads(net)
    i, j = net.contacts[:, 0], net.contacts[:, 1]
    # The upper end of each contact is the bead the contact goes down from.
    upper = np.where(d[:, 1] < 0, i, j)
    keep = carrying & large[upper] & ~net.fixed[upper]
    angle = np.arctan2(np.abs(d[:, 0]), np.abs(d[:, 1]))
    return _folded_mean(angle[keep])


def _bead_fractions(net: ContactNetwork, forces: np.ndarray, tol: float) -> np.ndarray:
    """(2,) fractions of small and large free beads touched by a contact with |f| > tol."""
    touched = np.zeros(net.n_beads, dtype=bool)
    hot = np.abs(forces) > tol
    touched[net.contacts[hot, 0]] = True
    touched[net.contacts[hot, 1]] = True
    large = large_beads(net)
    free = ~net.fixed
    classes = (free & ~large, free & large)
    return np.array([touched[c].mean() if c.any() else np.nan for c in classes])


def pack_readings(
    net: ContactNetwork, forces: np.ndarray, top_forces: np.ndarray, tol: float
) -> tuple[dict, np.ndarray]:
    """One pack's angle readings and force-carrying fractions from its solved loads.

    Parameters
    ----------
    net : ContactNetwork
    forces : ndarray, shape (L, n_contacts)
        Contact forces of the pack's L unit point loads (per unit applied force).
    top_forces : ndarray, shape (n_contacts,)
        Contact forces of the uniform top load (a unit downward force on every top-surface bead).
    tol : float
        A contact carries force when ``|f| > tol``.

    Returns
    -------
    angles : dict of str to float
        Degrees, per :data:`ANGLE_READINGS`.
    fractions : ndarray, shape (3, 2)
        Small and large free beads carrying force, per :data:`FRACTION_READINGS`.
    """
    f = np.atleast_2d(np.asarray(forces, dtype=np.float64))
    free_contact = ~net.fixed[net.contacts].any(axis=1)
    theta = contact_angles(net)
    carrying = (np.abs(f) > tol).any(axis=0)
    weight = np.abs(f).sum(axis=0)
    # Equal radii (lattices): no bead is large and the large-bead readings do not exist.
    has_large = bool(np.any(large_beads(net) & ~net.fixed))
    nan = float("nan")
    angles = {
        "all_contacts": _folded_mean(theta[free_contact]),
        "large_downward": mean_downward_angle(net, beads="large").mean if has_large else nan,
        "large_downward_with_floor": (
            mean_downward_angle(net, beads="large", include_fixed=True).mean if has_large else nan
        ),
        "force_weighted": _folded_mean(theta, weight),
        "force_carrying": _folded_mean(theta[carrying]),
        "force_carrying_large_downward": _large_downward_carrying(net, carrying),
    }
    per_load = np.array([_bead_fractions(net, row, tol) for row in f]).mean(axis=0)
    fractions = np.stack(
        [
            per_load,
            _bead_fractions(net, carrying.astype(np.float64), 0.5),
            _bead_fractions(net, np.asarray(top_forces, dtype=np.float64), tol),
        ]
    )
    return angles, fractions


def _pack_readings(net, beads, tol) -> tuple[dict, np.ndarray]:
    """One pack's readings, solving its point loads and its uniform top load."""
    solver = ForceSolver(net)
    loads = np.zeros((beads.size, net.n_beads, 2))
    loads[np.arange(beads.size), beads, 1] = -1.0
    top = np.zeros((net.n_beads, 2))
    top[top_surface_beads(net), 1] = -1.0
    return pack_readings(net, solver.solve(loads).forces, solver.solve(top).forces, tol)


def readings_over_packs(
    per_pack: Sequence[tuple[dict, np.ndarray]],
    *,
    rng: np.random.Generator,
    force_tol: float,
    n_resamples: int = 200,
) -> AngleReadings:
    """:class:`AngleReadings` from every pack's :func:`pack_readings`, bootstrapped over packs
    (packs weighted equally; a reading a pack lacks is left out of its means)."""
    a = np.asarray([[angles[k] for k in ANGLE_READINGS] for angles, _ in per_pack])  # (P, A)
    fr = np.asarray([fractions for _, fractions in per_pack])  # (P, 3, 2)

    def over_packs(values: np.ndarray) -> BootstrapEstimate:
        return bootstrap(
            lambda u: np.nanmean(values[u]) if np.isfinite(values[u]).any() else np.nan,
            len(values),
            n_resamples=n_resamples,
            rng=rng,
        )

    return AngleReadings(
        angles={k: over_packs(a[:, i]) for i, k in enumerate(ANGLE_READINGS)},
        small_fraction={k: over_packs(fr[:, i, 0]) for i, k in enumerate(FRACTION_READINGS)},
        large_fraction={k: over_packs(fr[:, i, 1]) for i, k in enumerate(FRACTION_READINGS)},
        force_tol=float(force_tol),
        n_packs=len(per_pack),
    )


def readings_of_responses(
    networks: Sequence[ContactNetwork],
    responses: Sequence,
    *,
    rng: np.random.Generator,
    force_tol: float = 1e-9,
    n_resamples: int = 200,
) -> AngleReadings | None:
    """:class:`AngleReadings` from responses solved with their forces kept.

    Parameters
    ----------
    networks : sequence of ContactNetwork, length P
    responses : sequence of PackResponses, length P
        ``pack_responses(..., keep_forces=True, extra_loads=...)`` of each pack, whose first
        extra load is the uniform top load (as the relation study solves them); the point
        loads that failed are left out.
    rng : numpy.random.Generator
        For the bootstrap over packs.
    force_tol, n_resamples
        As in :func:`contact_angle_readings`.

    Returns
    -------
    AngleReadings or None
        None when fewer than 2 packs have their forces.
    """
    per_pack = []
    for net, r in zip(networks, responses, strict=True):
        if r.forces is None or r.extra_forces is None or not r.ok.any():
            continue
        per_pack.append(pack_readings(net, r.forces[r.ok], r.extra_forces[0], force_tol))
    if len(per_pack) < 2:
        return None
    return readings_over_packs(per_pack, rng=rng, force_tol=force_tol, n_resamples=n_resamples)


def readings_against_paper(
    readings: Mapping[str, AngleReadings], paper: Mapping[str, tuple[float, float]]
) -> dict[str, dict]:
    """How well each reading of ``<theta>`` reproduces the paper's column.

    Parameters
    ----------
    readings : mapping of row label to AngleReadings
    paper : mapping of row label to (theta, theta_err)
        The paper's ``<theta>`` and its error (degrees); rows without a finite paper value
        are left out.

    Returns
    -------
    dict of reading name to dict
        ``rows`` (compared), ``chi2_per_row`` (mean of ``((reading - paper) / sigma)^2`` with
        ``sigma^2`` the reading's bootstrap error squared plus the paper's),
        ``within_2_sigma`` (rows with ``|z| <= 2``) and ``z`` per row label.
    """
    out: dict[str, dict] = {}
    for name in ANGLE_READINGS:
        z = {}
        for label, r in readings.items():
            theta, err = paper.get(label, (math.nan, math.nan))
            est = r.angles[name]
            sigma = math.hypot(est.error, err)
            if math.isfinite(theta) and math.isfinite(est.estimate) and sigma > 0:
                z[label] = (est.estimate - theta) / sigma
        values = np.array(list(z.values()))
        out[name] = {
            "rows": len(z),
            "chi2_per_row": float(np.mean(values**2)) if z else math.nan,
            "within_2_sigma": int(np.sum(np.abs(values) <= 2.0)),
            "z": z,
        }
    return out


def contact_angle_readings(
    networks: Sequence[ContactNetwork],
    settings: ResponseSettings,
    *,
    seed: int,
    identity: tuple = (),
    force_tol: float = 1e-9,
    n_resamples: int = 200,
) -> AngleReadings:
    """Measure every reading of ``<theta>`` and of the force-carrying fractions.

    Parameters
    ----------
    networks : sequence of ContactNetwork, length P (>= 2)
        Packs on a fixed floor with a free top (sequential packs).
    settings : ResponseSettings
        The forcing rule and the number of point loads per pack (as for the responses).
    seed : int
        Config seed; pack p's forcing beads come from ``derive_rng(seed, *identity, "forcing",
        p)`` (the same beads as
        :func:`~isostatic.experiments.phi_estimators.ensemble_phi_estimates`) and the bootstrap
        from ``derive_rng(seed, *identity, "angle_readings")``.
    identity : tuple
        The ensemble's identity.
    force_tol : float
        A contact carries force when ``|f| > force_tol`` per unit applied force.
    n_resamples : int
        Bootstrap resamples over packs.

    Returns
    -------
    AngleReadings
    """
    per_pack = []
    for p, net in enumerate(networks):
        rng = derive_rng(seed, *identity, "forcing", p)
        beads = choose_forcings(forcing_candidates(net, settings), settings.forcings, rng)
        per_pack.append(_pack_readings(net, np.asarray(beads), force_tol))
    return readings_over_packs(
        per_pack,
        rng=derive_rng(seed, *identity, "angle_readings"),
        force_tol=force_tol,
        n_resamples=n_resamples,
    )
