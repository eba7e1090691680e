"""All responses of one pack (isostatic.experiments.responses), in memory: the seeded forcing
choice, boundary preparations and their failures, the tally against the failure rate and the
table of store arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic.errors import IsostaticError
from isostatic.experiments.responses import (
    ensemble_responses,
    network_summary,
    pack_experiments,
    pack_task,
    response_arrays,
    tally_responses,
)
from isostatic.floors.preparations import ISOTROPIC_PREPARE
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.observables.realisations import common_x_range, pack_responses
from isostatic.packs.sequential import sequential
from isostatic.seeding import derive_rng


def small_pack(seed: int = 1, n: int = 80, width: float = 9.0):
    return sequential(n_beads=n, width=width, alpha=1.4, dispersity="bidisperse", seed=seed)


SETTINGS = ResponseSettings(depth=3.0, bin_width=0.5, strip_height=1.0, forcings=3)


def refuse(network):
    raise IsostaticError("no boundary here (test)")


def test_pack_task_draws_its_forcings_from_the_seed_and_the_identity():
    net = small_pack()
    x_range = common_x_range([net], 0.5)
    res = pack_task(net, SETTINGS, x_range, 4, 11, ("seq/p",), None)
    # The forcing beads are the seeded draw of derive_rng(seed, "response", *identity, pack).
    expected = choose_forcings(
        forcing_candidates(net, SETTINGS), 3, derive_rng(11, "response", "seq/p", 4)
    )
    np.testing.assert_array_equal(res.forcing_bead, expected)
    assert res.status == ("ok",) * 3 and res.pack_index == 4
    # Same responses as the library's per-pack computation at those beads (bit-identical).
    direct = pack_responses(net, expected, SETTINGS, x_range, 4)
    np.testing.assert_array_equal(res.profiles, direct.profiles)
    # A downward unit force: compressive G_y, force balance to round-off.
    assert np.all(res.integral[:, 1] < 0) and np.all(res.residual < 1e-12)
    again = pack_task(net, SETTINGS, x_range, 4, 11, ("seq/p",), None)
    other = pack_task(net, SETTINGS, x_range, 5, 11, ("seq/p",), None)
    np.testing.assert_array_equal(again.profiles, res.profiles)
    assert not np.array_equal(other.forcing_bead, res.forcing_bead)


def test_a_pack_too_shallow_or_unpreparable_is_one_failed_realisation():
    shallow = small_pack(n=20)
    x_range = common_x_range([shallow], 0.5)
    res = pack_task(shallow, SETTINGS, x_range, 2, 1, ("p",), None)
    assert res.status == ("no_candidate",) and not res.ok.any()
    failed = pack_task(small_pack(), SETTINGS, x_range, 3, 1, ("p",), refuse)
    assert failed.status[0].startswith("boundary_failed") and "(test)" in failed.status[0]


def test_pack_experiments_runs_each_experiment_and_summarises_the_prepared_network(
    small_jammed_pack,
):
    net = small_jammed_pack
    settings = ResponseSettings(depth=2.0, forcings=2, rule="interior", floor_margin=0.5)
    x_range = common_x_range([net], settings.bin_width)
    experiments = [
        (("iso", "floor"), ISOTROPIC_PREPARE["floor"]),
        (("iso", "x"), refuse),
        (("iso", "ceiling"), ISOTROPIC_PREPARE["ceiling"]),
    ]
    (floor, floor_summary), (bad, bad_summary), (_, ceiling_summary) = pack_experiments(
        net, settings, x_range, 0, 5, experiments
    )
    assert bad_summary is None and bad.status[0].startswith("boundary_failed")
    prepared = ISOTROPIC_PREPARE["floor"](net)
    assert floor_summary == network_summary(prepared)
    # The floor cut of an isostatic jammed pack: Z = 2 n / N close to 4 over all beads.
    assert floor_summary["coordination"] == pytest.approx(4.0, abs=0.2)
    # The floor cut only cuts contact ends; the hard ceiling fixes the boundary beads.
    assert floor_summary["n_free"] == prepared.n_beads == net.n_beads
    assert ceiling_summary["n_free"] < ceiling_summary["n_beads"] == net.n_beads
    same = pack_task(prepared, settings, x_range, 0, 5, ("iso", "floor"), None)
    np.testing.assert_array_equal(floor.profiles, same.profiles)
    # Floppy floor-cut packs are forced with clusters of at least one bead, all balanced.
    ok = floor.ok
    assert ok.any() and np.all(floor.cluster_beads[ok] >= 1)
    assert np.all(floor.residual[ok] < 1e-8)


def test_tally_counts_failures_and_skips_only_when_no_pack_has_a_candidate():
    net = small_pack()
    x_range = common_x_range([net], 0.5)
    good = pack_task(net, SETTINGS, x_range, 0, 1, ("p",), None)
    shallow = pack_task(small_pack(n=20), SETTINGS, x_range, 1, 1, ("p",), None)
    summaries = [network_summary(net)]
    tally = tally_responses([good, shallow], summaries, SETTINGS, allow_skip=True)
    assert (tally.n_attempted, tally.n_failed) == (4, 1)
    assert tally.failure_rate == pytest.approx(0.25) and tally.failure_kinds == ("no_candidate",)
    assert tally.skipped == "" and tally.exceeds(0.2) and not tally.exceeds(0.25)
    assert tally.mean_coordination == pytest.approx(2 * net.n_contacts / net.n_beads)
    assert tally.mean_contacts == net.n_contacts
    only_shallow = tally_responses([shallow], [], SETTINGS, allow_skip=True)
    assert "too small" in only_shallow.skipped and not only_shallow.exceeds(0.0)
    assert only_shallow.mean_coordination is None and only_shallow.mean_contacts is None
    # Without allow_skip the same packs are a failure, not a skip.
    strict = tally_responses([shallow], [], SETTINGS)
    assert strict.skipped == "" and strict.failure_rate == 1.0 and strict.exceeds(0.5)


def test_response_arrays_hold_ok_rows_and_failures_apart():
    net = small_pack()
    x_range = common_x_range([net], 0.5)
    settings = ResponseSettings(depth=3.0, forcings=3, depths=(2.0, 4.0))
    good = pack_task(net, settings, x_range, 6, 1, ("p",), None)
    shallow = pack_task(small_pack(n=20), settings, x_range, 9, 1, ("p",), None)
    arrays = response_arrays([good, shallow])
    nbins = good.bin_edges.size - 1
    assert arrays["profiles"].shape == (3, nbins, 2)
    np.testing.assert_array_equal(arrays["profiles"], good.profiles)
    assert arrays["pack_index"].tolist() == [6, 6, 6]
    assert arrays["status"].tolist() == ["ok"] * 3
    assert arrays["failures/pack_index"].tolist() == [9]
    assert arrays["failures/status"].tolist() == ["no_candidate"]
    # No load was built on the shallow pack: its floppy projection is unknown.
    assert math.isnan(arrays["failures/point_projection"][0])
    np.testing.assert_allclose(
        arrays["bin_centres"], 0.5 * (good.bin_edges[1:] + good.bin_edges[:-1])
    )
    assert arrays["depths"].tolist() == [2.0, 4.0]
    assert arrays["depth_profiles"].shape == (3, 2, nbins, 2)
    none_ok = response_arrays([shallow])
    assert none_ok["profiles"].shape == (0, nbins, 2) and none_ok["method"].shape == (0,)
    with pytest.raises(ValueError, match="at least one"):
        response_arrays([])


def test_ensemble_responses_is_the_per_pack_task_on_every_pack_with_common_bins():
    nets = [small_pack(seed=s) for s in (1, 2)] + [small_pack(seed=3, n=20)]
    experiments = [(("seq/p",), None), (("seq/p", "refused"), refuse)]
    point, refused = ensemble_responses(nets, SETTINGS, 11, experiments, pack_index=[4, 5, 6])
    x_range = common_x_range(nets, SETTINGS.bin_width)
    for net, p, got in zip(nets, (4, 5, 6), point.results, strict=True):
        alone = pack_task(net, SETTINGS, x_range, p, 11, ("seq/p",), None)
        assert got.pack_index == p and got.status == alone.status
        np.testing.assert_array_equal(got.profiles, alone.profiles)
    # Two deep packs with three realisations each, one shallow pack without a candidate.
    assert (point.tally.n_attempted, point.tally.n_failed) == (7, 1)
    assert point.tally.failure_kinds == ("no_candidate",)
    assert refused.tally.failure_rate == 1.0 and refused.tally.mean_coordination is None
    assert all(r.status[0].startswith("boundary_failed") for r in refused.results)
    with pytest.raises(ValueError, match="at least one"):
        ensemble_responses([], SETTINGS, 11, experiments)
