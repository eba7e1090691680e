"""Does phi follow <theta>? Rows from families that move <theta> on purpose, and the fits.

A row is one ensemble (a sweep point): its ``<theta>`` and every estimator of phi, each
bootstrapped over its packs. Families:

* rhombic lattices (:func:`isostatic.packs.rhombic.rhombic_lattice`) whose bond angle sets
  ``<theta>`` anywhere in 20-65 degrees (phi = theta exactly for the perfect lattice);
* the lattice sweep points (diagonal and kagome, :func:`sweep_point_row`): their phi is the
  angle table's headline phi of the same realisations, their eta is measured on those
  realisations solved again; only a lattice whose angle window keeps every bond (the diagonal
  one) enters the phi-vs-``<theta>`` fit (:data:`LATTICE_ANGLE_WINDOW`: a kagome lattice's
  ``<theta>`` is the mean over the bonds inside a window chosen by angle, not the other rows'
  reading);
* the sequential sweep points (``<theta>`` 40-46 degrees only, the paper's table): with their
  response stores, their phi is the angle table's too (:func:`sweep_point_row`); otherwise
  the row solves its own forcings (:func:`relation_row`).

:func:`relation_study` fits ``phi = a + b <theta>`` once per phi estimator (the conclusion must
not hang on the choice), each over the rows where that estimator is resolved
(:func:`~isostatic.experiments.phi_estimators.estimator_error`), headlining the estimator that
:func:`headline_phi` picks most often.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from isostatic.errors import InsufficientDataError, InvalidArgumentError
from isostatic.experiments.angle_table import (
    LATTICE_ANGLE_WINDOW,
    lattice_pack_angles,
    phi_estimates,
    usable_rows,
)
from isostatic.experiments.contact_angle_readings import (
    ANGLE_READINGS,
    AngleReadings,
    readings_of_responses,
)
from isostatic.experiments.eta_relation import EtaRow, EtaSettings, phi_and_eta, stored_eta
from isostatic.experiments.phi_estimators import (
    ESTIMATORS,
    PhiEstimates,
    ensemble_phi_estimates,
    estimator_error,
    headline_phi,
)
from isostatic.experiments.relation import fit_relation
from isostatic.forcing import ResponseSettings
from isostatic.network import ContactNetwork
from isostatic.observables.angles import contact_angles, mean_downward_angle
from isostatic.packs.rhombic import rhombic_lattice
from isostatic.resampling import BootstrapEstimate, bootstrap
from isostatic.seeding import derive_rng

__all__ = [
    "HEADLINE_FIT",
    "LATTICE_THETA_READING",
    "RelationRow",
    "RelationSettings",
    "RelationStudy",
    "gaussian_target",
    "relation_row",
    "relation_row_task",
    "relation_rows",
    "relation_specs",
    "relation_study",
    "resolved_rows",
    "rhombic_ensemble",
    "swapped_ensemble",
    "sweep_point_row",
]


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
    eta : EtaRow or None
        eta = sigma_xx / sigma_yy of the same packs (point and uniform loads,
        :func:`~isostatic.experiments.eta_relation.eta_row`); None where not measured.
    readings : AngleReadings or None
        Every reading of ``<theta>`` and of the force-carrying fractions on the same solves
        (:func:`~isostatic.experiments.contact_angle_readings.readings_of_responses`); None
        where eta is not measured (the forces are kept only then) and at the lattice sweep
        points.
    in_theta_fit : bool
        Whether ``<theta>`` is read by the rule of the other rows, so that the row can enter
        the phi-vs-``<theta>`` fits (False for a kagome lattice sweep point:
        :func:`sweep_point_row`).
    theta_note : str
        Why a row is kept out of those fits ("" otherwise).
    """

    label: str
    family: str
    theta: BootstrapEstimate
    theta_reading: str
    phi: PhiEstimates
    headline: str
    resolved: bool
    eta: EtaRow | None = None
    readings: AngleReadings | None = None
    in_theta_fit: bool = True
    theta_note: str = ""


