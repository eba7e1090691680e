"""Does phi follow <theta>? Rows from families that move <theta> on purpose, and the fits.

A row is one ensemble (a sweep point): its ``<theta>`` and every estimator of phi, each
bootstrapped over its packs. Families:

* rhombic lattices (:func:`isostatic.packs.rhombic.rhombic_lattice`) whose bond angle sets
  ``<theta>`` anywhere in 20-65 degrees (phi = theta exactly for the perfect lattice);
* the sequential packs of the sweep (``<theta>`` 40-46 degrees only, the paper's table).

:func:`relation_study` fits ``phi = a + b <theta>`` once per phi estimator (the conclusion must
not hang on the choice), headlining the estimator that :func:`headline_phi` picks most often.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from isostatic.errors import InsufficientDataError, InvalidArgumentError
from isostatic.experiments.contact_angle_readings import ANGLE_READINGS
from isostatic.experiments.phi_estimators import (
    ESTIMATORS,
    PhiEstimates,
    ensemble_phi_estimates,
    headline_phi,
)
from isostatic.experiments.relation import RelationFit, fit_relation
from isostatic.forcing import ResponseSettings
from isostatic.network import ContactNetwork
from isostatic.observables.angles import contact_angles, mean_downward_angle
from isostatic.packs.rhombic import rhombic_lattice
from isostatic.resampling import BootstrapEstimate, bootstrap
from isostatic.seeding import derive_rng

__all__ = ["RelationRow", "RelationStudy", "relation_row", "relation_study", "rhombic_ensemble"]


@dataclass(frozen=True)
class RelationRow:
    """One ensemble's ``<theta>`` and phi estimates.

    Attributes
    ----------
    label, family : str
    theta : BootstrapEstimate
        ``<theta>`` (degrees) by ``theta_reading``, bootstrapped over packs.
    theta_reading : str
        Which reading of ``<theta>`` (see
        :mod:`isostatic.experiments.contact_angle_readings`).
    phi : PhiEstimates
    headline : str
        The estimator :func:`headline_phi` picks for this row.
    resolved : bool
        Its error is within the resolved limit.
    """

    label: str
    family: str
    theta: BootstrapEstimate
    theta_reading: str
    phi: PhiEstimates
    headline: str
    resolved: bool


@dataclass(frozen=True)
class RelationStudy:
    """Fits of phi against ``<theta>``, one per estimator.

    Attributes
    ----------
    rows : tuple of RelationRow
    fits : mapping of str to RelationFit or None
        Per estimator (None with the reason in ``failures`` where too few rows had it).
    headline_estimator : str
        The estimator the headline rule picks most often across rows.
    failures : mapping of str to str
    """

    rows: tuple
    fits: dict
    headline_estimator: str
    failures: dict


def _theta_of(net: ContactNetwork, reading: str) -> float:
    if reading == "all_contacts":
        free = ~net.fixed[net.contacts].any(axis=1)
        return float(np.degrees(contact_angles(net)[free].mean()))
    if reading == "large_downward":
        # Equal radii (lattices): no bead is large, and every downward contact is the reading.
        equal = np.ptp(net.radii[~net.fixed]) == 0
        return float(mean_downward_angle(net, beads="all" if equal else "large").mean)
    if reading == "all_downward":
        return float(mean_downward_angle(net, beads="all").mean)
    raise InvalidArgumentError(
        f"theta_reading must be 'all_contacts', 'large_downward' or 'all_downward' (force-based "
        f"readings of {ANGLE_READINGS} need the loads); got {reading!r}"
    )


def relation_row(
    label: str,
    family: str,
    networks: Sequence[ContactNetwork],
    settings: ResponseSettings,
    *,
    seed: int,
    identity: tuple,
    theta_reading: str = "large_downward",
    n_resamples: int = 200,
) -> RelationRow:
    """``<theta>`` and every phi estimator of one ensemble, bootstrapped over its packs.

    Parameters
    ----------
    label, family : str
        For tables and figures.
    networks : sequence of ContactNetwork
        The ensemble's packs (>= 2).
    settings : ResponseSettings
        Forcings, depths (>= 3), bins.
    seed : int
        Config seed; generators derive from ``(seed, *identity, ...)``.
    identity : tuple
        The ensemble's identity (family and parameters).
    theta_reading : str
        ``"large_downward"`` (the paper's rule as the package reads it: contacts going down
        from large beads; all beads of a monodisperse lattice count as large only if radii
        differ, so lattices use every contact), ``"all_contacts"`` or ``"all_downward"``.
    n_resamples : int

    Returns
    -------
    RelationRow
    """
    per_pack = np.array([_theta_of(n, theta_reading) for n in networks])
    theta = bootstrap(
        lambda u: float(per_pack[u].mean()),
        len(networks),
        n_resamples=n_resamples,
        rng=derive_rng(seed, *identity, "theta_bootstrap"),
    )
    phi = ensemble_phi_estimates(
        networks, settings, seed=seed, identity=identity, n_resamples=n_resamples
    )
    name, _, _, resolved, _ = headline_phi(phi)
    return RelationRow(label, family, theta, theta_reading, phi, name, resolved)


def rhombic_ensemble(
    bond_angle: float,
    beta: float,
    n_beads: int,
    packs: int,
    *,
    seed: int,
    max_depth: float,
) -> list[ContactNetwork]:
    """Packs of one rhombic-lattice row, wide enough that the cones stay inside the box.

    The box is at least ``2.6 max_depth tan(theta)`` wide (a cone at the deepest line reaches
    ``max_depth tan(theta)`` to each side; the light-cone search keeps peaks within 0.8 of the
    half width). Pack p's disorder comes from ``derive_rng(seed, "rhombic", bond_angle, beta,
    n_beads, p)``.
    """
    width = 2.6 * max_depth * np.tan(np.radians(bond_angle))
    return [
        rhombic_lattice(
            bond_angle, n_beads, beta,
            derive_rng(seed, "rhombic", float(bond_angle), float(beta), int(n_beads), p),
            width=width,
        )
        for p in range(packs)
    ]  # fmt: skip


def relation_study(rows: Sequence[RelationRow]) -> RelationStudy:
    """Fit ``phi = a + b <theta>`` across rows, once per phi estimator.

    Parameters
    ----------
    rows : sequence of RelationRow
        Bootstrapped with the same number of resamples.

    Returns
    -------
    RelationStudy
    """
    labels = [r.label for r in rows]
    fits, failures = {}, {}
    for name in ESTIMATORS:
        try:
            fits[name] = fit_relation(
                [r.theta for r in rows],
                [r.phi.estimates[name] for r in rows],
                labels,
                name=f"phi ({name}) vs <theta>",
            )
        except InsufficientDataError as exc:
            fits[name], failures[name] = None, str(exc)
    counts = Counter(r.headline for r in rows)
    headline = counts.most_common(1)[0][0] if counts else ESTIMATORS[0]
    return RelationStudy(tuple(rows), fits, headline, failures)


def relation_fit_of(study: RelationStudy) -> RelationFit | None:
    """The headline estimator's fit."""
    return study.fits.get(study.headline_estimator)
