"""Tail estimators of isostatic.statistics against samples of known tails."""

import math

import numpy as np
import pytest

from isostatic.statistics import hill_tail_exponent, top_share


@pytest.mark.parametrize("alpha", [0.8, 1.5, 3.0])
def test_hill_recovers_pareto_exponent(alpha):
    # Exact Pareto tail P(X > t) = t^-alpha (t >= 1): Hill is unbiased with standard deviation
    # alpha / sqrt(k); k = sqrt(40000) = 200 gives 7 % of alpha, so 4 sigma is 28 %.
    rng = np.random.default_rng(7)
    x = rng.pareto(alpha, size=40_000) + 1.0
    est = hill_tail_exponent(x)
    assert est.k == 200 and est.n == 40_000 and est.rule == "k = round(sqrt(n))"
    assert abs(est.alpha - alpha) < 4 * alpha / math.sqrt(200)


def test_hill_tail_size_rules_and_errors():
    rng = np.random.default_rng(1)
    x = rng.pareto(2.0, size=1000) + 1.0
    assert hill_tail_exponent(x, fraction=0.05).k == 50
    assert hill_tail_exponent(x, k=10).k == 10
    # Non-positive and non-finite values are left out.
    assert hill_tail_exponent(np.r_[x, 0.0, -1.0, np.nan]).n == 1000
    with pytest.raises(ValueError, match="k must be"):
        hill_tail_exponent(x, k=1000)
    with pytest.raises(ValueError, match="at least 3"):
        hill_tail_exponent([1.0, 2.0])
    with pytest.raises(ValueError, match="all equal"):
        hill_tail_exponent(np.ones(100))


def test_hill_of_an_exponential_tail_is_large():
    # An exponential tail is thinner than every power law: the estimate grows with the sample.
    rng = np.random.default_rng(3)
    assert hill_tail_exponent(rng.exponential(size=40_000) + 1.0).alpha > 5


def test_top_share():
    assert top_share(np.r_[np.ones(99), 99.0], 0.01) == pytest.approx(0.5)
    # At least one value is in the top set.
    assert top_share([1.0, 3.0], 0.01) == pytest.approx(0.75)
    assert math.isnan(top_share(np.zeros(5)))


# ------------------------------------------------------------------ power-law fit errors
def test_one_pack_per_size_gives_no_error_bar_not_zero():
    # Issue 28.6: before, B_err = 0.0 (every resample of one pack is that pack).
    from isostatic.errors import InsufficientDataError
    from isostatic.statistics import fit_power_law

    fit = fit_power_law([64, 128, 256], [1, 0.7, 0.5])
    assert fit.B == pytest.approx(math.log(2.0) / math.log(4.0), rel=1e-12)  # 1 -> 0.5 over 4x
    assert math.isnan(fit.B_err) and math.isnan(fit.A_err)
    assert "[64, 128, 256]" in fit.error_reason and "fewer than 2 packs" in fit.error_reason
    d = fit.as_dict()
    assert d["B_err"] is None and d["error_unit"] == "packs"
    # One thin size is enough to make the error undefined (its spread would count as zero).
    mixed = fit_power_law([64, 64, 128, 128, 256], [1.0, 1.1, 0.7, 0.75, 0.5], n_bootstrap=50)
    assert math.isnan(mixed.B_err) and "[256]" in mixed.error_reason
    # The moduli fits ask for two packs per size: refused, naming the counts.
    with pytest.raises(InsufficientDataError, match=r"counts \[2, 2, 1\]"):
        fit_power_law([64, 64, 128, 128, 256], [1.0, 1.1, 0.7, 0.75, 0.5], min_packs=2)
    with pytest.raises(InsufficientDataError, match="two sizes"):
        fit_power_law([64, 64], [1.0, 1.1])
    ok = fit_power_law([64, 64, 128, 128], [1.0, 1.1, 0.7, 0.75], n_bootstrap=50, min_packs=2)
    assert ok.B_err > 0 and ok.error_reason == ""


def _ensemble(rng, sizes, per, offset):
    """Packs of ``2 N^-0.3`` with 5 % pack scatter and a per-size relative offset."""
    n = np.repeat(sizes, per)
    shift = np.repeat(1.0 + offset * rng.standard_normal(sizes.size), per)
    return n, 2.0 * n**-0.3 * shift * (1.0 + 0.05 * rng.standard_normal(n.size))


