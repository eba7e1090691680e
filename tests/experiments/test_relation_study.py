"""The relation study end to end in memory on tiny families: rows, flags and the fit."""

import numpy as np
import pytest

from isostatic.errors import InvalidArgumentError
from isostatic.experiments.relation_study import (
    RelationSettings,
    relation_rows,
    relation_study,
)
from isostatic.forcing import ResponseSettings
from isostatic.packs.sequential import sequential
from isostatic.seeding import derive_rng

SETTINGS = RelationSettings(
    bond_angles=(30.0, 45.0, 60.0),
    lattice_beta=0.2,
    lattice_n_beads=500,
    lattice_packs=3,
    swap_targets=(25.0,),
    swap_base="seq",
    swap_packs=2,
    swap_neighbours=2.0,
    theta_reading="large_downward",
    n_resamples=30,
)


def _sequential(packs=3):
    return [
        sequential(128, 12.0, 1.4, seed=derive_rng(9, "rel", p), floor="drawn",
                   placement="anywhere")
        for p in range(packs)
    ]  # fmt: skip


def test_lattice_rows_fall_on_phi_equals_theta_and_every_row_is_reported():
    response = ResponseSettings(forcings=6, depths=(3, 4, 5, 6, 7))
    rows = relation_rows({"seq": _sequential()}, SETTINGS, response, seed=4)
    assert [r.family for r in rows] == ["rhombic"] * 3 + ["swapped", "sequential"]
    study = relation_study(rows)
    lattice = [r for r in rows if r.family == "rhombic"]
    for row, angle in zip(lattice, SETTINGS.bond_angles, strict=True):
        assert row.theta.estimate == pytest.approx(angle, abs=1.0)
        assert row.phi.estimates["depth_fit"].estimate == pytest.approx(angle, abs=2.0)
    fit = study.fits["depth_fit"]
    assert fit is not None and fit.error_unit == "packs"
    assert fit.b == pytest.approx(1.0, abs=0.1)
    # Only resolved rows are fitted; the others stay in the study with their flag.
    assert fit.x.size == sum(r.resolved for r in rows)
    assert len(study.rows) == 5
    # Each fitted row's phi error is the one the tables give it: the bootstrap over packs and
    # the bin resolution in quadrature (a bootstrap alone cannot see a peak locked to a bin).
    used = [r for r in rows if r.resolved]
    table_errors = [np.hypot(r.phi.estimates["depth_fit"].error, r.phi.resolution["depth_fit"])
                    for r in used]  # fmt: skip
    np.testing.assert_allclose(fit.y_error, table_errors, rtol=1e-12)


def test_a_swap_base_that_is_not_in_the_sweep_is_refused():
    bad = RelationSettings(**{**SETTINGS.__dict__, "swap_base": "nope"})
    with pytest.raises(InvalidArgumentError, match="swap_base"):
        relation_rows({"seq": _sequential(2)}, bad, ResponseSettings(depths=(3, 4, 5)), seed=1)
    assert np.isfinite(SETTINGS.lattice_beta)
