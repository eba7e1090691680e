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


def _synthetic_row(label, theta, phis, errors, *, in_theta_fit=True, n=60, seed=0):
    """A RelationRow with the given phi per estimator (degrees) and bootstrap errors; no bin
    resolution, so an estimator is resolved exactly when its error is <= 3 deg."""
    from isostatic.experiments.phi_estimators import ESTIMATORS, PhiEstimates, headline_phi
    from isostatic.experiments.relation_study import RelationRow
    from isostatic.observables.light_cone import ResponseTail
    from isostatic.resampling import BootstrapEstimate

    rng = np.random.default_rng(seed)

    def est(value, error):
        draws = value + error * rng.standard_normal(n)
        return BootstrapEstimate(value, float(error), draws, "packs", 10, n, 0)

    tail = ResponseTail(3.0, 0.1, 10, 100, "k", 0.1, 0.2, False, "c")
    phi = PhiEstimates(
        {k: est(phis[k], errors[k]) for k in ESTIMATORS}, dict.fromkeys(ESTIMATORS, 0.0),
        dict.fromkeys(ESTIMATORS, "ok"), tail, 5.0, 10, 100, {"depth_fit_chi2_dof": 1.0},
    )  # fmt: skip
    name, _, _, resolved, _ = headline_phi(phi)
    return RelationRow(label, "rhombic", est(theta, 0.2), "large_downward", phi, name, resolved,
                       in_theta_fit=in_theta_fit)  # fmt: skip


def test_each_estimator_fits_the_rows_it_resolves_itself():
    """A row whose headline (depth fit) is resolved but whose median profile is not enters the
    depth-fit fit only, and the reverse; a row whose <theta> is read by another rule enters
    neither (the headline's flag used to decide for every estimator)."""
    from isostatic.experiments.phi_estimators import ESTIMATORS, estimator_error, headline_phi
    from isostatic.experiments.relation_study import resolved_rows

    rows = []
    for i, theta in enumerate((25.0, 35.0, 45.0, 55.0, 65.0)):
        errors = dict.fromkeys(ESTIMATORS, 0.5)
        if i == 4:
            errors["median_profile_peak"] = 5.7  # unresolved by the median profile only
        if i == 0:
            errors["depth_fit"] = 4.0  # unresolved headline, resolved median profile
        rows.append(_synthetic_row(f"r{i}", theta, dict.fromkeys(ESTIMATORS, theta), errors,
                                   seed=i))  # fmt: skip
    flat = dict.fromkeys(ESTIMATORS, 0.5)
    rows.append(_synthetic_row("kagome", 30.0, dict.fromkeys(ESTIMATORS, 30.0), flat,
                               in_theta_fit=False, seed=9))  # fmt: skip
    # The flag is the headline's criterion: for the headline estimator they agree.
    for r in rows:
        assert estimator_error(r.phi, r.headline)[1] == headline_phi(r.phi)[3] == r.resolved
    study = relation_study(rows)
    assert study.fits["depth_fit"].labels == ("r1", "r2", "r3", "r4")
    assert study.fits["median_profile_peak"].labels == ("r0", "r1", "r2", "r3")
    assert study.fits["mean_profile_peak"].labels == ("r0", "r1", "r2", "r3", "r4")
    assert [r.label for r in resolved_rows(rows, "depth_fit", resolved_only=False)] == [
        f"r{i}" for i in range(5)
    ]
    # The headline fit takes each row's headline phi where that is resolved (r0's depth fit
    # is not, and its median profile is not its headline).
    assert study.fits["headline"].labels == ("r1", "r2", "r3", "r4")
    for fit in study.fits.values():
        assert fit.b == pytest.approx(1.0, abs=0.05) and "kagome" not in fit.labels
