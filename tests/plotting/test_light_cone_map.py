"""plot_response_map draws -G_y(x, depth) combined over realisations, and the cone lines."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from isostatic.plotting.light_cone_map import plot_response_map


def test_map_draws_the_combined_profiles_and_cone_lines():
    rng = np.random.default_rng(0)
    x = np.arange(-10, 11) * 0.5
    depths = np.array([2.0, 4.0, 6.0])
    prof = rng.normal(size=(7, depths.size, x.size, 2))
    prof[3, 2] = np.nan  # one realisation without a profile at the deepest line
    fig, ax = plt.subplots()
    out = plot_response_map(prof, x, depths, statistic="median", phi=30.0, paper_phi=45.0, ax=ax)
    assert out is ax
    image = np.asarray(ax.collections[0].get_array()).reshape(depths.size, x.size)
    expected = -np.stack(
        [np.median(prof[np.all(np.isfinite(prof[:, j, :, 1]), axis=1), j, :, 1], axis=0)
         for j in range(depths.size)]
    )  # fmt: skip
    np.testing.assert_allclose(image, expected)
    fit = ax.lines[0]
    xs, ds = fit.get_data()
    assert xs[-1] == pytest.approx(ds[-1] * math.tan(math.radians(30.0)))
    assert ax.get_ylim()[0] > ax.get_ylim()[1]  # depth grows downwards
    assert fit.get_label() == "fit: 30.0 deg" and ax.lines[2].get_label() == "paper: 45.0 deg"
    plt.close(fig)


def test_map_names_its_estimator_and_says_why_it_is_empty():
    x = np.arange(-10, 11) * 0.5
    depths = np.array([2.0, 4.0])
    prof = np.zeros((5, depths.size, x.size))
    prof[0, :, 3] = -1.0  # one realisation carries force: the median is zero everywhere
    label = "phi (peak-vs-depth fit, median profile, depths 2-4)"
    ax = plot_response_map(
        prof, x, depths, statistic="median", phi=25.24, phi_error=2.36, phi_label=label
    )
    assert (
        ax.lines[0].get_label()
        == "phi (peak-vs-depth fit, median profile, depths 2-4): 25.2 +- 2.4 deg"
    )
    assert any("zero at every depth" in t.get_text() for t in ax.texts)
    ax = plot_response_map(prof, x, depths, statistic="mean")
    assert not ax.texts  # the mean has something to show
    plt.close("all")



def test_a_nearly_blank_median_map_says_why_and_a_missing_cone_is_named():
    x = np.arange(-10, 11) * 0.5
    depths = np.array([2.0, 4.0])
    prof = np.zeros((5, depths.size, x.size))
    prof[:3, 1, 3] = -2.0  # 3 of 5 realisations carry force in one cell: its median is 2
    label = "phi (peak-vs-depth fit, median profile)"
    ax = plot_response_map(prof, x, depths, statistic="median", phi=math.nan, phi_label=label)
    notes = [t.get_text() for t in ax.texts]
    assert notes == ["the median is zero in 98 % of the cells\n"
                     "(most realisations put no force in a given bin)"]  # fmt: skip
    assert f"{label}: no cone found" in [ln.get_label() for ln in ax.lines]
    lo, hi = ax.collections[0].get_clim()
    assert hi == -lo > 0  # symmetric, and not the blank fallback scale of 1
    assert hi != 1.0
    # The same sparse data as a mean has a value in that cell only for the mean: no note.
    ax = plot_response_map(prof, x, depths, statistic="mean")
    assert not ax.texts
    plt.close("all")


def test_map_refuses_mismatched_shapes():
    with pytest.raises(ValueError, match="must match"):
        plot_response_map(np.zeros((2, 3, 5)), np.arange(4.0), [1.0, 2.0, 3.0])
