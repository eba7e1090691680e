"""fit_relation: a known line recovered, errors scaled by sqrt(chi2/dof), coverage, refusals."""

import numpy as np
import pytest

from isostatic.errors import InsufficientDataError, InvalidArgumentError
from isostatic.experiments.relation import fit_relation
from isostatic.resampling import BootstrapEstimate


def _row(value, error, n, rng):
    samples = value + error * rng.standard_normal(n)
    return BootstrapEstimate(value, float(error), samples, "packs", 10, n, 0)


def _rows(x, y, sx, sy, rng, n=400):
    return (
        [_row(v, e, n, rng) for v, e in zip(x, sx, strict=True)],
        [_row(v, e, n, rng) for v, e in zip(y, sy, strict=True)],
    )


def test_exact_line_is_recovered():
    rng = np.random.default_rng(0)
    x = np.linspace(25.0, 65.0, 6)
    xs, ys = _rows(x, 3.0 + 0.9 * x, np.full(6, 0.3), np.full(6, 0.5), rng)
    fit = fit_relation(xs, ys, [f"r{i}" for i in range(6)], name="phi vs <theta>")
    assert fit.b == pytest.approx(0.9, abs=1e-9)
    assert fit.a == pytest.approx(3.0, abs=1e-7)
    assert fit.chi2_dof == pytest.approx(0.0, abs=1e-12)
    assert fit.error_scale == 1.0
    assert fit.error_unit == "packs" and fit.x_span == pytest.approx(40.0)
    # Slope error of a line with errors only in y: sigma_y / sqrt(sum (x - xbar)^2) (+ the
    # x errors' share b^2 sigma_x^2), within the bootstrap's Monte-Carlo noise.
    sig = np.sqrt(0.5**2 + (0.9 * 0.3) ** 2) / np.sqrt(np.sum((x - x.mean()) ** 2))
    assert fit.b_error == pytest.approx(sig, rel=0.15)


def test_errors_are_scaled_when_rows_scatter_beyond_their_errors_and_cover_the_truth():
    rng = np.random.default_rng(1)
    x = np.linspace(20.0, 60.0, 8)
    covered, scales = 0, []
    trials = 300
    for _ in range(trials):
        # True scatter 1.0 about the line; each row claims only 0.5.
        y = 10.0 + 0.5 * x + rng.normal(0.0, 1.0, x.size)
        xs, ys = _rows(x, y, np.full(8, 1e-6), np.full(8, 0.5), rng, n=200)
        fit = fit_relation(xs, ys, [str(i) for i in range(8)], name="t")
        scales.append(fit.error_scale)
        covered += abs(fit.b - 0.5) <= fit.b_error
    assert np.median(scales) == pytest.approx(2.0, rel=0.25)
    # 68 % coverage expected (t distribution with 6 dof: ~0.64); unscaled errors would give ~0.38.
    assert 0.55 <= covered / trials <= 0.78


def test_residuals_say_where_the_relation_fails():
    rng = np.random.default_rng(2)
    x = np.linspace(20.0, 60.0, 6)
    y = x.copy()
    y[3] += 10.0
    xs, ys = _rows(x, y, np.full(6, 0.1), np.full(6, 1.0), rng)
    fit = fit_relation(xs, ys, list("abcdef"), name="t")
    assert int(np.argmax(np.abs(fit.residual_sigma))) == 3
    assert fit.to_dict()["rows"][3]["label"] == "d"


def test_too_few_rows_and_mixed_units_are_refused():
    rng = np.random.default_rng(3)
    xs, ys = _rows([1.0, 2.0], [1.0, 2.0], [0.1, 0.1], [0.1, 0.1], rng)
    with pytest.raises(InsufficientDataError, match="at least 3 rows"):
        fit_relation(xs, ys, ["a", "b"], name="t")
    xs, ys = _rows([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0.1] * 3, [0.1] * 3, rng)
    other = BootstrapEstimate(1.0, 0.1, np.ones(400), "realisations", 10, 400, 0)
    with pytest.raises(InvalidArgumentError, match="bootstrapped the same way"):
        fit_relation([other, *xs[1:]], ys, ["a", "b", "c"], name="t")


def test_rows_with_more_resamples_enter_with_their_first_replicates():
    """A row bootstrapped elsewhere with more resamples (the lattice sweep points keep the angle
    table's) is paired replicate by replicate with the others, up to the smallest count: the
    fit equals the one of the rows cut to that count."""
    import dataclasses

    rng = np.random.default_rng(4)
    x = np.linspace(25.0, 65.0, 5)
    xs, ys = _rows(x, 1.0 + x + rng.normal(0, 0.5, 5), np.full(5, 0.3), np.full(5, 0.5), rng)
    long = [dataclasses.replace(ys[0], samples=np.concatenate([ys[0].samples, ys[0].samples]),
                                n_resamples=800)]  # fmt: skip
    mixed = fit_relation(xs, long + ys[1:], list("abcde"), name="t")
    same = fit_relation(xs, ys, list("abcde"), name="t")
    assert mixed.n_replicates == same.n_replicates == 400
    assert (mixed.a, mixed.b, mixed.a_error, mixed.b_error) == (same.a, same.b, same.a_error,
                                                                 same.b_error)  # fmt: skip
