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


def test_readings_of_kept_forces_equal_the_readings_that_solve_again():
    # The relation study reads <theta> from the forces of its own solves; on the same packs and
    # beads that must give the per-pack values of contact_angle_readings (which re-solves).
    from isostatic.experiments.contact_angle_readings import readings_of_responses
    from isostatic.experiments.eta_relation import uniform_load
    from isostatic.forcing import choose_forcings, forcing_candidates
    from isostatic.observables.realisations import common_x_range, pack_responses

    settings = ResponseSettings(forcings=5)
    nets = [
        sequential(200, 14.0, 2.0, seed=derive_rng(3, "k", p), floor="drawn", placement="anywhere")
        for p in range(3)
    ]
    x_range = common_x_range(nets, settings.bin_width)
    responses = []
    for p, net in enumerate(nets):
        beads = choose_forcings(forcing_candidates(net, settings), settings.forcings,
                                derive_rng(3, "forcing", p))  # fmt: skip
        responses.append(pack_responses(net, beads, settings, x_range, p, keep_forces=True,
                                        extra_loads=uniform_load(net)))  # fmt: skip
    assert all(r.ok.all() for r in responses)
    kept = readings_of_responses(nets, responses, rng=np.random.default_rng(0), n_resamples=30)
    again = contact_angle_readings(nets, settings, seed=3, n_resamples=30)
    for name in ANGLE_READINGS:
        assert kept.angles[name].estimate == pytest.approx(again.angles[name].estimate, abs=1e-9)
    for name in FRACTION_READINGS:
        assert kept.small_fraction[name].estimate == pytest.approx(
            again.small_fraction[name].estimate, abs=1e-12
        )


def test_readings_against_the_paper_count_z_per_row():
    from isostatic.experiments.contact_angle_readings import AngleReadings, readings_against_paper
    from isostatic.resampling import BootstrapEstimate

    def est(value, error):
        return BootstrapEstimate(value, error, np.array([value]), "packs", 2, 1, 0)

    def readings(value):
        return AngleReadings({k: est(value, 0.3) for k in ANGLE_READINGS}, {}, {}, 1e-9, 2)

    # Errors 0.3 and 0.4 in quadrature: sigma 0.5; rows 1 sigma and 3 sigma off, one without
    # a paper value.
    paper = {"a": (40.0, 0.4), "b": (40.0, 0.4), "c": (float("nan"), float("nan"))}
    out = readings_against_paper({"a": readings(40.5), "b": readings(41.5), "c": readings(9.0)},
                                 paper)  # fmt: skip
    got = out["force_carrying"]
    assert got["rows"] == 2 and got["within_2_sigma"] == 1
    assert got["z"] == pytest.approx({"a": 1.0, "b": 3.0})
    assert got["chi2_per_row"] == pytest.approx(5.0)
