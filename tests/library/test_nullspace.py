"""Null-space statistics of straight floors: fits on synthetic data and small real packs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from isostatic.floors.cuts import floor_cut
from isostatic.mechanics.matrices import contact_matrix
from isostatic.mechanics.rank import rank_analysis
from isostatic.observables.null_space import (
    FloorNullSpace,
    decay_profile,
    dimension_statistics,
    floor_heights,
    floor_null_space,
    null_space_statistics,
)
from isostatic.packs.jammed import jammed
from isostatic.plotting.null_space import (
    plot_null_dimension_histograms,
    plot_null_dimension_scaling,
    plot_null_vector_decay,
)
from isostatic.statistics import fit_exponential, poisson_fit


def test_exponential_fit_recovers_known_decay():
    rng = np.random.default_rng(1)
    z = np.linspace(0.5, 10.5, 11)
    truth = 0.08 * np.exp(-z / 2.5)
    sigma = 0.03 * truth
    y = truth + sigma * rng.standard_normal(z.size)
    fit = fit_exponential(z, y, sigma)
    assert fit.decay_length == pytest.approx(2.5, rel=0.03)
    assert abs(fit.decay_length - 2.5) < 4 * fit.decay_length_error
    assert fit.amplitude == pytest.approx(0.08, rel=0.05)
    assert fit.dof == 9
    assert fit.chi2 < 30  # ~ dof for correct errors
    exact = fit_exponential(z, truth)
    assert exact.decay_length == pytest.approx(2.5, rel=1e-8)
    with pytest.raises(ValueError, match="at least 3"):
        fit_exponential([1.0, 2.0], [1.0, 0.5])


def test_poisson_fit_on_synthetic_counts():
    rng = np.random.default_rng(2)
    counts = rng.poisson(3.3, 4000)
    fit = poisson_fit(counts)
    assert fit.mean == pytest.approx(3.3, abs=4 * fit.mean_error)
    assert fit.mean_error == pytest.approx(np.sqrt(3.3 / 4000), rel=0.05)
    assert fit.dispersion == pytest.approx(1.0, abs=0.08)
    assert fit.observed.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(fit.observed, fit.expected, atol=0.02)
    assert fit.p_value > 1e-3
    # Over-dispersed counts (a mixture) are rejected by the chi-square test.
    mixed = np.concatenate([rng.poisson(1.0, 2000), rng.poisson(6.0, 2000)])
    bad = poisson_fit(mixed)
    assert bad.dispersion > 1.5
    assert bad.p_value < 1e-6
    with pytest.raises(ValueError, match="integers"):
        poisson_fit([1.5, 2.0])


def _synthetic_floor(n_beads, length, dimension, xi, rng):
    z = rng.uniform(0.0, 12.0, 400)
    vec = rng.standard_normal((400, dimension)) * np.exp(-z / xi)[:, None]
    vec /= np.linalg.norm(vec, axis=0)
    return FloorNullSpace(n_beads, length, 12.0, 0.0, dimension, z, vec)


def test_decay_profile_and_dimensions_on_synthetic_floors():
    rng = np.random.default_rng(3)
    counts = np.random.default_rng(4)
    groups = {}
    for n_beads in (100, 400, 1600):
        length = np.sqrt(n_beads)
        dims = counts.poisson(0.3 * length, 100)
        groups[n_beads] = [_synthetic_floor(n_beads, length, int(d), 2.0, rng) for d in dims]
    every = [f for v in groups.values() for f in v]
    prof = decay_profile(every, fit_range=(0.0, 8.0))
    assert prof.fit.decay_length == pytest.approx(2.0, rel=0.1)
    assert prof.fit_rms.decay_length == pytest.approx(2.0, rel=0.1)
    assert prof.n_vectors == sum(f.dimension for f in every)
    stats = dimension_statistics(groups)
    np.testing.assert_array_equal(stats.n_beads, [100, 400, 1600])
    assert stats.alpha_all == pytest.approx(0.3, abs=4 * stats.sem_alpha_all)
    # Slope of mean dim vs sqrt(N): 0.3, to within 4 standard errors of the estimator.
    sq = np.sqrt([100, 400, 1600])
    slope_sem = np.sqrt(np.sum(sq**2 * 0.3 * sq / 100)) / np.sum(sq**2)
    assert stats.slope == pytest.approx(0.3, abs=4 * slope_sem)
    assert all(f.n_samples == 100 for f in stats.poisson)


@pytest.fixture(scope="module")
def packs():
    return {n: [jammed(n, 1.4, s) for s in range(2)] for n in (64, 128)}


def test_floor_null_space_vectors_are_true_null_vectors(packs):
    net = packs[128][0]
    h = 2.0
    fl = floor_null_space(net, h)
    m = contact_matrix(floor_cut(net, h))
    assert fl.dimension == rank_analysis(floor_cut(net, h), method="dense").null_space_dimension
    assert fl.null_vectors.shape == (net.n_contacts, fl.dimension)
    assert np.abs(m @ fl.null_vectors).max() < 1e-10
    np.testing.assert_allclose(
        fl.null_vectors.T @ fl.null_vectors, np.eye(fl.dimension), atol=1e-10
    )
    assert fl.z.min() > -1.0 and fl.z.max() < net.box[1] + 1.0
    np.testing.assert_allclose(floor_heights(net, 2.0), np.arange(0, net.box[1], 2.0))


def test_null_space_statistics_on_small_packs(packs):
    stats = null_space_statistics(packs, spacing=2.0)
    d = stats.dimensions
    n_floors = [sum(len(floor_heights(n)) for n in packs[k]) for k in (64, 128)]
    np.testing.assert_array_equal(d.n_floors, n_floors)
    # The null vectors live near the floor: the profile falls off with height. Over the
    # profile's ~10 d the mean falls by 5.0x on these four packs (6.5x on twelve; it was above
    # 5x with the builder before d6c82e5, whose packs differ): 3x still rejects a flat profile.
    prof = stats.profile
    assert prof.mean_abs[0] > 3 * prof.mean_abs[-1]
    assert 1.0 < prof.fit.decay_length < 5.0
    assert 0.1 < d.alpha_all < 0.6
    out = stats.to_dict()
    json.dumps(out)
    # The figures draw these statistics (one errorbar set per N, one histogram per N).
    ax = plot_null_vector_decay(stats.profiles, stats.profile)
    assert [c.get_label() for c in ax.containers] == ["N = 64", "N = 128"]
    ax = plot_null_dimension_scaling(d)
    np.testing.assert_array_equal(ax.containers[0].lines[0].get_ydata(), d.mean_dimension)
    ax = plot_null_dimension_histograms(d)
    assert len(ax.get_lines()) == 2 * len(d.n_beads)
