"""The one bootstrap: standard error of a mean against the closed form, unit naming, refusals."""

import numpy as np
import pytest

from isostatic.errors import InsufficientDataError, InvalidArgumentError
from isostatic.resampling import bootstrap, rows_of_units


def test_bootstrap_of_a_mean_matches_the_standard_error():
    rng = np.random.default_rng(1)
    x = rng.normal(size=400)
    est = bootstrap(lambda u: x[u].mean(), x.size, n_resamples=2000, rng=np.random.default_rng(2))
    sem = x.std(ddof=1) / np.sqrt(x.size)
    assert est.estimate == pytest.approx(x.mean())
    # The bootstrap SE of a mean is sqrt((n-1)/n) * SEM up to Monte-Carlo noise (~1.6 % at 2000).
    assert est.error == pytest.approx(sem, rel=0.06)
    assert est.unit == "packs" and est.n_units == 400 and est.n_failed == 0


def test_pack_resampling_is_wider_than_realisation_resampling_for_correlated_rows():
    rng = np.random.default_rng(3)
    pack_effect = rng.normal(size=20)
    offsets = np.arange(0, 21 * 30, 30)
    rows = np.repeat(pack_effect, 30) + 0.1 * rng.normal(size=600)
    by_pack = bootstrap(
        lambda u: rows[rows_of_units(offsets, u)].mean(), 20, rng=np.random.default_rng(4)
    )
    by_row = bootstrap(
        lambda u: rows[u].mean(), 600, unit="realisations", rng=np.random.default_rng(4)
    )
    assert by_pack.error > 3 * by_row.error


def test_failed_resamples_are_counted_and_vectors_work():
    est = bootstrap(
        lambda u: np.array([u.mean(), np.nan if u[0] == 0 else 1.0]),
        5,
        n_resamples=200,
        rng=np.random.default_rng(0),
    )
    assert est.samples.shape == (200, 2)
    assert 0 < est.n_failed < 200
    assert np.isfinite(est.error).all()


def test_one_unit_is_refused_not_given_a_zero_error():
    with pytest.raises(InsufficientDataError, match="at least 2"):
        bootstrap(lambda u: 1.0, 1, rng=np.random.default_rng(0))
    with pytest.raises(InvalidArgumentError, match="unit"):
        bootstrap(lambda u: 1.0, 3, unit="beads", rng=np.random.default_rng(0))
    assert issubclass(InsufficientDataError, ValueError)


def test_rows_of_units_repeats_units():
    offsets = np.array([0, 2, 5, 6])
    assert rows_of_units(offsets, np.array([1, 1, 2])).tolist() == [2, 3, 4, 2, 3, 4, 5]