@dataclass(frozen=True)
class RelationStudy:
    """Fits of phi against ``<theta>``, one per estimator.

    Attributes
    ----------
    rows : tuple of RelationRow
    fits : mapping of str to RelationFit or None
        Per estimator, over the rows where that estimator is resolved, and (key
        :data:`HEADLINE_FIT`) of each row's headline phi over the rows whose headline is
        resolved (None with the reason in ``failures`` where too few rows had it).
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
    eta: EtaSettings | None = None,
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
    eta : EtaSettings, optional
        Also measure eta = sigma_xx / sigma_yy on the same solves
        (:func:`~isostatic.experiments.eta_relation.phi_and_eta`), and the readings of `<theta>`.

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
    measured = readings = None
    if eta is None:
        phi = ensemble_phi_estimates(
            networks, settings, seed=seed, identity=identity, n_resamples=n_resamples
        )
    else:
        phi, measured, responses = phi_and_eta(
            networks, eta, settings, seed=seed, identity=identity, n_resamples=n_resamples
        )
        readings = readings_of_responses(
            networks, responses, rng=derive_rng(seed, *identity, "angle_readings"),
            n_resamples=n_resamples,
        )  # fmt: skip
    name, _, _, resolved, _ = headline_phi(phi)
    return RelationRow(label, family, theta, theta_reading, phi, name, resolved, measured, readings)


#: Key of the fit of each row's headline phi (its own estimator by the headline rule) in
#: :attr:`RelationStudy.fits`, beside one fit per estimator.
HEADLINE_FIT = "headline"

#: ``theta_reading`` of a lattice sweep row whose ``<theta>`` is the angle table's window rule.
LATTICE_THETA_READING = "lattice_window"


def _stored_phi(
    label, kind, networks, arrays, attrs, pack_ids, phi=None
) -> tuple[np.ndarray, PhiEstimates]:
    """The angle table's realisations and phi estimates (``phi`` when given) of a sweep
    point's response store."""
    rows = usable_rows(arrays, networks, pack_ids)
    if phi is None:
        seed = int(attrs["config_seed"])
        phi = phi_estimates(arrays, {"point_id": label, **attrs}, rows, seed, kind)
    if phi is None:
        raise InsufficientDataError(
            f"{label}: the response store needs multi-depth profiles of >= 2 packs for phi"
        )
    return rows, phi


