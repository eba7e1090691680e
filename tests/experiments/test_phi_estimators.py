"""Every phi estimator on rhombic lattices (phi = bond angle) and the headline rule."""

import numpy as np
import pytest

from isostatic.experiments.phi_estimators import (
    ESTIMATORS,
    compare_phi_estimators,
    headline_phi,
)
from isostatic.forcing import ResponseSettings
from isostatic.observables.realisations import common_x_range, pack_responses
from isostatic.packs.rhombic import rhombic_lattice


def _ensemble(theta, beta, packs=4, forcings=8):
    settings = ResponseSettings(forcings=forcings, depths=(3, 4, 5, 6, 7, 8))
    width = 2.6 * 8 * np.tan(np.radians(theta))
    nets = [rhombic_lattice(theta, 900, beta, seed=s, width=width) for s in range(packs)]
    x_range = common_x_range(nets, settings.bin_width)
    rows, depth_rows, offsets = [], [], [0]
    for i, net in enumerate(nets):
        top = np.argsort(net.positions[:, 1])[-net.info["columns"] :][:forcings]
        r = pack_responses(net, top, settings, x_range, i, depths=settings.depths)
        rows.append(r.profiles[r.ok])
        depth_rows.append(r.depth_profiles[r.ok])
        offsets.append(offsets[-1] + int(r.ok.sum()))
    centres = 0.5 * (r.bin_edges[1:] + r.bin_edges[:-1])
    return compare_phi_estimators(
        np.concatenate(rows), np.concatenate(depth_rows), np.array(offsets), centres, 5.0,
        np.array(settings.depths), bin_width=settings.bin_width,
        rng=np.random.default_rng(0), n_resamples=60,
    )  # fmt: skip


@pytest.mark.parametrize("theta", [30.0, 50.0])
def test_every_estimator_finds_the_bond_angle_of_a_lattice(theta):
    est = _ensemble(theta, 0.2)
    assert set(est.estimates) == set(ESTIMATORS)
    for name in ESTIMATORS:
        e = est.estimates[name]
        assert e.unit == "packs" and e.n_units == 4
        # Bin quantisation at depth 5 (bins 0.5): a few degrees at most.
        assert e.estimate == pytest.approx(theta, abs=3.0), name
    name, phi, error, resolved, why = headline_phi(est)
    assert name == "depth_fit", why
    assert phi == pytest.approx(theta, abs=1.0)
    assert resolved and error > 0


def test_heavy_tails_switch_the_headline_to_a_robust_estimator():
    est = _ensemble(45.0, 0.2)
    heavy = type(est.tail)(**{**est.tail.__dict__, "alpha": 1.2, "dominated": True})
    name, *_ = headline_phi(type(est)(**{**est.__dict__, "tail": heavy}))
    assert name in ("median_profile_peak", "trimmed_mean_profile_peak")


def test_packs_needed_for_a_3_degree_headline():
    # The pack-bootstrap part of the error falls like P^-1/2, the bin resolution does not.
    import dataclasses

    from isostatic.experiments.phi_estimators import packs_for_resolution
    from isostatic.resampling import BootstrapEstimate

    base = _ensemble(30.0, 0.3)
    name = headline_phi(base)[0]

    def with_error(boot, res):
        e = base.estimates[name]
        est = {**base.estimates, name: dataclasses.replace(e, error=boot)}
        return dataclasses.replace(base, estimates=est, resolution={**base.resolution, name: res})

    assert isinstance(base.estimates[name], BootstrapEstimate) and base.n_packs == 4
    # boot 6 deg, resolution 0: 4 packs x (6 / 3)^2 = 16 packs.
    assert packs_for_resolution(with_error(6.0, 0.0)) == 16.0
    # resolution 1.8: 4 x 36 / (9 - 3.24) = 25 packs.
    assert packs_for_resolution(with_error(6.0, 1.8)) == 25.0
    assert packs_for_resolution(with_error(6.0, 3.0)) == float("inf")


def test_a_record_gives_the_estimates_back_to_the_bit_through_json_text():
    # The light-cone job writes a point's estimates once and the table and the relation study
    # read them: every value, NaN resamples and the pack-bootstrap samples included, must come
    # back exactly (the relation fits pair samples by resample index).
    import dataclasses
    import json

    from isostatic.errors import InvalidArgumentError
    from isostatic.experiments.phi_estimators import (
        phi_estimates_from_record,
        phi_estimates_record,
    )

    est = _ensemble(40.0, 0.3, packs=3, forcings=4)
    e = est.estimates["median_profile_peak"]
    samples = e.samples.copy()
    samples[::7] = np.nan  # failed resamples, as the store keeps them
    est = dataclasses.replace(est, estimates={**est.estimates, "median_profile_peak":
                                              dataclasses.replace(e, samples=samples)})  # fmt: skip
    back = phi_estimates_from_record(json.loads(json.dumps(phi_estimates_record(est))))
    assert back.status == est.status and back.tail == est.tail and back.extra == est.extra
    assert back.resolution == est.resolution and back.n_packs == est.n_packs == 3
    for name in ESTIMATORS:
        a, b = est.estimates[name], back.estimates[name]
        assert (a.unit, a.n_units, a.n_resamples, a.n_failed) == (
            b.unit, b.n_units, b.n_resamples, b.n_failed)  # fmt: skip
        assert np.array_equal([a.estimate, a.error], [b.estimate, b.error], equal_nan=True)
        assert b.samples.dtype == np.float64
        np.testing.assert_array_equal(a.samples, b.samples)  # NaN where NaN
    assert headline_phi(back) == headline_phi(est)
    assert phi_estimates_from_record(phi_estimates_record(None)) is None
    with pytest.raises(InvalidArgumentError, match="phi-estimates record"):
        phi_estimates_from_record({"estimates": {}, "resolution": {}})
    wrong = phi_estimates_record(est)
    wrong["estimates"] = {"eyeballed": wrong["estimates"]["depth_fit"]}
    with pytest.raises(InvalidArgumentError, match="eyeballed"):
        phi_estimates_from_record(wrong)