def test_errors_are_scaled_by_the_birge_ratio_and_then_cover_the_truth():
    # Issue 27.4: the per-size means scatter 5 % about the law (a size-level effect the pack
    # bootstrap cannot see) against a 1.1 % standard error: chi2/dof ~ 20. The bootstrap error
    # alone covers the true exponent ~10 % of the time; scaled by sqrt(chi2/dof) it covers it at
    # about the one-sigma rate (t distribution with 10 dof: 66 %; 150 ensembles: +-4 %).
    from isostatic.statistics import fit_power_law

    rng = np.random.default_rng(12)
    sizes = np.round(64 * 2.0 ** np.arange(0, 6, 0.5))
    covered = covered_raw = 0
    for e in range(150):
        fit = fit_power_law(*_ensemble(rng, sizes, 20, 0.05), n_bootstrap=40, seed=e)
        assert fit.error_scale == pytest.approx(max(1.0, math.sqrt(fit.chi2_dof)), rel=1e-12)
        assert fit.B_err == pytest.approx(fit.B_err_bootstrap * fit.error_scale, rel=1e-12)
        covered += abs(fit.B - 0.3) <= fit.B_err
        covered_raw += abs(fit.B - 0.3) <= fit.B_err_bootstrap
    assert 0.5 <= covered / 150 <= 0.8
    assert covered_raw / 150 < 0.3


def test_no_excess_scatter_leaves_the_errors_alone():
    from isostatic.statistics import fit_power_law

    rng = np.random.default_rng(5)
    sizes = np.array([64.0, 128.0, 256.0, 512.0])
    scales = [
        fit_power_law(*_ensemble(rng, sizes, 20, 0.0), n_bootstrap=20, seed=s).error_scale
        for s in range(30)
    ]
    # chi2/dof ~ chi2(2) / 2: below 1 in about 63 % of ensembles, and then the scale is exactly 1.
    assert min(scales) == 1.0 and 0.4 < np.mean(np.array(scales) == 1.0) < 0.85


@pytest.mark.parametrize("shape,axis", [((7,), 0), ((60, 41, 2), 0), ((5, 33, 3), 1), ((9, 4), -1)])
@pytest.mark.parametrize("proportion", [0.0, 0.1, 0.25, 0.49])
def test_trimmed_mean_is_scipys_to_the_bit(shape, axis, proportion):
    # The phi estimators' trimmed-mean profile: the same numbers as scipy.stats.trim_mean, so
    # that replacing scipy's (for its import time) moved no angle of any table.
    from scipy.stats import trim_mean

    from isostatic.statistics import trimmed_mean

    rng = np.random.default_rng(len(shape) * 10 + axis)
    values = rng.standard_cauchy(shape)  # heavy tails: the trimming matters
    got, want = trimmed_mean(values, proportion, axis), trim_mean(values, proportion, axis=axis)
    assert got.shape == np.shape(want)
    assert np.asarray(got).tobytes() == np.asarray(want).tobytes()


def test_trimmed_mean_closed_forms_and_refusals():
    from isostatic.errors import InvalidArgumentError
    from isostatic.statistics import trimmed_mean

    assert trimmed_mean([1.0, 2.0, 3.0, 5.0], 0.25) == 2.5  # cuts 1 and 5
    assert trimmed_mean([1.0, 2.0, 3.0, 5.0], 0.24999) == 2.75  # rounds the cut down: none
    assert trimmed_mean([1.0, 100.0, 2.0, 3.0, -50.0], 0.2) == 2.0
    got = trimmed_mean(np.array([[1.0, np.nan], [2.0, 3.0], [4.0, 5.0]]), 0.0)
    assert got[0] == pytest.approx(7 / 3) and math.isnan(got[1])
    for bad in (-0.1, 0.5):
        with pytest.raises(InvalidArgumentError, match="proportion"):
            trimmed_mean([1.0, 2.0], bad)
    with pytest.raises(InvalidArgumentError, match="values along axis"):
        trimmed_mean(np.zeros((0, 3)), 0.1)