def sweep_point_row(
    label: str,
    family: str,
    kind: str,
    networks: Sequence[ContactNetwork],
    arrays: Mapping[str, np.ndarray],
    attrs: Mapping,
    response: ResponseSettings,
    *,
    seed: int,
    pack_ids: Sequence[int] | None = None,
    theta_reading: str = "large_downward",
    n_resamples: int = 200,
    eta: EtaSettings | None = None,
    phi: PhiEstimates | None = None,
) -> RelationRow:
    """The row of a sweep point (sequential, or a diagonal or kagome lattice) from its ensemble
    and response store.

    phi is the angle table's: the same call on the same realisations
    (:func:`~isostatic.experiments.angle_table.phi_estimates` on
    :func:`~isostatic.experiments.angle_table.usable_rows`, with the central window of the
    kind, the store's config seed and the table's pack resamples), so the headline phi, its
    error, estimator and flag equal the table's: one phi per sweep point in both tables. With
    ``eta``, eta is measured on those realisations solved again
    (:func:`~isostatic.experiments.eta_relation.stored_eta`), and a sequential row also gets the
    readings of ``<theta>`` and of the force-carrying fractions from those solves.

    ``<theta>``: a sequential row, and a lattice whose :data:`LATTICE_ANGLE_WINDOW` keeps every
    bond ((0, 90): the diagonal lattice, where the window mean is the mean over all contacts,
    the other rows' reading for equal radii), reads ``<theta>`` by ``theta_reading`` and
    enters the phi-vs-``<theta>`` fits. A kagome window keeps the inclined bonds only (it
    drops the horizontal bonds, or the vertical struts with their central chain), a rule no
    other row follows; the row then gives the table's windowed ``<theta>``
    (:func:`~isostatic.experiments.angle_table.lattice_pack_angles`, reading
    :data:`LATTICE_THETA_READING`) and stays out of those fits (``in_theta_fit`` False), but
    its phi and eta enter the sqrt(eta)-vs-tan(phi) relation.

    Parameters
    ----------
    label : str
        The sweep point's id (names the table's bootstrap generators).
    family : {"sequential", "lattice"}
    kind : str
        The angle table's row type: the dispersity, or the lattice kind (a key of
        :data:`LATTICE_ANGLE_WINDOW`).
    networks : sequence of ContactNetwork
        The point's packs as built.
    arrays, attrs : mapping
        The response store's arrays (with ``depth_profiles``) and root attributes (``depth``,
        ``bin_width``, ``config_seed``).
    response : ResponseSettings
        The settings the store was made with (for eta's solves).
    seed : int
        Config seed of ``<theta>``'s and eta's bootstraps (``derive_rng(seed, "relation",
        family, label, ...)``).
    pack_ids : sequence of int, optional
        Builder's pack index of each network.
    theta_reading : str
        As :func:`relation_row`.
    n_resamples : int
        Resamples over packs of ``<theta>`` and eta (phi keeps the table's).
    eta : EtaSettings, optional
    phi : PhiEstimates, optional
        The point's estimates computed earlier
        (:func:`~isostatic.experiments.angle_table.point_phi_estimates`, the same call); by
        default they are computed here.

    Returns
    -------
    RelationRow

    Raises
    ------
    InsufficientDataError
        The store has no multi-depth profiles of at least 2 packs (no headline phi).
    """
    rows, phi = _stored_phi(label, kind, networks, arrays, attrs, pack_ids, phi)
    identity = ("relation", family, label)
    in_fit, reading, note = True, theta_reading, ""
    if family == "lattice" and LATTICE_ANGLE_WINDOW[kind] != (0.0, 90.0):
        lo, hi = LATTICE_ANGLE_WINDOW[kind]
        per_pack, reading = lattice_pack_angles(networks, kind), LATTICE_THETA_READING
        in_fit = False
        note = (
            f"<theta> of the bonds in ({lo:g}, {hi:g}) deg (the angle table's window): not the "
            "other rows' reading, so not in the phi-vs-<theta> fits"
        )
    else:
        per_pack = np.array([_theta_of(n, theta_reading) for n in networks])
    theta = bootstrap(
        lambda u: float(np.nanmean(per_pack[u])), len(networks), n_resamples=n_resamples,
        rng=derive_rng(seed, *identity, "theta_bootstrap"),
    )  # fmt: skip
    measured = readings = None
    if eta is not None:
        measured, responses = stored_eta(
            networks, arrays, rows, response, eta, pack_ids=pack_ids, seed=seed,
            identity=identity, n_resamples=n_resamples,
        )  # fmt: skip
        if family == "sequential":
            readings = readings_of_responses(
                networks, responses, rng=derive_rng(seed, *identity, "angle_readings"),
                n_resamples=n_resamples,
            )  # fmt: skip
    name, _, _, resolved, _ = headline_phi(phi)
    return RelationRow(label, family, theta, reading, phi, name, resolved, measured, readings,
                       in_fit, note)  # fmt: skip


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


def gaussian_target(centre: float, width: float = 8.0, bins: int = 45) -> np.ndarray:
    """A folded P(theta) target: a Gaussian of ``width`` degrees centred at ``centre`` degrees,
    on ``bins`` equal bins of [0, 90] degrees (normalised by the swap code)."""
    mid = (np.arange(bins) + 0.5) * 90.0 / bins
    return np.exp(-0.5 * ((mid - float(centre)) / float(width)) ** 2) + 1e-12


