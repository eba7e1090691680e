"""sqrt(eta) against tan(phi) at every row (isostatic.experiments.eta_relation): the exact lattice
case, the pairing with the headline phi, the z rule and the fit on synthetic rows."""

import math

import numpy as np
import pytest

from isostatic.experiments.eta_relation import (
    EtaRow,
    EtaSettings,
    eta_measured,
    eta_row,
    eta_study,
    law_summary,
    phi_and_eta,
    row_z,
    sqrt_estimate,
)
from isostatic.experiments.phi_estimators import ensemble_phi_estimates
from isostatic.experiments.relation_study import rhombic_ensemble
from isostatic.experiments.stress_ratios import uniform_load_rows, uniform_ratio_bootstrap
from isostatic.forcing import ResponseSettings
from isostatic.resampling import BootstrapEstimate

RESPONSE = ResponseSettings(forcings=6, depths=(3, 4, 5, 6, 7))


@pytest.mark.parametrize("theta", [30.0, 45.0])
def test_a_perfect_rhombic_lattice_has_eta_tan_squared_theta_both_ways(theta):
    """Every bond makes the angle theta with the vertical: any bond stress has sigma_xx /
    sigma_yy = tan^2(theta) exactly, under point loads and under the uniform top load."""
    nets = rhombic_ensemble(theta, 0.0, 400, 2, seed=1, max_depth=7.0)
    _, row, _ = phi_and_eta(nets, EtaSettings(), RESPONSE, seed=1, identity=("t",), n_resamples=10)
    expected = math.tan(math.radians(theta)) ** 2
    for method in ("point", "uniform"):
        assert row.eta[method].estimate == pytest.approx(expected, rel=1e-9)
        assert row.eta[method].unit == "packs" and row.eta[method].n_resamples == 10
    assert row.n_locations >= 3 and not row.notes


def test_disordered_lattice_rows_obey_the_law_and_use_the_rows_own_realisations():
    nets = rhombic_ensemble(40.0, 0.2, 400, 3, seed=2, max_depth=7.0)
    identity = ("relation", "rhombic", "r40")
    phi, eta, _ = phi_and_eta(nets, EtaSettings(), RESPONSE, seed=2, identity=identity,
                              n_resamples=30)  # fmt: skip
    # The phi estimates are those of the plain call: keeping the forces changes nothing.
    alone = ensemble_phi_estimates(nets, RESPONSE, seed=2, identity=identity, n_resamples=30)
    assert phi.estimates["depth_fit"].estimate == alone.estimates["depth_fit"].estimate
    # eta pools exactly the realisations of the phi estimates (no second solve).
    assert eta.n_realisations == phi.n_realisations
    study = eta_study([("r40", "rhombic", phi, eta)])
    rec = study.records[0]
    assert rec["error_unit"] == "packs"
    assert rec["tan_phi"] == pytest.approx(math.tan(math.radians(rec["phi_deg"])))
    for method in ("point", "uniform"):
        assert rec[f"sqrt_eta_{method}"] == pytest.approx(math.sqrt(rec[f"eta_{method}"]))
        assert abs(rec[f"z_{method}"]) < 3.0
    assert set(study.fits) == {"point", "uniform", "point_sequential", "uniform_sequential"}
    assert set(study.fits.values()) == {None}  # one row: no line
    assert "at least 3 rows" in study.failures["uniform"]


def _estimate(value, error, n=200, seed=0):
    """A synthetic BootstrapEstimate over packs: normal resamples of the given spread."""
    draws = np.random.default_rng(seed).normal(value, error, size=n)
    return BootstrapEstimate(value, float(draws.std(ddof=1)), draws, "packs", 10, n, 0)


def test_z_is_the_difference_in_combined_errors_and_nan_without_errors():
    s = sqrt_estimate(_estimate(0.64, 0.01))
    assert s.estimate == pytest.approx(0.8)
    t = type(s)(0.75, 0.03, s.samples, "packs", 10, s.n_resamples, 0)
    assert row_z(s, t) == pytest.approx((0.8 - 0.75) / math.hypot(s.error, 0.03))
    flat = type(s)(0.8, 0.0, s.samples, "packs", 10, s.n_resamples, 0)
    assert math.isnan(row_z(flat, type(s)(0.8, 0.0, s.samples, "packs", 10, 200, 0)))
    negative = sqrt_estimate(_estimate(-0.1, 0.01))
    assert math.isnan(negative.estimate)


def _synthetic_rows(slope, n=5):
    """Rows with tan(phi) over [0.5, 1.5] and eta = (slope tan phi)^2, as study inputs."""
    from isostatic.experiments.phi_estimators import PhiEstimates
    from isostatic.observables.light_cone import ResponseTail

    tail = ResponseTail(3.0, 0.1, 10, 100, "k", 0.1, 0.2, False, "c")
    rows = []
    for i, tan in enumerate(np.linspace(0.5, 1.5, n)):
        phi_deg = math.degrees(math.atan(tan))
        names = ("mean_profile_peak", "median_profile_peak", "trimmed_mean_profile_peak",
                 "realisation_peak_median", "depth_fit")  # fmt: skip
        est = {k: _estimate(phi_deg, 0.5, seed=i) for k in names}
        phi = PhiEstimates(est, dict.fromkeys(names, 0.1), dict.fromkeys(names, "ok"), tail,
                           5.0, 10, 100, {"depth_fit_chi2_dof": 1.0})  # fmt: skip
        eta = {m: _estimate((slope * tan) ** 2, 0.01, seed=10 + i) for m in ("point", "uniform")}
        rows.append((f"row {i}", "sequential", phi, EtaRow(eta, 10, 100, 20, {})))
    return rows


