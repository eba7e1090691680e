"""Readings of <theta> and of the force-carrying fractions on packs with known answers."""

import numpy as np
import pytest

from isostatic.experiments.contact_angle_readings import (
    ANGLE_READINGS,
    FRACTION_READINGS,
    contact_angle_readings,
)
from isostatic.forcing import ResponseSettings
from isostatic.packs.rhombic import rhombic_lattice
from isostatic.packs.sequential import sequential
from isostatic.seeding import derive_rng


def test_every_reading_of_a_perfect_lattice_is_its_bond_angle():
    nets = [rhombic_lattice(35.0, 300, width=20.0) for _ in range(2)]
    # Equal radii: no bead is "large"; the large-bead readings are NaN, the others exact.
    r = contact_angle_readings(nets, ResponseSettings(forcings=4), seed=1, n_resamples=20)
    assert set(r.angles) == set(ANGLE_READINGS) and set(r.small_fraction) == set(FRACTION_READINGS)
    for name in ("all_contacts", "force_weighted", "force_carrying"):
        assert r.angles[name].estimate == pytest.approx(35.0, abs=1e-9), name
    # A point load on a perfect lattice runs down two bond lines: few beads carry it; a uniform
    # top load reaches every bead.
    # (Equal radii: every bead is in the "small" class.)
    assert r.small_fraction["uniform_top_load"].estimate == pytest.approx(1.0)
    assert r.small_fraction["per_load"].estimate < 0.5
    assert np.isnan(r.large_fraction["per_load"].estimate)


def test_readings_of_bidisperse_sequential_packs_are_ordered_as_measured():
    nets = [
        sequential(256, 16.0, 3.5, seed=derive_rng(5, "t", p), floor="drawn", placement="anywhere")
        for p in range(4)
    ]
    r = contact_angle_readings(nets, ResponseSettings(forcings=6), seed=5, n_resamples=50)
    for est in r.angles.values():
        assert 30.0 < est.estimate < 55.0 and est.unit == "packs"
    # Small beads of a strongly bidisperse pack carry force less often than large ones.
    for reading in FRACTION_READINGS:
        assert r.small_fraction[reading].estimate < r.large_fraction[reading].estimate
    assert np.isfinite(r.small_fraction["any_load"].error)