def swapped_ensemble(
    networks: Sequence[ContactNetwork],
    centre: float,
    *,
    seed: int,
    identity: tuple,
    width: float = 8.0,
    neighbours: float = 2.0,
    max_attempts: int = 200_000,
) -> list[ContactNetwork]:
    """The packs with their contacts swapped toward a P(theta) centred at ``centre`` degrees.

    Contact swaps (paper Sec. VI, :func:`~isostatic.packs.contact_swaps.swap_contacts`) keep the
    beads and the isostatic count and move ``<theta>`` on purpose: measured on bidisperse 1.4
    sequential packs of 512 beads with candidate pairs closer than 2.0 (r_i + r_j), targets at
    15 / 25 / 65 / 75 degrees give ``<theta>`` 25 / 29 / 59 / 66 (from 44). Like the disordered
    lattices, the result is a bond network: swapped-in pairs need not touch. Pack p's swaps use
    ``derive_rng(seed, *identity, "swap", centre, p)``.
    """
    from isostatic.packs.contact_swaps import swap_contacts

    target = gaussian_target(centre, width)
    return [
        swap_contacts(
            net, target, neighbours=neighbours, max_attempts=max_attempts,
            seed=derive_rng(seed, *identity, "swap", float(centre), p),
        )[0]
        for p, net in enumerate(networks)
    ]  # fmt: skip


def _with_resolution(phi: PhiEstimates, name: str) -> BootstrapEstimate:
    """One estimator's phi with the error the tables give it: the bootstrap over packs and the
    bin resolution in quadrature (the replicates stay those of the bootstrap)."""
    return dataclasses.replace(phi.estimates[name], error=estimator_error(phi, name)[0])


def resolved_rows(
    rows: Sequence[RelationRow], estimator: str, *, resolved_only: bool = True
) -> list[RelationRow]:
    """The rows of the phi-vs-``<theta>`` fit of one estimator: those whose ``<theta>`` is
    read by the common rule (``in_theta_fit``) and, with ``resolved_only``, whose phi by that
    estimator is resolved (:func:`~isostatic.experiments.phi_estimators.estimator_error`: its
    error, bootstrap and bin resolution, at most 3 deg; the headline's criterion)."""
    return [
        r for r in rows
        if r.in_theta_fit and (not resolved_only or estimator_error(r.phi, estimator)[1])
    ]  # fmt: skip


def relation_study(rows: Sequence[RelationRow], *, resolved_only: bool = True) -> RelationStudy:
    """Fit ``phi = a + b <theta>`` across rows, once per phi estimator, each row's phi error
    being the one its table gives (bootstrap over packs and bin resolution in quadrature).

    Parameters
    ----------
    rows : sequence of RelationRow
        Bootstrapped over packs (the resample counts may differ: :func:`fit_relation`).
    resolved_only : bool
        Fit each estimator over the rows where that estimator is resolved (error <= 3 deg,
        :func:`resolved_rows`): a row without a measurable cone (swapped packs, heavy tails)
        has no phi to relate; it stays in ``rows`` with its flags. Rows with ``in_theta_fit``
        False are never fitted.

    Returns
    -------
    RelationStudy
    """
    fits, failures = {}, {}
    for name in ESTIMATORS:
        used = resolved_rows(rows, name, resolved_only=resolved_only)
        try:
            fits[name] = fit_relation(
                [r.theta for r in used],
                [_with_resolution(r.phi, name) for r in used],
                [r.label for r in used],
                name=f"phi ({name}) vs <theta>",
            )
        except InsufficientDataError as exc:
            fits[name], failures[name] = None, str(exc)
    used = [r for r in rows if r.in_theta_fit and (r.resolved or not resolved_only)]
    try:  # each row's headline phi (the table's column), over the rows it resolves
        fits[HEADLINE_FIT] = fit_relation(
            [r.theta for r in used], [_with_resolution(r.phi, r.headline) for r in used],
            [r.label for r in used], name="phi (headline rule) vs <theta>",
        )  # fmt: skip
    except InsufficientDataError as exc:
        fits[HEADLINE_FIT], failures[HEADLINE_FIT] = None, str(exc)
    counts = Counter(r.headline for r in used)
    headline = counts.most_common(1)[0][0] if counts else ESTIMATORS[0]
    return RelationStudy(tuple(rows), fits, headline, failures)


