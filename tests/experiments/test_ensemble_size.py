"""Ensemble-size study (speed/accuracy chart 2) in memory: the light-cone error over packs
against the number of realisations, its R^-1/2 fit and the realisations a target accuracy needs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic.experiments.ensemble_size import (
    ensemble_size_study,
    fit_inverse_sqrt,
    subset_sizes,
)
from synthetic_profiles import DEPTH, synthetic_profiles


def test_phi_error_shrinks_as_inverse_sqrt_with_known_additive_noise():
    prof, x, packs = synthetic_profiles(40, 5, row_noise=1.0, pack_shift=0.0, seed=1)
    study = ensemble_size_study(
        prof, x, DEPTH, packs, seed=3, label="synthetic", n_draws=4, n_bootstrap=60,
        pack_cost={p: 0.5 for p in range(40)}, realisation_cost=0.01,
    )  # fmt: skip
    assert study.status == "two_peaks" and study.n_realisations == 200
    # Fixed tolerance from the noise level (not the study's own error): over 200 independent
    # ensembles of this kind (row noise 1.0, 200 rows, peaks of std 1 on bins of 0.25) phi has a
    # standard deviation of 1.2 deg (measured once with light_cone_angle; the linear
    # propagation through the parabola, 2.3 deg, overestimates it because the vertex shift is
    # clipped to half a bin); the noise-free bias is 0.003 deg. 4 sigma < 5 deg.
    assert abs(study.phi - 30.0) < 5.0
    errs = [s.pack_bootstrap_std for s in study.subsets if s.n_packs >= 3]
    assert errs[-1] < 0.5 * errs[0]  # 40 packs vs 3: sqrt(40/3) = 3.7 expected
    assert 0.3 < study.fit_exponent < 0.75 and study.fit_consistent
    # Inverting the fit: R_statistical = (a / T)^2, a total target below the resolution is not
    # reachable by more realisations.
    by = {t["target_deg"]: t for t in study.targets}
    assert by[2.0]["R_statistical"] == pytest.approx((study.fit_a / 2.0) ** 2)
    assert by[2.0]["R_total"] == pytest.approx(study.fit_a**2 / (4.0 - study.resolution**2))
    b, p = study.fit_exponent, study.fit_prefactor
    free = (p / math.sqrt(4.0 - study.resolution**2)) ** (1 / b)
    assert by[2.0]["R_total_free_fit"] == pytest.approx(free)
    low = min(by)
    assert low > study.resolution or (by[low]["R_total"] is None and not by[low]["reachable"])
    # Costs add up exactly: 40 builds of 0.5 plus 200 solves of 0.01 for the whole set.
    assert study.subsets[-1].cost == pytest.approx(40 * 0.5 + 200 * 0.01)
    assert study.subsets[-1].rms_deviation == pytest.approx(0.0, abs=1e-9)
    # Additive finite-variance noise: c(N_R) falls, towards N_R^-1/2 at large N_R.
    c = np.array(study.noise["c_mean"])
    assert c[-1] < 0.5 * c[0] and -0.8 < study.noise["slope"] < -0.2
    # The slope is noise_slope's (weighted, with an error); phi's error is over packs and
    # includes the bin resolution.
    assert 0 < study.noise["slope_err"] < 0.2
    assert study.phi_error_unit == "packs" and study.phi_error >= study.resolution


def test_pack_bootstrap_sees_correlated_realisations_that_the_row_bootstrap_misses():
    # Realisations of one pack share its disorder (here: the whole peak shift); the bootstrap
    # over rows then underestimates the error by about sqrt(realisations per pack).
    prof, x, packs = synthetic_profiles(30, 10, row_noise=0.01, pack_shift=0.5, seed=2)
    study = ensemble_size_study(
        prof, x, DEPTH, packs, seed=4, label="correlated", n_draws=3, n_bootstrap=80,
        sizes=[3, 10, 30],
    )  # fmt: skip
    full = study.subsets[-1]
    assert full.pack_bootstrap_std > 2.0 * full.row_bootstrap_std
    # The pack bootstrap agrees with the scatter of phi over disjoint-ish small subsets.
    small = study.subsets[0]
    assert 0.4 < small.pack_bootstrap_std / small.phi_spread < 2.5
    assert math.isnan(study.cost_per_pack)  # no costs given: recorded as unknown, not zero


def test_study_is_reproducible_from_the_seed_and_rejects_bad_input():
    prof, x, packs = synthetic_profiles(8, 3, row_noise=0.5, pack_shift=0.1, seed=5)
    a = ensemble_size_study(prof, x, DEPTH, packs, seed=7, label="p", n_draws=2, n_bootstrap=10)
    b = ensemble_size_study(prof, x, DEPTH, packs, seed=7, label="p", n_draws=2, n_bootstrap=10)
    assert repr(a) == repr(b)  # NaN fields (no costs given) compare unequal with ==
    with pytest.raises(ValueError, match="pack_index"):
        ensemble_size_study(prof, x, DEPTH, packs[:-1], seed=7, label="p")
    with pytest.raises(ValueError, match="sizes"):
        ensemble_size_study(prof, x, DEPTH, packs, seed=7, label="p", sizes=[9])
    bad = prof.copy()
    bad[0, 0, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        ensemble_size_study(bad, x, DEPTH, packs, seed=7, label="p")
    with pytest.raises(ValueError, match="n_packs"):
        subset_sizes(0)
    assert subset_sizes(60) == sorted(set(subset_sizes(60)))
    assert subset_sizes(60)[0] == 1 and subset_sizes(60)[-1] == 60


def test_fit_inverse_sqrt_recovers_prefactor_and_exponent():
    n = np.array([10.0, 40.0, 160.0, 640.0])
    a, b, p = fit_inverse_sqrt(n, 3.0 / np.sqrt(n))
    assert a == pytest.approx(3.0) and b == pytest.approx(0.5) and p == pytest.approx(3.0)
    a, b, _ = fit_inverse_sqrt(n, np.array([np.nan, 0.0, 1.0, np.inf]))
    assert a == pytest.approx(math.sqrt(160.0)) and math.isnan(b)
