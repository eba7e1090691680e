"""Pulling at an angle in memory (isostatic.experiments.pull_at_angle): cone positions with
bootstrap errors over packs, the constancy test, and the height ratios, on tiny packs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from isostatic.errors import InsufficientDataError
from isostatic.experiments.null_stress import NullStressSettings
from isostatic.experiments.pull_at_angle import pull_at_angle, pull_task
from isostatic.forcing import ResponseSettings
from isostatic.observables.stress_maps import side_peaks
from isostatic.packs.sequential import sequential

SETTINGS = NullStressSettings(
    packs=None,
    forcings_per_pack=3,
    angles=(0.0, 30.0, 60.0),
    w_map=1.0,
    w_ratio=1.5,
    n_locations=40,
    grid_spacing=1.0,
    forcing_band=1.0,
    load_width=0.5,
    min_sigma_yy_fraction=0.01,
    branch_min_sigma_yy_fraction=0.001,
    zero_shear_tol=0.05,
    uniform_margin=4.0,
    bootstrap=20,
    min_sigma_yy_z=3.0,
    peak_smoothing=1.0,
    peak_window=1.0,
)
RESPONSE = ResponseSettings(depth=3.0, forcings=3)


@pytest.fixture(scope="module")
def packs():
    return [
        sequential(150, 12.0, 1.4, seed=s, floor="drawn", placement="anywhere") for s in range(4)
    ]


@pytest.fixture(scope="module")
def result(packs):
    return pull_at_angle(packs, settings=SETTINGS, response=RESPONSE, seed=5, point_id="s")


def test_pull_at_angle_in_memory(result):
    rec = result.record
    assert [r["angle"] for r in rec["peaks"]] == list(SETTINGS.angles)
    assert rec["n_realisations_per_angle"] == 4 * 3 and rec["n_packs"] == 4
    assert rec["error_unit"] == "packs"
    for row in rec["peaks"]:
        assert row["x_left"] < 0 < row["x_right"]
        assert row["x_left_error"] >= 0 and row["x_right_error"] >= 0
    for side in ("left", "right"):
        t = rec["constancy_test"][side]
        assert t["dof"] == len(SETTINGS.angles) - 1 and 0.0 <= t["p_value"] <= 1.0
    # the cone positions are those of the mean profile
    for a in range(len(SETTINGS.angles)):
        want = side_peaks(result.mean[a], result.x, SETTINGS.peak_window, smoothing=1.0)
        np.testing.assert_array_equal(result.peaks[a], want)
    # theta = 0: the two cone heights read at their own positions, ratio against itself
    assert rec["peaks"][0]["height_ratio_null_stress"] == pytest.approx(1.0)
    assert result.mean.shape == result.sem.shape == (3, result.x.size)
    assert np.all(result.sem >= 0)


def test_pull_task_sums_are_over_the_packs_realisations(packs):
    from isostatic.experiments.null_stress import choose_beads
    from isostatic.forcing import forcing_candidates
    from isostatic.observables.realisations import common_x_range

    rule = dataclasses.replace(RESPONSE, forcings=3, rule="surface")
    beads = choose_beads(forcing_candidates(packs[0], rule), 3, 5, "pull_at_angle", "s", 0)
    x_range = common_x_range(packs, RESPONSE.bin_width)
    out = pull_task(packs[0], beads, SETTINGS.angles, RESPONSE, x_range)
    assert out["n"] == 3 and out["sum"].shape == out["sumsq"].shape
    assert np.all(out["sumsq"] >= out["sum"] ** 2 / out["n"] - 1e-12)  # Cauchy-Schwarz


def test_pull_at_angle_needs_two_packs(packs):
    with pytest.raises(InsufficientDataError):
        pull_at_angle(packs[:1], settings=SETTINGS, response=RESPONSE, seed=5, point_id="s")