def test_the_fit_recovers_the_law_and_the_summary_says_where_it_holds():
    study = eta_study(_synthetic_rows(1.0))
    fit = study.fits["uniform"]
    assert fit.error_unit == "packs" and fit.x.size == 5
    assert fit.a == pytest.approx(0.0, abs=0.05) and fit.b == pytest.approx(1.0, abs=0.05)
    assert study.fits["uniform_sequential"].b == pytest.approx(fit.b)  # all rows sequential
    summary = law_summary(study)["uniform"]
    assert len(summary["rows_within"]) == 5 and summary["rows_beyond"] == []
    broken = eta_study(_synthetic_rows(1.5))
    assert broken.fits["point"].b == pytest.approx(1.5, abs=0.05)
    beyond = law_summary(broken)["point"]
    assert "row 4" in beyond["rows_beyond"] and beyond["fit_b_minus_1_sigma"] > 2.0
    assert all(abs(r["z_point"]) >= 2.0 for r in broken.records if not r["holds_point"])


def test_uniform_ratio_bootstrap_is_the_null_stress_uniform_block():
    uni = np.random.default_rng(3).normal(1.0, 0.1, size=(6, 2, 2, 2)) + np.eye(2)
    rows = uniform_load_rows(uni, [0.0, 15.0], 50, np.random.default_rng(7))
    est = uniform_ratio_bootstrap(uni, 50, np.random.default_rng(7))
    assert est.unit == "packs" and est.samples.shape == (50, 2)
    assert [r["ratio_xx_stderr"] for r in rows] == pytest.approx(list(est.error))
    assert [r["ratio_xx"] for r in rows] == pytest.approx(list(est.estimate))


def test_ratio_block_samples_are_the_resamples_of_its_eta_error():
    from types import SimpleNamespace

    from isostatic.experiments.stress_ratios import bootstrap_means, ratio_block
    from isostatic.observables.stress_maps import StressSum

    rng = np.random.default_rng(5)
    sigma = np.array([[0.8, 0.05], [0.05, 1.0]])
    packs = [
        StressSum(sigma * rng.normal(1.0, 0.1, size=(6, 1, 1)) + rng.normal(0, 0.02, (6, 2, 2)),
                  np.ones(6, dtype=np.int64))
        for _ in range(5)
    ]  # fmt: skip
    s = SimpleNamespace(min_sigma_yy_z=1.0, min_sigma_yy_fraction=0.01,
                        branch_min_sigma_yy_fraction=0.001, zero_shear_tol=0.05)  # fmt: skip
    boot = bootstrap_means(packs, 40, np.random.default_rng(1))
    mean = sum(p.total for p in packs) / 5
    points = np.zeros((6, 2)) + np.arange(6)[:, None]
    block = ratio_block(points, mean, s, boot=boot, samples=True)
    samples = block["eta_bootstrap_samples"]
    assert samples.shape == (40,)
    assert block["eta_bootstrap_stderr"] == pytest.approx(samples.std(ddof=1))
    assert "eta_bootstrap_samples" not in ratio_block(points, mean, s, boot=boot)


def test_packs_whose_factorisation_failed_are_left_out():
    import dataclasses

    from isostatic.observables.realisations import common_x_range, pack_responses

    nets = rhombic_ensemble(45.0, 0.2, 300, 3, seed=3, max_depth=7.0)
    x_range = common_x_range(nets, RESPONSE.bin_width)
    responses = [
        pack_responses(n, [int(np.argmax(n.positions[:, 1]))], RESPONSE, x_range, i,
                       keep_forces=True)
        for i, n in enumerate(nets)
    ]  # fmt: skip
    responses[1] = dataclasses.replace(responses[1], forces=None)  # as after a failed pack
    row = eta_row(nets, responses, EtaSettings(), seed=1, identity=("t",), n_resamples=10)
    assert row.n_packs == 2 and row.n_realisations == 2
    assert "uniform" in row.notes  # no extra load solved: the uniform method says so
    assert np.isnan(row.eta["uniform"].estimate)


def test_a_row_whose_eta_has_no_square_root_in_its_resamples_leaves_that_fit():
    """eta <= 0 in more than 5 % of the pack resamples, or an error above the value (a few
    packs set it), is not measured: the row is out of that method's fit, which then keeps every
    replicate, and it is in neither list of where the law holds."""
    assert eta_measured(_estimate(0.64, 0.01)) == (True, "")
    ok, why = eta_measured(_estimate(0.05, 0.05))  # about 16 % of resamples below 0
    assert not ok and "pack resamples" in why
    assert not eta_measured(_estimate(-0.1, 0.01))[0]
    wild = _estimate(4.0, 1.0)
    wild = type(wild)(4.0, 6.0, np.abs(wild.samples), "packs", 10, wild.n_resamples, 0)
    ok, why = eta_measured(wild)  # all resamples positive, but the error exceeds the value
    assert not ok and "few packs" in why
    rows = _synthetic_rows(1.0, n=6)
    label, family, phi, eta = rows[5]
    rows[5] = (label, family, phi, EtaRow({**eta.eta, "uniform": _estimate(0.05, 0.05)},
                                          10, 100, 20, {}))  # fmt: skip
    study = eta_study(rows)
    assert "row 5" not in study.fits["uniform"].labels and "row 5" in study.fits["point"].labels
    assert study.fits["uniform"].n_failed == 0
    record = study.records[5]
    assert not record["measured_uniform"] and record["not_measured_uniform"]
    summary = law_summary(study)["uniform"]
    assert "row 5" in summary["rows_unmeasured"] and "row 5" not in summary["rows_beyond"]
