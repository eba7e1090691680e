"""The null-stress experiment in memory (isostatic.experiments.null_stress and .stress_ratios):
closed forms of the uniform load and the elastic strip, the bootstrap over packs, the sampling
geometry, and the experiment on tiny packs without stores."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from isostatic.errors import InsufficientDataError, IsostaticError
from isostatic.experiments import serial_map
from isostatic.experiments import stress_ratios as sr
from isostatic.experiments.null_stress import (
    NullStressSettings,
    light_cone_phi,
    null_stress,
    poisson_ratio,
)
from isostatic.forcing import ResponseSettings
from isostatic.observables.stress_maps import StressSum
from isostatic.packs.jammed import jammed
from isostatic.packs.sequential import sequential
from isostatic.seeding import derive_rng

#: The schema defaults (the one place they live), made small.
SCHEMA = dict(
    packs=None,
    forcings_per_pack=10,
    angles=(0.0, 15.0, 30.0, 45.0, 60.0),
    w_map=1.0,
    w_ratio=4.0,
    n_locations=300,
    grid_spacing=0.5,
    forcing_band=1.0,
    load_width=0.5,
    min_sigma_yy_fraction=0.01,
    branch_min_sigma_yy_fraction=0.001,
    zero_shear_tol=0.05,
    uniform_margin=4.0,
    bootstrap=200,
    min_sigma_yy_z=3.0,
    peak_smoothing=1.0,
    peak_window=1.0,
)
SETTINGS = NullStressSettings(
    **{
        **SCHEMA,
        "forcings_per_pack": 3,
        "angles": (0.0, 30.0, 60.0),
        "w_ratio": 1.5,
        "n_locations": 40,
        "grid_spacing": 1.0,
        "bootstrap": 20,
    }
)
RESPONSE = ResponseSettings(depth=3.0, forcings=3)
#: K = 2, G = 1 on every pack: nu = (2 - 1) / (2 + 1) = 1/3 exactly.
MODULI = [{"status": "ok", "K": 2.0, "G": 1.0, "nu": 0.3}] * 3 + [{"status": "failed"}]


def test_settings_match_the_config_schema_defaults():
    from isostatic.workflow.config import validate_config

    sweep = {"sequential": {"bidisperse_alpha": [1.4], "n_beads": [100]}}
    config = validate_config({"seed": 1, "sweep": sweep})
    assert NullStressSettings.from_config(config) == NullStressSettings(**SCHEMA)
    with pytest.raises(TypeError):
        NullStressSettings()  # no second copy of the defaults


def test_poisson_ratio_is_the_ratio_of_ensemble_moduli():
    rows = [
        {"status": "ok", "K": 3.0, "G": 1.0, "nu": 0.4},
        {"status": "ok", "K": 1.0, "G": 1.0, "nu": 0.1},
        {"status": "bad"},
    ]
    nu = poisson_ratio(rows, "m.json")
    assert nu["value"] == pytest.approx((2.0 - 1.0) / (2.0 + 1.0))
    assert nu["mean_of_pack_nu"] == pytest.approx(0.25) and nu["n_packs"] == 2
    assert nu["pack_nu_stderr"] == pytest.approx(np.std([0.4, 0.1], ddof=1) / math.sqrt(2))
    with pytest.raises(IsostaticError, match=r"m\.json: no pack with status ok"):
        poisson_ratio([{"status": "failed"}], "m.json")


def test_light_cone_phi_propagates_the_error_to_tan_phi():
    cone = light_cone_phi({"phi": 30.0, "phi_error": 3.0, "status": "two_peaks"})
    t = math.tan(math.radians(30.0))
    assert cone["tan_phi"] == pytest.approx(t)
    # d tan(phi) / d phi = 1 + tan^2(phi), phi in radians
    assert cone["tan_phi_error"] == pytest.approx(math.radians(3.0) * (1 + t * t))
    with pytest.raises(IsostaticError, match="no light-cone fit"):
        light_cone_phi({"phi": None})


def test_bootstrap_means_resample_packs_like_the_hand_loop():
    rng = np.random.default_rng(0)
    packs = [StressSum(rng.normal(size=(5, 2, 2)), rng.integers(0, 4, 5)) for _ in range(6)]
    got = sr.bootstrap_means(packs, 50, derive_rng(1, "x"))
    # the loop the jobs used before: pooled totals over counts of each resample of the packs
    draw = derive_rng(1, "x")
    totals = np.stack([p.total for p in packs])
    counts = np.stack([p.count for p in packs])
    for b in range(50):
        rows = draw.integers(0, 6, 6)
        c = counts[rows].sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            want = totals[rows].sum(axis=0) / np.where(c > 0, c, np.nan)[:, None, None]
        np.testing.assert_array_equal(got[b], want)
    with pytest.raises(InsufficientDataError):
        sr.bootstrap_means(packs[:1], 50, derive_rng(1, "x"))


def test_symmetry_lines_follow_the_sampling_rule():
    pts = sr.symmetry_lines(10.0, (-8.0, 0.0), 1.5)
    axis, edge = pts[pts[:, 0] == 0.0], pts[pts[:, 0] == 5.0]
    assert axis.shape[0] + edge.shape[0] == pts.shape[0]
    assert np.all(np.abs(axis[:, 1]) >= 2.5)  # w + 1 from the source
    assert edge[:, 1].min() >= -8.0 + 1.5 and edge[:, 1].max() <= -1.5  # w from the walls
    np.testing.assert_array_equal(np.diff(edge[:, 1]), 1.0)


def test_line_ratios_drop_points_within_the_noise():
    sigma = np.zeros((3, 2, 2))
    sigma[:, 1, 1] = [1.0, 0.1, 2.0]
    sigma[:, 0, 0] = [0.5, 0.5, 0.5]
    pts = np.column_stack([np.zeros(3), [-3.0, -4.0, -5.0]])
    out = sr.line_ratios(pts, sigma, np.array([0.1, 0.1, 0.1]), 3.0)
    np.testing.assert_array_equal(out["y"], [-3.0, -5.0])  # 0.1 < 3 standard errors
    np.testing.assert_allclose(out["ratio_xx"], [0.5, 0.25])
    assert out["median_ratio_xx"] == pytest.approx(0.375) and out["n"] == 2


def test_sqrt_eta_against_tan_phi():
    block = {"fit": {"eta": 0.81, "eta_stderr": 0.5}, "eta_bootstrap_stderr": 0.18}
    cone = light_cone_phi({"phi": 40.0, "phi_error": 2.0})
    c = sr.sqrt_eta_vs_tan_phi(block, cone)
    assert c["sqrt_eta"] == pytest.approx(0.9) and c["sqrt_eta_stderr"] == pytest.approx(0.1)
    assert c["error_unit"] == "packs"
    err = math.hypot(0.1, cone["tan_phi_error"])
    assert c["z"] == pytest.approx((0.9 - cone["tan_phi"]) / err)
    assert sr.sqrt_eta_vs_tan_phi({"fit": {"eta": -0.1}}, cone) is None


def test_uniform_load_rows_and_the_elastic_strip():
    angles = (0.0, 30.0)
    uni = np.zeros((4, 2, 2, 2))
    for a, angle in enumerate(angles):
        uni[:, a, 1, 1] = [1.0, 2.0, 3.0, 4.0]
        uni[:, a, 0, 0] = 0.5 * uni[:, a, 1, 1]
        uni[:, a, 0, 1] = -math.tan(math.radians(angle)) * uni[:, a, 1, 1]
    rows = sr.uniform_load_rows(uni, angles, 30, derive_rng(2, "u"))
    assert [row["angle"] for row in rows] == list(angles)
    for row in rows:
        assert row["ratio_xx"] == pytest.approx(0.5) and row["error_unit"] == "packs"
        assert row["ratio_xx_stderr"] == pytest.approx(0.0, abs=1e-12)  # every pack has 0.5
        assert row["ratio_xy"] == pytest.approx(row["expected_ratio_xy"])
    for row in sr.strip_uniform_load(0.3, 20.0, 30.0, (0.0, 45.0)):
        assert row["ratio_xx"] == pytest.approx(0.3, rel=1e-9)
        assert row["ratio_xy"] == pytest.approx(-math.tan(math.radians(row["angle"])))


@pytest.fixture(scope="module")
def packs():
    seq = [
        sequential(150, 12.0, 1.4, seed=s, floor="drawn", placement="anywhere") for s in range(4)
    ]
    iso = [jammed(128, 1.4, seed=s) for s in (1, 2, 3)]
    return seq, iso


@pytest.fixture(scope="module")
def result(packs):
    calls = []

    def counting_map(func, args):
        calls.append(len(args))
        return serial_map(func, args)

    seq, iso = packs
    r = null_stress(
        seq,
        iso,
        MODULI,
        {"phi": 44.0, "phi_error": 2.0},
        settings=SETTINGS,
        response=RESPONSE,
        seed=5,
        sequential_id="s",
        isotropic_id="i",
        map_fn=counting_map,
    )
    return r, calls


def test_null_stress_in_memory(result):
    r, calls = result
    assert calls == [4 + 4 + 3]  # one task per pack of each system, in one map
    rec = r.record
    assert rec["nu"]["value"] == pytest.approx(1 / 3)
    n = rec["realisations"]
    assert (n["sequential"], n["sequential_ceiling"], n["isotropic_ceiling"]) == (12, 12, 9)
    # the uniform load: sigma_xy / sigma_yy = -tan(theta) for the pack mean (closed form)
    for row in rec["uniform_load"]["sequential"]:
        assert row["ratio_xy"] == pytest.approx(-math.tan(math.radians(row["angle"])), abs=1e-9)
    for row in rec["uniform_load"]["elastic_strip"]:
        assert row["ratio_xx"] == pytest.approx(1 / 3, rel=1e-9)
    for name in ("sequential", "isotropic_ceiling", "elastic_strip"):
        block = rec[name]
        assert len(block["ratio_xx"]) == len(block["ratio_xy"]) == block["n_kept"]
        assert set(block["symmetry_lines"]) == {"x = 0", "x = W/2"}
    assert rec["sequential"]["error_unit"] == rec["uniform_load"]["error_unit"] == "packs"
    # the hard ceiling carries compression below the source; the maps have their grid shapes
    m = r.maps["sequential_ceiling"]
    assert np.nanmean(m.sigma[m.y < -1.5, :, 1, 1]) > 0
    for m in r.maps.values():
        assert m.sigma.shape == (m.y.size, m.x.size, 2, 2) and m.count.shape == m.sigma.shape[:2]
    assert r.maps["elastic_strip"].count.max() == 1


def test_null_stress_is_deterministic(packs, result):
    seq, iso = packs
    again = null_stress(
        seq,
        iso,
        MODULI,
        {"phi": 44.0, "phi_error": 2.0},
        settings=SETTINGS,
        response=RESPONSE,
        seed=5,
        sequential_id="s",
        isotropic_id="i",
    )
    a, b = result[0].record, again.record
    np.testing.assert_array_equal(a["sequential"]["ratio_xx"], b["sequential"]["ratio_xx"])
    assert a["sequential"]["fit"] == b["sequential"]["fit"]
    assert (
        a["uniform_load"]["sequential"][1]["ratio_xx_stderr"]
        == (b["uniform_load"]["sequential"][1]["ratio_xx_stderr"])
    )


def test_null_stress_refuses_missing_systems(packs):
    seq, _ = packs
    with pytest.raises(IsostaticError, match="needs sequential and isotropic packs"):
        null_stress(
            seq,
            [],
            MODULI,
            {"phi": 44.0, "phi_error": 2.0},
            settings=SETTINGS,
            response=RESPONSE,
            seed=5,
            sequential_id="s",
            isotropic_id="i",
        )
    with pytest.raises(IsostaticError, match="no pack with status ok"):
        null_stress(
            seq,
            seq,
            [],
            {"phi": 44.0, "phi_error": 2.0},
            settings=dataclasses.replace(SETTINGS, packs=1),
            response=RESPONSE,
            seed=5,
            sequential_id="s",
            isotropic_id="i",
        )


def test_one_pack_reports_no_bootstrap_error(packs):
    """A resample of one pack is that pack: its spread (zero) is no error bar."""
    seq, iso = packs
    r = null_stress(
        seq,
        iso,
        MODULI,
        {"phi": 44.0, "phi_error": 2.0},
        settings=dataclasses.replace(SETTINGS, packs=1),
        response=RESPONSE,
        seed=5,
        sequential_id="s",
        isotropic_id="i",
    )
    rec = r.record
    assert rec["realisations"]["sequential_packs"] == rec["realisations"]["isotropic_packs"] == 1
    assert "eta_bootstrap_stderr" not in rec["sequential"]
    assert rec["sequential"]["n_dropped_noise"] == 0  # no bootstrap: no noise cut
    for row in rec["uniform_load"]["sequential"]:
        assert row["ratio_xx_stderr"] is None and row["error_unit"] is None
    if rec["sqrt_eta_vs_tan_phi"] is not None:
        assert rec["sqrt_eta_vs_tan_phi"]["error_unit"] == "fit"
