"""The angle-table row in memory: <theta> by the paper's rules, phi by named estimators with
errors from a bootstrap over packs, and the figure data of the response map."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from isostatic.errors import InsufficientDataError
from isostatic.experiments.angle_table import (
    DEPTH_FIT_ESTIMATOR,
    PAPER_VALUES,
    PHI_ESTIMATOR,
    TABLE_COLUMNS,
    angle_table_markdown,
    angle_table_row,
    phi_estimates,
    phi_label,
    response_map,
    stack_pack_responses,
)
from isostatic.experiments.light_cones import error_unit, pack_light_cone, pack_light_cone_depths
from isostatic.network import minimum_image
from isostatic.observables.light_cone import light_cone_angle, light_cone_depths
from isostatic.packs.sequential import sequential

DEPTH = 5.0


def bidisperse(seed: int):
    return sequential(n_beads=80, width=9.0, alpha=1.4, dispersity="bidisperse", seed=seed)


def point(dispersity: str, alpha: float):
    pid = f"sequential/{dispersity}_alpha{alpha}_N80"
    params = {"dispersity": dispersity, "alpha": alpha, "n_beads": 80}
    return SimpleNamespace(id=pid, family="sequential", parameters=params)


def synthetic_responses(phi_deg, *, r=60, per_pack=10, seed=0, pack_shift=0.0, noise=0.05):
    """G_y profiles at DEPTH with two Gaussian peaks at +-(DEPTH tan(phi) + pack shift)."""
    rng = np.random.default_rng(seed)
    x = np.arange(-10.0, 10.01, 0.5)
    x0 = DEPTH * math.tan(math.radians(phi_deg))
    prof = np.zeros((r, x.size, 2))
    for p in range(r // per_pack):
        s = x0 + pack_shift * rng.standard_normal()
        base = -(np.exp(-((x - s) ** 2) / 0.8) + np.exp(-((x + s) ** 2) / 0.8)) / 2.0
        rows = slice(p * per_pack, (p + 1) * per_pack)
        prof[rows, :, 1] = base + noise * rng.standard_normal((per_pack, x.size))
    responses = {"profiles": prof, "bin_centres": x,
                 "pack_index": np.repeat(np.arange(r // per_pack), per_pack)}  # fmt: skip
    return responses, {"depth": DEPTH, "bin_width": 0.5}


def test_row_in_memory_has_the_papers_angles_and_named_estimators():
    nets_bi = [bidisperse(s) for s in (1, 2)]
    nets_poly = [
        sequential(n_beads=80, width=9.0, alpha=2.0, dispersity="polydisperse", seed=s)
        for s in (1, 2)
    ]
    resp_bi, attrs = synthetic_responses(40.0)
    resp_poly, _ = synthetic_responses(30.0, seed=1)
    scalars = {"packing_fraction": np.array([n.info["packing_fraction"] for n in nets_bi])}
    bi = angle_table_row(point("bidisperse", 1.4), nets_bi, resp_bi, attrs, seed=3,
                         scalars=scalars)  # fmt: skip
    poly = angle_table_row(point("polydisperse", 2.0), nets_poly, resp_poly, attrs, seed=3)
    assert set(bi) == set(TABLE_COLUMNS)

    # <theta> recomputed inline from positions (not with the angles module the row calls):
    # contacts without a fixed end; polydisperse: the folded angle arccos|n_y| of every
    # contact; bidisperse: for every contact end at a large bead (radius above the midpoint of
    # the pack's free radii) whose partner lies below, the angle from the downward vertical.
    def inline_theta(net, large_only):
        c = net.contacts[~net.fixed[net.contacts].any(axis=1)]
        d = minimum_image(net.positions[c[:, 1]] - net.positions[c[:, 0]], net.box, net.periodic)
        theta = np.degrees(np.arccos(np.abs(d[:, 1]) / np.linalg.norm(d, axis=1)))
        if not large_only:
            return theta.mean()
        r = net.radii[~net.fixed]
        large = net.radii > 0.5 * (r.min() + r.max())
        # End 0 goes down to end 1 when d_y < 0, end 1 down to end 0 when d_y > 0.
        down = np.concatenate([large[c[:, 0]] & (d[:, 1] < 0), large[c[:, 1]] & (d[:, 1] > 0)])
        return np.concatenate([theta, theta])[down].mean()

    assert bi["theta_mean_deg"] == pytest.approx(
        np.mean([inline_theta(n, True) for n in nets_bi]), abs=1e-9
    )
    assert bi["theta_rule"] == "large-bead downward contacts"
    assert poly["theta_mean_deg"] == pytest.approx(
        np.mean([inline_theta(n, False) for n in nets_poly]), abs=1e-9
    )
    assert poly["theta_rule"] == "all contacts"
    assert bi["phi_status"] == "two_peaks"
    # Fixed tolerance from the synthetic responses: the three-point parabola on these Gaussian
    # peaks (std 0.63, bins 0.5) is biased by at most 0.12 deg (noise-free), and the noise
    # (0.05 per bin, 60 realisations) moves phi by ~0.06 deg (1 sigma): 0.12 + 5 x 0.06 < 0.5.
    assert abs(bi["phi_deg"] - 40.0) < 0.5
    assert abs(poly["phi_deg"] - 30.0) < 0.5
    assert bi["packs"] == 2 and bi["realisations"] == 60 and bi["N"] == 80
    assert (bi["paper_theta_deg"], bi["paper_phi_deg"]) == (43.4, 40.0)
    assert poly["paper_phi_deg"] == PAPER_VALUES[("sequential", "polydisperse", 2.0)][2]
    assert bi["packing_fraction"] == pytest.approx(scalars["packing_fraction"].mean())
    assert math.isnan(poly["packing_fraction"])  # no scalars given: unknown, not zero
    # The headline is named, and its error names its unit (6 packs of 10 realisations).
    assert bi["phi_estimator"] == "depth-5 mean-profile peak"
    assert bi["phi_error_unit"] == "packs"
    # No multi-depth profiles: the depth fit is absent, not invented.
    assert math.isnan(bi["phi_depths_deg"]) and bi["phi_depths_used"] == ""
    md = angle_table_markdown([bi, poly])
    assert md.count("\n| sequential |") == 2 and "43.4 +- 0.6" in md
    assert "depth-5 mean-profile peak (error over packs)" in md


def test_pack_bootstrap_sees_the_correlation_the_realisation_bootstrap_misses():
    # Every realisation of a pack shares its peak shift (std 0.5 diameters at depth 5: ~3.4 deg
    # per pack) and the per-row noise is small: resampling packs sees 3.4 / sqrt(6) ~ 1.4 deg;
    # resampling rows only moves the packs' weights (std of a pack's share sqrt(1/60) against
    # 1/6 per pack), i.e. sqrt(10 realisations per pack) = 3.2x less.
    resp, _ = synthetic_responses(40.0, pack_shift=0.5, noise=0.01, seed=4)
    x, g, packs = resp["bin_centres"], resp["profiles"], resp["pack_index"]
    by_packs = pack_light_cone(g, x, DEPTH, packs, rng=np.random.default_rng(1))
    by_rows = light_cone_angle(g, x, DEPTH, seed=np.random.default_rng(1))
    assert by_packs.phi == light_cone_angle(g, x, DEPTH, n_bootstrap=0).phi  # same estimate
    assert by_packs.bootstrap_std > 2.0 * by_rows.bootstrap_std
    assert 0.5 < by_packs.bootstrap_std < 4.0
    assert by_packs.phi_error == pytest.approx(math.hypot(by_packs.bootstrap_std,
                                                          by_packs.resolution))  # fmt: skip
    assert by_packs.n_bootstrap == 200 and by_packs.single_peak_fraction == 0.0
    # Independent realisations (no pack shift): both units agree within the bootstrap's own
    # scatter (200 resamples: ~5 %; 6 packs of 10 against 60 rows: a factor ~1.3 at most).
    resp, _ = synthetic_responses(40.0, noise=0.3, seed=5)
    g = resp["profiles"]
    a = pack_light_cone(g, x, DEPTH, resp["pack_index"], rng=np.random.default_rng(2))
    b = light_cone_angle(g, x, DEPTH, seed=np.random.default_rng(2))
    assert 0.6 < a.bootstrap_std / b.bootstrap_std < 1.6


def test_one_pack_is_resampled_by_realisations_and_says_so():
    resp, _ = synthetic_responses(40.0, r=10, per_pack=10)
    x, g = resp["bin_centres"], resp["profiles"]
    assert error_unit(resp["pack_index"]) == "realisations" and error_unit(None) == "realisations"
    assert error_unit(np.array([0, 0, 1])) == "packs"
    one = pack_light_cone(g, x, DEPTH, resp["pack_index"], rng=np.random.default_rng(3))
    lib = light_cone_angle(g, x, DEPTH, seed=np.random.default_rng(3))
    assert one == lib


def multi_depth(phi_deg, *, n_packs=12, per_pack=10, tan_jitter=0.08, seed=5):
    rng = np.random.default_rng(seed)
    x = np.arange(-12.0, 12.0 + 1e-9, 0.5)
    depths = np.array([3.0, 5.0, 7.0, 9.0])
    rows = []
    for _ in range(n_packs):
        t = math.tan(math.radians(phi_deg)) * (1 + tan_jitter * rng.standard_normal())
        for _ in range(per_pack):
            prof = np.zeros((depths.size, x.size, 2))
            for j, d in enumerate(depths):
                s = d * t
                prof[j, :, 1] = -(np.exp(-((x - s) ** 2) / 2) + np.exp(-((x + s) ** 2) / 2))
                prof[j, :, 1] += 0.3 * rng.standard_normal(x.size)
            rows.append(prof)
    return np.array(rows), x, depths, np.repeat(np.arange(n_packs), per_pack)


def test_depth_fit_with_errors_over_packs():
    multi, x, depths, packs = multi_depth(30.0)
    fit = pack_light_cone_depths(multi, x, depths, packs, rng=np.random.default_rng(4))
    rows = light_cone_depths(multi, x, depths, seed=np.random.default_rng(4), n_bootstrap=100)
    plain = light_cone_depths(multi, x, depths, n_bootstrap=0)
    assert fit.used.all() and fit.n_bootstrap == 100
    # Same peak positions as the library; the value is the library's fit without a bootstrap
    # (every depth weighted by the bin resolution), the pack bootstrap sets only the errors.
    np.testing.assert_array_equal(fit.x_peak, rows.x_peak)
    assert fit.phi == plain.phi and fit.slope == plain.slope
    # 12 packs with a slope jitter of 8 %: slope error ~ 0.58 x 0.08 / sqrt(12) = 0.013, i.e.
    # ~0.6 deg; the fitted angle is within 4 of those of 30 deg.
    assert abs(fit.phi - 30.0) < 2.5
    assert fit.slope_bootstrap_std > 1.2 * rows.slope_bootstrap_std
    spread = math.sqrt(fit.phi_error**2 - plain.phi_error**2)  # plain: the bin resolution only
    assert 0.3 < spread < 1.5
    assert fit.slope_error == pytest.approx(math.hypot(fit.slope_bootstrap_std,
                                                       fit.slope_resolution))  # fmt: skip


def test_the_table_and_the_headline_rule_share_one_depth_fit():
    # One peak-vs-depth estimator: the table's depth fit and phi_estimators' depth_fit give the
    # same value on the same realisations.
    from isostatic.experiments.phi_estimators import compare_phi_estimators

    multi, x, depths, packs = multi_depth(30.0)
    fit = pack_light_cone_depths(multi, x, depths, packs, rng=np.random.default_rng(4))
    offsets = np.concatenate([[0], np.cumsum(np.bincount(packs))])
    est = compare_phi_estimators(
        multi[:, 1], multi, offsets, x, depths[1], depths, bin_width=0.5,
        rng=np.random.default_rng(4), n_resamples=20,
    )  # fmt: skip
    assert est.estimates["depth_fit"].estimate == fit.phi


def test_estimator_labels_and_the_response_map():
    assert phi_label(PHI_ESTIMATOR, depth=5.0) == "depth-5 mean-profile peak"
    assert phi_label(PHI_ESTIMATOR, depth=5.0, statistic="median") == "depth-5 median-profile peak"
    assert (phi_label(DEPTH_FIT_ESTIMATOR, depths=[3.0, 6.0, 12.0])
            == "peak-vs-depth fit, mean profile, depths 3-12")  # fmt: skip
    with pytest.raises(ValueError, match="unknown"):
        phi_label("eyeballed")
    multi, x, depths, packs = multi_depth(30.0, n_packs=6)
    responses = {"profiles": multi[:, 1], "depth_profiles": multi, "depths": depths,
                 "bin_centres": x, "pack_index": packs}  # fmt: skip
    pt = SimpleNamespace(id="lattice/diagonal_beta0.2_N100", family="lattice",
                         parameters={"kind": "diagonal", "beta": 0.2, "n_beads": 100})  # fmt: skip
    rmap = response_map(pt, [], responses, {"depth": 5.0, "bin_width": 0.5}, seed=1)
    # Gaussian additive noise: no heavy tail, the mean is the statistic.
    assert rmap.statistic == "mean" and not rmap.dominated
    assert rmap.estimator == "peak-vs-depth fit, mean profile, depths 3-9"
    assert rmap.error_unit == "packs" and rmap.paper_phi == 45.0
    assert abs(rmap.fit.phi - 30.0) < 2.5
    # The mean map prints the table's depth_fit: same value, same error (pack resamples of the
    # headline estimates and the bin resolution in quadrature), not a second bootstrap.
    attrs = {"point_id": pt.id, "depth": 5.0, "bin_width": 0.5}
    est = phi_estimates(responses, attrs, np.ones(len(packs), bool), 1, "diagonal")
    assert rmap.fit.phi == est.estimates["depth_fit"].estimate
    assert rmap.fit.phi_error == pytest.approx(
        math.hypot(est.estimates["depth_fit"].error, est.resolution["depth_fit"]), rel=1e-12)
    one_depth = phi_label(DEPTH_FIT_ESTIMATOR, depths=[3.0])
    assert one_depth == "peak-vs-depth fit, mean profile, depth 3"
    with pytest.raises(InsufficientDataError, match="depth_profiles"):
        response_map(pt, [], {"profiles": multi[:, 1]}, {"depth": 5.0, "bin_width": 0.5}, seed=1)


def test_stack_pack_responses_keeps_the_ok_realisations_of_every_pack():
    from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
    from isostatic.observables.realisations import common_x_range, pack_responses
    from isostatic.seeding import derive_rng

    nets = [bidisperse(s) for s in (1, 2)]
    settings = ResponseSettings(depth=3.0, bin_width=0.5, strip_height=1.0, forcings=3)
    x_range = common_x_range(nets, 0.5)
    packs = []
    for p, net in enumerate(nets):
        beads = choose_forcings(forcing_candidates(net, settings), 3, derive_rng(5, "t", p))
        packs.append(pack_responses(net, beads, settings, x_range, pack_index=p))
    responses, attrs = stack_pack_responses(packs, 3.0)
    n_ok = sum(s == "ok" for pr in packs for s in pr.status)
    assert responses["profiles"].shape[0] == n_ok and n_ok >= 4
    assert sorted(set(responses["pack_index"].tolist())) == [0, 1]
    np.testing.assert_allclose(np.diff(responses["bin_centres"]), 0.5)
    assert attrs == {"depth": 3.0, "bin_width": packs[0].bin_width}
    row = angle_table_row(point("bidisperse", 1.4), nets, responses, attrs, seed=2)
    # A real downward point force: the mean G_y is compressive and the row has a finite phi.
    assert responses["profiles"][:, :, 1].sum() < 0 and math.isfinite(row["phi_deg"])
    assert row["phi_error_unit"] == "packs" and row["realisations"] == n_ok


def test_estimates_computed_once_give_the_same_row_and_are_the_ones_used():
    # The light-cone job computes a point's estimates once; the table row, the figures and the
    # relation study take them. Handed in, they give the row computed in place to the bit, and
    # it is the handed-in estimates that the headline prints (not a second bootstrap).
    import dataclasses

    from isostatic.experiments.angle_table import point_light_cone, point_phi_estimates

    multi, x, depths, packs = multi_depth(30.0, n_packs=6)
    responses = {"profiles": multi[:, 1], "depth_profiles": multi, "depths": depths,
                 "bin_centres": x, "pack_index": packs}  # fmt: skip
    pt = SimpleNamespace(id="lattice/diagonal_beta0.2_N100", family="lattice",
                         parameters={"kind": "diagonal", "beta": 0.2, "n_beads": 100})  # fmt: skip
    from isostatic.packs.lattices import lattice
    from isostatic.seeding import derive_rng

    nets = [lattice("diagonal", 100, 0.2, derive_rng(1, "diag", p)) for p in range(6)]
    attrs = {"depth": 5.0, "bin_width": 0.5}
    est = point_phi_estimates(pt, nets, responses, attrs, seed=1)
    made = point_light_cone(pt, nets, responses, attrs, seed=1)
    for name, e in est.estimates.items():  # the same pack resamples: the same samples
        np.testing.assert_array_equal(made.estimates.estimates[name].samples, e.samples)
    here = angle_table_row(pt, nets, responses, attrs, seed=1)
    given = angle_table_row(pt, nets, responses, attrs, seed=1, estimates=est)
    assert set(here) == set(given)
    for key, value in here.items():
        assert given[key] == value or (value != value and given[key] != given[key]), key
    name = here["phi_headline_estimator"]
    moved = dataclasses.replace(
        est.estimates[name], estimate=est.estimates[name].estimate + 1.0
    )
    shifted = dataclasses.replace(est, estimates={**est.estimates, name: moved})
    row = angle_table_row(pt, nets, responses, attrs, seed=1, estimates=shifted)
    assert row["phi_headline_deg"] == here["phi_headline_deg"] + 1.0
    assert made.figure.headline["phi_deg"] == here["phi_headline_deg"]