@dataclass(frozen=True)
class RelationSettings:
    """What the relation study builds beside the sweep's own ensembles (config ``relation:``).

    Attributes
    ----------
    bond_angles : tuple of float
        Bond angles of the rhombic-lattice rows (degrees).
    lattice_beta : float
        Disorder of the lattices (bead radii).
    lattice_n_beads, lattice_packs : int
        Size and packs of each lattice row.
    swap_targets : tuple of float
        Centres (degrees) of the P(theta) targets of the swapped rows.
    swap_base : str
        Label of the sequential ensemble whose packs are swapped.
    swap_packs : int
        Packs of that ensemble swapped per target (the first ones).
    swap_neighbours : float
        Candidate pairs for the swaps: centre distance below this times ``r_i + r_j``.
    theta_reading : str
        Reading of ``<theta>`` (:func:`relation_row`).
    n_resamples : int
        Bootstrap resamples over packs of every row.
    """

    bond_angles: tuple
    lattice_beta: float
    lattice_n_beads: int
    lattice_packs: int
    swap_targets: tuple
    swap_base: str
    swap_packs: int
    swap_neighbours: float
    theta_reading: str
    n_resamples: int

    @classmethod
    def from_config(cls, section: Mapping) -> RelationSettings:
        """From the validated ``relation`` section of the config (defaults from the schema)."""
        return cls(
            bond_angles=tuple(float(a) for a in section["bond_angles"]),
            lattice_beta=float(section["lattice_beta"]),
            lattice_n_beads=int(section["lattice_n_beads"]),
            lattice_packs=int(section["lattice_packs"]),
            swap_targets=tuple(float(a) for a in section["swap_targets"]),
            swap_base=str(section["swap_base"]),
            swap_packs=int(section["swap_packs"]),
            swap_neighbours=float(section["swap_neighbours"]),
            theta_reading=str(section["theta_reading"]),
            n_resamples=int(section["n_resamples"]),
        )


def relation_row_task(
    spec: Mapping,
    response: ResponseSettings,
    seed: int,
    theta_reading: str,
    n_resamples: int,
    eta: EtaSettings | None = None,
) -> RelationRow:
    """One row from its spec (a picklable task: the workflow maps rows over workers).

    ``spec`` holds ``label``, ``family`` and, by family: ``rhombic``: ``bond_angle``, ``beta``,
    ``n_beads``, ``packs``; ``swapped``: ``centre``, ``neighbours`` and the ``networks`` to
    swap; ``lattice`` (a lattice sweep point, :func:`sweep_point_row`): ``kind``,
    ``networks``, ``pack_ids``, the response store's ``arrays`` and ``attrs`` and its
    ``response`` settings, optionally its ``phi`` estimates; ``sequential``: the ``networks``
    and, for a sweep point read with its response store, the entries of a ``lattice`` spec.
    With ``eta`` (and the family in ``eta.families``) the row also measures eta on the same
    realisations (:func:`relation_row`).
    """
    family = spec["family"]
    eta = eta if eta is not None and family in eta.families else None
    if "arrays" in spec:  # a sweep point with its response store
        return sweep_point_row(
            spec["label"], family, spec["kind"], spec["networks"], spec["arrays"], spec["attrs"],
            spec["response"], seed=seed, pack_ids=spec["pack_ids"], theta_reading=theta_reading,
            n_resamples=n_resamples, eta=eta, phi=spec.get("phi"),
        )  # fmt: skip
    if family == "rhombic":
        nets = rhombic_ensemble(
            spec["bond_angle"], spec["beta"], spec["n_beads"], spec["packs"],
            seed=seed, max_depth=max(response.depths),
        )  # fmt: skip
    elif family == "swapped":
        nets = swapped_ensemble(
            spec["networks"], spec["centre"], seed=seed, identity=("relation", "swap"),
            neighbours=spec["neighbours"],
        )  # fmt: skip
    else:
        nets = list(spec["networks"])
    return relation_row(
        spec["label"], family, nets, response, seed=seed,
        identity=("relation", family, spec["label"]), theta_reading=theta_reading,
        n_resamples=n_resamples, eta=eta,
    )  # fmt: skip


