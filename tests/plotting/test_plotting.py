"""Every plotting function draws its input data (checked on the Artists, not on image files),
follows the ``ax=None`` / ``axes=None`` convention, and matplotlib stays out of the library."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from types import SimpleNamespace

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest

from isostatic.observables.light_cone import LightCone
from isostatic.observables.noise import NoiseFunction
from isostatic.observables.null_space import DecayProfile, DimensionStatistics
from isostatic.plotting.moduli import plot_moduli
from isostatic.plotting.null_space import (
    plot_null_dimension_histograms,
    plot_null_dimension_scaling,
    plot_null_vector_decay,
)
from isostatic.plotting.response import (
    ProfileCurve,
    plot_hard_top,
    plot_light_cone,
    plot_noise_function,
    plot_profile,
)
from isostatic.plotting.spectrum import plot_density_of_states
from isostatic.plotting.speed_accuracy import (
    plot_ensemble_size,
    plot_pack_building,
    plot_rank_comparison,
    plot_solver_comparison,
)
from isostatic.statistics import ExponentialFit, poisson_fit

# Plotted coordinates are the inputs after at most one float64 operation.
EXACT = dict(rtol=1e-14, atol=0)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _line(ax, label):
    """The Line2D with ``label`` (exactly one)."""
    found = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(found) == 1, (label, [ln.get_label() for ln in ax.get_lines()])
    return found[0].get_xydata()


def _errorbar(ax, label):
    """The data line of the errorbar container with ``label``."""
    found = [c for c in ax.containers if c.get_label() == label]
    assert len(found) == 1, (label, [c.get_label() for c in ax.containers])
    return found[0].lines[0].get_xydata()


def _vlines(ax, ls):
    """x of the vertical lines with line style ``ls``."""
    return sorted(
        ln.get_xdata()[0]
        for ln in ax.get_lines()
        if ln.get_linestyle() == ls and np.ptp(ln.get_xdata()) == 0
    )


# --------------------------------------------------------------------------- response
def _profile_data():
    x = np.linspace(-9.5, 9.5, 20)
    mean = -np.exp(-((np.abs(x) - 5.0) ** 2))
    sem = 0.05 + 0.01 * np.abs(x)
    return x, mean, sem


def test_plot_profile_draws_minus_gy_against_x_over_depth():
    x, mean, sem = _profile_data()
    ax = plot_profile(x, mean, sem, 5.0, n_realisations=12, peaks=(-5.0, np.nan, 5.5),
                      peak_label="peaks", paper_angle=45.0, title="t")  # fmt: skip
    assert isinstance(ax, matplotlib.axes.Axes)
    np.testing.assert_allclose(_line(ax, "mean of 12 realisations"),
                               np.column_stack([x / 5.0, -mean]), **EXACT)  # fmt: skip
    # Band from -mean - sem to -mean + sem: its path holds both edges.
    band = ax.collections[0].get_paths()[0].vertices
    assert np.isclose(band[:, 1].max(), (-mean + sem).max(), **EXACT)
    assert np.isclose(band[:, 1].min(), (-mean - sem).min(), **EXACT)
    np.testing.assert_allclose(_vlines(ax, "--"), [-1.0, 1.1], **EXACT)  # NaN peak skipped
    np.testing.assert_allclose(_vlines(ax, ":"), [-1.0, 1.0], rtol=1e-12)  # tan 45 deg
    assert ax.get_title() == "t"


def test_plot_light_cone_marks_the_fitted_peaks_and_draws_into_given_axes():
    x, mean, sem = _profile_data()
    cone = LightCone(phi=45.0, phi_error=1.0, phi_left=44.0, phi_right=46.0, x_left=-4.5,
                     x_right=5.5, bootstrap_std=1.0, resolution=0.5, status="two_peaks",
                     single_peak_fraction=0.0, n_realisations=30, n_bootstrap=10)  # fmt: skip
    fig, given = plt.subplots()
    ax = plot_light_cone(x, mean, sem, 5.0, cone, paper_phi=40.0, ax=given)
    assert ax is given and len(fig.axes) == 1
    np.testing.assert_allclose(_line(ax, "mean of 30 realisations"),
                               np.column_stack([x / 5.0, -mean]), **EXACT)  # fmt: skip
    np.testing.assert_allclose(_vlines(ax, "--"), [-0.9, 1.1], **EXACT)
    # No fit: no peak lines, nothing else changes.
    ax = plot_light_cone(x, mean, sem, 5.0, None)
    assert _vlines(ax, "--") == [] and ax is not given
    # The legend names the estimator and the error's resampling unit when given.
    ax = plot_light_cone(x, mean, sem, 5.0, cone, estimator="depth-5 mean-profile peak",
                         error_unit="packs")  # fmt: skip
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert any("= 45.0 $\\pm$ 1.0 deg\n(depth-5 mean-profile peak, error over packs)" in lab
               for lab in labels), labels  # fmt: skip



def test_plot_light_cone_says_unresolved_and_prints_the_headline():
    """A cone whose error exceeds max_error is not labelled as fitted peaks, and the table's
    headline (estimator, phi, error, resolved) is in the legend with its flag."""
    x, mean, sem = _profile_data()
    wide = LightCone(phi=59.7, phi_error=14.5, phi_left=55.0, phi_right=64.0, x_left=-4.5,
                     x_right=5.5, bootstrap_std=14.0, resolution=0.5, status="two_peaks",
                     single_peak_fraction=0.0, n_realisations=30, n_bootstrap=10)  # fmt: skip
    ax = plot_light_cone(x, mean, sem, 5.0, wide, max_error=3.0,
                         headline={"estimator": "trimmed_mean_profile_peak", "phi_deg": 29.2,
                                   "phi_err_deg": 9.4, "resolved": False})  # fmt: skip
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert not any("fitted peaks" in lab for lab in labels), labels
    assert any(lab.startswith("largest excursions (unresolved: error > 3 deg)") for lab in labels)
    assert any("headline: $\\phi$ = 29.2 $\\pm$ 9.4 deg, unresolved\n(trimmed_mean_profile_peak)"
               == lab for lab in labels), labels  # fmt: skip
    np.testing.assert_allclose(_vlines(ax, "--"), [-0.9, 1.1], **EXACT)  # the lines stay drawn
    # A resolved cone keeps its name; a resolved headline carries no flag.
    narrow = dataclasses.replace(wide, phi_error=2.0)
    ax = plot_light_cone(x, mean, sem, 5.0, narrow, max_error=3.0,
                         headline={"estimator": "depth_fit", "phi_deg": 40.0,
                                   "phi_err_deg": 1.5, "resolved": True})  # fmt: skip
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(lab.startswith("fitted peaks") for lab in labels), labels
    assert "headline: $\\phi$ = 40.0 $\\pm$ 1.5 deg\n(depth_fit)" in labels, labels


def test_plot_noise_function_draws_each_curve_and_the_guide():
    n = np.array([1, 2, 4, 8])
    seq = NoiseFunction(n, np.array([0.8, 0.57, 0.4, 0.28]), np.full(4, 0.02), np.zeros((4, 5)))
    iso = NoiseFunction(n, np.array([1.0, 1.1, 0.9, 1.0]), np.full(4, 0.1), np.zeros((4, 5)))
    ax = plot_noise_function([("isotropic", iso), ("sequential", seq)])
    np.testing.assert_allclose(_errorbar(ax, "isotropic (5 splits)"),
                               np.column_stack([n, iso.mean]), **EXACT)  # fmt: skip
    np.testing.assert_allclose(_errorbar(ax, "sequential (5 splits)"),
                               np.column_stack([n, seq.mean]), **EXACT)  # fmt: skip
    # The N_R^-1/2 guide goes through the first point of the sequential curve.
    guide = _line(ax, r"$\propto N_R^{-1/2}$")
    np.testing.assert_allclose(guide[:, 1], 0.8 / np.sqrt(n), rtol=1e-14)
    assert ax.get_xscale() == ax.get_yscale() == "log"


def test_plot_hard_top_normalises_the_ceiling_curves_only():
    x, mean, sem = _profile_data()
    iso = ProfileCurve("iso", x, 3.0 * mean, sem, 7, coordination=4.0)
    hyper = ProfileCurve("hyper", x, 0.5 * mean, sem, 7, coordination=5.7)
    empty = ProfileCurve("none", x, np.full_like(x, np.nan), np.full_like(x, np.nan), 0)
    free = ProfileCurve("free", x, 40.0 * mean, sem, 9)
    axes = plot_hard_top([iso, hyper, empty], free, 5.0, title="T")
    assert axes.shape == (2,)
    left, right = axes
    peak = np.max(-mean)
    for curve, z in ((iso, "4.00"), (hyper, "5.70")):
        xy = _line(left, f"{curve.label}, Z = {z} (7 realisations)")
        np.testing.assert_allclose(xy, np.column_stack([x / 5.0, -curve.mean / (
            np.max(-curve.mean))]), **EXACT)  # fmt: skip
        assert np.isclose(xy[:, 1].max(), 1.0, rtol=1e-14)
    np.testing.assert_allclose(_line(right, "free (9 realisations)"),
                               np.column_stack([x / 5.0, -40.0 * mean]), **EXACT)  # fmt: skip
    assert peak > 0 and "none" in left.texts[0].get_text()
    assert left.figure.get_suptitle() == "T"
    with pytest.raises(ValueError, match="plot_hard_top needs None or 2"):
        plot_hard_top([iso], free, 5.0, axes=[left])


# --------------------------------------------------------------------------- spectrum
def test_plot_density_of_states_draws_every_variant_in_its_panels():
    edges = np.linspace(0.0, 2.0, 6)
    log_edges = np.geomspace(0.01, 2.0, 5)
    rng = np.random.default_rng(0)

    def entry(scale):
        return {
            "density": scale * rng.random(5), "density_sem": 0.01 * np.ones(5),
            "log_density": np.array([0.0, *(scale * rng.random(3))]),
            "log_density_sem": 0.01 * np.ones(4), "coordination": [4.0, 4.1],
            "zero_modes_mean": 3.0, "onset_exponent": 0.1,
        }  # fmt: skip

    variants = {"floor": entry(1.0), "ceiling": entry(2.0), "hyperstatic_ceiling": entry(3.0)}
    summary = {"bin_edges": edges, "log_bin_edges": log_edges, "onset_fit_range": (0.02, 0.2),
               "variants": variants}  # fmt: skip
    axes = plot_density_of_states(summary, title="DoS")
    assert axes.shape == (3,)
    centres = 0.5 * (edges[:-1] + edges[1:])
    log_centres = np.sqrt(log_edges[:-1] * log_edges[1:])
    names = {"floor": "isostatic, floor only", "ceiling": "isostatic, floor + ceiling",
             "hyperstatic_ceiling": "hyperstatic, floor + ceiling"}  # fmt: skip
    for panel, keys in ((0, ("floor", "ceiling")), (1, ("ceiling", "hyperstatic_ceiling"))):
        assert len(axes[panel].containers) == 2
        for key in keys:
            label = f"{names[key]}: Z = 4.05, 3.0 zero modes/pack"
            np.testing.assert_allclose(_errorbar(axes[panel], label),
                                       np.column_stack([centres, variants[key]["density"]]),
                                       **EXACT)  # fmt: skip
    for key in variants:
        xy = _errorbar(axes[2], f"{names[key]}: Z = 4.05, fit a = 0.10")
        # The empty first log bin is left out (log axis).
        np.testing.assert_allclose(xy, np.column_stack(
            [log_centres[1:], variants[key]["log_density"][1:]]), **EXACT)  # fmt: skip


# --------------------------------------------------------------------------- null space
def _dimensions():
    rng = np.random.default_rng(2)
    fits = tuple(poisson_fit(rng.poisson(lam, 200)) for lam in (2.0, 3.0))
    return DimensionStatistics(
        n_beads=np.array([64, 144]), sqrt_n=np.array([8.0, 12.0]),
        mean_dimension=np.array([2.1, 2.9]), sem_dimension=np.array([0.1, 0.12]),
        floor_length=np.array([8.0, 12.0]), alpha=np.array([0.26, 0.24]),
        sem_alpha=np.array([0.01, 0.01]), alpha_all=0.25, sem_alpha_all=0.01, slope=0.25,
        slope_error=0.01, poisson=fits, n_floors=np.array([200, 200]),
    )  # fmt: skip


def test_null_space_plots_draw_profiles_scaling_and_histograms():
    z = np.arange(6) + 0.5
    fit = ExponentialFit(0.1, 2.5, 0.01, 0.1, 3.0, 4, 0.12)

    def prof(a):
        return DecayProfile(z, a * np.exp(-z / 2.5), 0.01 * np.ones(6), np.ones(6),
                            np.array([5, 5, 5, 0, 5, 5]), fit, None, (0.0, 5.0), 10)  # fmt: skip

    profiles = {64: prof(0.1), 144: prof(0.2)}
    ax = plot_null_vector_decay(profiles, prof(0.15))
    keep = profiles[64].counts > 0  # the empty bin is not drawn
    for n, p in profiles.items():
        xy = np.column_stack([z[keep], p.mean_abs[keep]])
        np.testing.assert_allclose(_errorbar(ax, f"N = {n}"), xy, **EXACT)
    fit_line = next(ln for ln in ax.get_lines() if ln.get_label().startswith("fit, all N"))
    xx, yy = fit_line.get_xydata().T
    np.testing.assert_allclose(yy, 0.1 * np.exp(-xx / 2.5), rtol=1e-14)
    assert (xx.min(), xx.max()) == (0.0, 5.0)

    d = _dimensions()
    ax = plot_null_dimension_scaling(d)
    np.testing.assert_allclose(_errorbar(ax, "straight floors (mean $\\pm$ s.e.m.)"),
                               np.column_stack([d.sqrt_n, d.mean_dimension]), **EXACT)  # fmt: skip
    line = ax.get_lines()[-1].get_xydata()
    np.testing.assert_allclose(line[:, 1], 0.25 * line[:, 0], rtol=1e-14)

    ax = plot_null_dimension_histograms(d)
    for n, f in zip(d.n_beads, d.poisson, strict=True):
        np.testing.assert_allclose(_line(ax, f"N = {n} (measured)"),
                                   np.column_stack([f.values, f.observed]), **EXACT)  # fmt: skip
        np.testing.assert_allclose(_line(ax, f"Poisson, mean {f.mean:.2f}"),
                                   np.column_stack([f.values, f.expected]), **EXACT)  # fmt: skip


# --------------------------------------------------------------------------- moduli
def test_plot_moduli_draws_mean_per_size_and_the_fit():
    n = np.array([100, 100, 100, 400, 400])
    k = np.array([1.0, 2.0, 3.0, 0.5, np.nan])  # the NaN pack is left out
    g = np.array([0.2, 0.2, 0.5, 0.1, 0.2])
    fits = {"K": {"status": "ok", "A": 10.0, "B": 0.5, "B_err": 0.1},
            "G": {"status": "failed", "reason": "x"}}  # fmt: skip
    paper = {"K": {"B": 0.28, "B_err": 0.03}, "G": {"B": 0.59, "B_err": 0.05}}
    ax = plot_moduli(n, {"K": k, "G": g}, fits, paper=paper)
    np.testing.assert_allclose(_errorbar(ax, "K"), [[100, 2.0], [400, 0.5]], **EXACT)
    np.testing.assert_allclose(_errorbar(ax, "G (Eqn. IndividualModuli)"),
                               [[100, 0.3], [400, 0.15]], rtol=1e-14)  # fmt: skip
    sem_k = np.std([1.0, 2.0, 3.0], ddof=1) / np.sqrt(3)
    bars = next(c for c in ax.containers if c.get_label() == "K").lines[2][0]
    top = max(seg[1, 1] for seg in bars.get_segments())
    assert np.isclose(top, 2.0 + sem_k, rtol=1e-14)
    xx, yy = _line(ax, "K fit: B = 0.50 ± 0.10").T
    np.testing.assert_allclose(yy, 10.0 * xx**-0.5, rtol=1e-14)
    assert (xx.min(), xx.max()) == (100, 400)
    assert "$B_K$ = 0.28" in ax.get_title()


# --------------------------------------------------------------------------- speed/accuracy
def test_plot_solver_and_rank_comparisons_draw_every_ok_record():
    def rec(label, method, status="ok", factor=0.1):
        return SimpleNamespace(label=label, method=method, status=status, seconds_per_rhs=0.01,
                               factor_seconds=factor, error=1e-20 if method == "lu" else 1e-9,
                               residual=1e-12)  # fmt: skip

    records = [rec("a", "lu"), rec("a", "auto", factor=np.nan), rec("b", "lsqr", "failed")]
    axes = plot_solver_comparison(records)
    assert axes.shape == (3,)
    offsets = [np.vstack([c.get_offsets() for c in ax.collections]) for ax in axes]
    # error below 1e-17 is drawn at the floor 1e-17 (log axis); the failed record is absent.
    np.testing.assert_allclose(offsets[0], [[0.01, 1e-17], [0.01, 1e-9]], **EXACT)
    np.testing.assert_allclose(offsets[1], [[0.01, 1e-12], [0.01, 1e-12]], **EXACT)
    np.testing.assert_allclose(offsets[2], [[0.1, 1e-17]], **EXACT)  # NaN factor time: none

    ranks = [SimpleNamespace(label=str(m), n_equations=m, sparse_seconds=m * 1e-4,
                             dense_seconds=np.nan if m > 500 else m * 1e-3, agree=m != 100)
             for m in (100, 400, 1600)]  # fmt: skip
    ax = plot_rank_comparison(ranks)
    np.testing.assert_allclose(_line(ax, "sparse (shift-invert block)"),
                               [[100, 0.01], [400, 0.04], [1600, 0.16]], **EXACT)  # fmt: skip
    np.testing.assert_allclose(_line(ax, "dense SVD (LAPACK)"), [[100, 0.1], [400, 0.4]], **EXACT)
    assert [t.get_text() for t in ax.texts] == ["disagree"]


def test_plot_ensemble_size_and_pack_building_draw_their_inputs():
    def subset(r):
        return SimpleNamespace(n_realisations=r, phi_mean=30 + 1 / r, phi_spread=1 / r,
                               pack_bootstrap_std=2 / np.sqrt(r), cost=10.0 * r)  # fmt: skip

    studies = [
        SimpleNamespace(label=f"{fam}/{name}", family=fam, n_realisations=64, resolution=0.2,
                        fit_a=2.0, subsets=[subset(r) for r in (4, 16, 64)],
                        noise={"N_R": [1, 2, 4], "c_mean": [1, 0.7, 0.5], "c_std": [0.1] * 3})
        for fam, name in (("sequential", "s1"), ("lattice", "l1"))
    ]  # fmt: skip
    axes = plot_ensemble_size(studies)
    assert axes.shape == (2, 2)
    r = np.array([4, 16, 64])
    for name in ("s1", "l1"):
        np.testing.assert_allclose(_errorbar(axes[0, 0], name), np.column_stack([r, 30 + 1 / r]),
                                   **EXACT)  # fmt: skip
    # Error panel: the points (R, bootstrap error) of the first study come first.
    err = axes[0, 1].get_lines()[0].get_xydata()
    np.testing.assert_allclose(err, np.column_stack([r, 2 / np.sqrt(r)]), **EXACT)
    for c in axes[1, 0].containers:
        np.testing.assert_allclose(c.lines[0].get_xydata(), [[1, 1], [2, 0.7], [4, 0.5]], **EXACT)

    def summary(n, scan, tol, dphi, t):
        return SimpleNamespace(n_beads=n, scan=scan, force_tol=tol, dphi_min=dphi,
                               cpu_time_median=t, success_fraction=0.5, phi_std=1e-3,
                               phi_paired_deviation=1e-4)  # fmt: skip

    summaries = [summary(32, "reference", 1e-10, 1e-8, 1.0),
                 summary(32, "force_tol", 1e-12, 1e-8, 2.0),
                 summary(32, "dphi_min", 1e-10, 1e-6, 0.5)]  # fmt: skip
    axes = plot_pack_building(summaries)
    assert axes.shape == (2, 3)
    np.testing.assert_allclose(_line(axes[0, 0], "N=32"), [[1e-12, 2.0], [1e-10, 1.0]], **EXACT)
    np.testing.assert_allclose(_line(axes[1, 0], "N=32"), [[1e-8, 1.0], [1e-6, 0.5]], **EXACT)


# --------------------------------------------------------------------------- import contract
def _imports(code: str) -> set[str]:
    code += "; import sys; print(' '.join(sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_matplotlib_is_imported_by_the_plotting_package_only():
    assert "matplotlib" not in _imports("import isostatic")
    mods = _imports(
        "import isostatic.plotting, isostatic.plotting.response, isostatic.plotting.spectrum, "
        "isostatic.plotting.null_space, isostatic.plotting.moduli, "
        "isostatic.plotting.speed_accuracy"
    )
    assert "matplotlib" in mods
    # No backend is chosen and no figure machinery is loaded before a figure is asked for, and the
    # plotting layer does not reach up into the workflow.
    assert "matplotlib.pyplot" not in mods
    assert not any(m.startswith("isostatic.workflow") for m in mods)


def test_plot_light_cone_takes_the_two_component_mean_of_a_response_store():
    """A user's mean over realisations of a store's profiles is (nbins, 2): G_y is drawn."""
    import numpy as np

    from isostatic.plotting.response import plot_light_cone

    x = np.linspace(-5, 5, 21)
    both = np.stack([np.zeros_like(x), -np.exp(-((np.abs(x) - 3) ** 2))], axis=1)
    ax = plot_light_cone(x, both, 0.1 * np.ones_like(both), 3.0, None)
    line = ax.get_lines()[0]
    np.testing.assert_allclose(line.get_ydata(), -both[:, 1])
    import pytest

    with pytest.raises(ValueError, match="shape"):
        plot_light_cone(x, np.zeros((21, 3)), np.zeros((21, 3)), 3.0, None)
