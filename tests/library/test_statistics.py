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