def relation_specs(
    sequential: Mapping[str, Sequence[ContactNetwork]],
    settings: RelationSettings,
    lattices: Mapping[str, Mapping] | None = None,
    stored: Mapping[str, Mapping] | None = None,
) -> list[dict]:
    """The row specs of the study: rhombic lattices, the lattice sweep points (``lattices``:
    label to the ``lattice`` spec entries of :func:`relation_row_task`), swapped packs, the
    sweep's sequential packs (``stored``: label to the same entries for the sequential points
    whose response stores give their phi, :func:`sweep_point_row`)."""
    if settings.swap_targets and settings.swap_base not in sequential:
        raise InvalidArgumentError(
            f"relation.swap_base = {settings.swap_base!r} is not one of the sequential "
            f"ensembles {sorted(sequential)}"
        )
    specs = [
        {"label": f"rhombic {a:g} deg (beta {settings.lattice_beta:g})", "family": "rhombic",
         "bond_angle": a, "beta": settings.lattice_beta, "n_beads": settings.lattice_n_beads,
         "packs": settings.lattice_packs}
        for a in settings.bond_angles
    ]  # fmt: skip
    specs += [
        {"label": label, "family": "lattice", **spec} for label, spec in (lattices or {}).items()
    ]
    base = list(sequential.get(settings.swap_base, ()))[: settings.swap_packs]
    specs += [
        {"label": f"{settings.swap_base} swapped to {c:g} deg", "family": "swapped",
         "centre": c, "neighbours": settings.swap_neighbours, "networks": base}
        for c in settings.swap_targets
    ]  # fmt: skip
    specs += [
        {"label": label, "family": "sequential", "networks": list(nets),
         **(stored or {}).get(label, {})}
        for label, nets in sequential.items()
    ]
    return specs


def relation_rows(
    sequential: Mapping[str, Sequence[ContactNetwork]],
    settings: RelationSettings,
    response: ResponseSettings,
    *,
    seed: int,
    map_fn: Callable[[Callable, Sequence[tuple]], list] | None = None,
    eta: EtaSettings | None = None,
    lattices: Mapping[str, Mapping] | None = None,
    stored: Mapping[str, Mapping] | None = None,
) -> list[RelationRow]:
    """Every row of the relation study: rhombic lattices, the lattice sweep points, swapped
    packs, the sweep's sequential packs.

    Parameters
    ----------
    sequential : mapping of label to sequence of ContactNetwork
        The sweep's sequential ensembles (label e.g. ``"sequential/bidisperse-1.4-512"``);
        ``settings.swap_base`` names the one whose packs are swapped.
    settings : RelationSettings
    response : ResponseSettings
        Forcings and depths (>= 3) of every row; the lattices are made wide enough for the
        deepest line.
    seed : int
        Config seed.
    map_fn : callable, optional
        ``map_fn(func, arguments) -> list``: runs one task per row (default: serially here; the
        workflow passes :func:`isostatic.workflow.tasks.map_tasks`).
    eta : EtaSettings, optional
        Also measure eta at the rows of ``eta.families`` (:func:`relation_row_task`).
    lattices : mapping of label to mapping, optional
        The lattice sweep points: per point id, ``kind``, ``networks``, ``pack_ids``, the
        response store's ``arrays`` and ``attrs``, the ``response`` settings it was made
        with and optionally its ``phi`` estimates (:func:`sweep_point_row`).
    stored : mapping of label to mapping, optional
        The same entries for sequential points of ``sequential`` whose phi comes from their
        response store (:func:`sweep_point_row`); the others are solved here.

    Returns
    -------
    list of RelationRow, in the order rhombic, lattice, swapped, sequential
    """
    specs = relation_specs(sequential, settings, lattices, stored)
    args = [(sp, response, seed, settings.theta_reading, settings.n_resamples, eta) for sp in specs]
    if map_fn is None:
        return [relation_row_task(*a) for a in args]
    return list(map_fn(relation_row_task, args))
