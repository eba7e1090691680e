"""Contact-swap experiments in memory (isostatic.experiments.contact_swaps; paper Sec. VI).

Small packs and short swap runs: the swap stages, the shared forcing beads, the summary's
estimators (light cone and two-peak contrast bootstrapped over packs, the library's noise slope)
and the contact-angle figure record. The swap move itself is tested in tests/library.
"""

import math

import numpy as np
import pytest

from isostatic.experiments.contact_swaps import (
    ISOTROPIC_EXPERIMENTS,
    SEQUENTIAL_EXPERIMENTS,
    SwapSettings,
    angle_figures,
    experiment_summary,
    isotropic_swaps,
    kagome_mean_angle,
    sequential_swaps,
    stage_summaries,
    summarise_swaps,
    swap_noise_function,
    two_peak_significance,
)
from isostatic.forcing import ResponseSettings
from isostatic.observables.angles import mean_contact_angle
from isostatic.observables.noise import noise_slope
from isostatic.packs import sequential
from isostatic.packs.contact_swaps import folded_density
from isostatic.packs.jammed import jammed

SWAP = SwapSettings(packs=2, forcings_per_pack=4, bins=45, neighbour_factor=1.6,
                    hyperstatic_factor=1.15, hyperstatic_neighbour_factor=1.3, stop_rate=0.02,
                    window=100, max_attempts=300, target=None)  # fmt: skip
SEQ_SETTINGS = ResponseSettings(depth=3.0, forcings=4, rule="surface")


@pytest.fixture(scope="module")
def seq_packs():
    return [sequential(96, math.sqrt(96), 1.4, seed=np.random.default_rng(20 + i))
            for i in range(2)]  # fmt: skip


@pytest.fixture(scope="module")
def seq_run(seq_packs):
    return sequential_swaps(seq_packs, [0, 1], SEQ_SETTINGS, SWAP, seed=5, point_id="seq/test")


def test_settings_round_trip_and_config():
    import dataclasses

    assert SwapSettings.from_dict(dataclasses.asdict(SWAP)) == SWAP
    section = {**dataclasses.asdict(SWAP), "target": [1.0, 2.0, 3.0], "enabled": True,
               "sequential_point": None, "isotropic_point": None}  # fmt: skip
    s = SwapSettings.from_config({"contact_swaps": section})
    assert s.target == (1.0, 2.0, 3.0) and s.bins == 3  # a target sets the bins
    np.testing.assert_array_equal(s.target_density(), [1.0, 2.0, 3.0])
    np.testing.assert_allclose(SWAP.target_density(), np.full(45, 2 / np.pi))


def test_sequential_swaps_stages_and_shared_forcings(seq_run, seq_packs):
    assert seq_run.experiments == SEQUENTIAL_EXPERIMENTS and len(seq_run.packs) == 2
    for pack, net in zip(seq_run.packs, seq_packs, strict=True):
        assert set(pack.responses) == set(SEQUENTIAL_EXPERIMENTS)
        # every variant of a pack is forced at the same beads
        beads = {n: tuple(r.forcing_bead) for n, r in pack.responses.items()}
        assert len(set(beads.values())) == 1, beads
        for stage in ("sequential_flat", "sequential_restored", "hyperstatic_peaked"):
            rec = pack.records[stage]
            assert "failed" not in rec, rec
            assert rec["final_distance"] <= rec["initial_distance"]
            assert 0 < rec["acceptances"] <= rec["attempts"] <= SWAP.max_attempts
        # swaps move contacts, they neither add nor remove them; hyperstatic packs have more
        z = pack.coordination
        assert z["sequential_flat"] == z["sequential_original"] == z["sequential_restored"]
        assert z["hyperstatic_peaked"] == z["hyperstatic_original"] > z["sequential_original"]
        assert math.isclose(pack.mean_angle_deg["sequential_original"],
                            mean_contact_angle(net).mean, rel_tol=1e-12)  # fmt: skip
        # flattening toward the flat P(theta) moves <theta> toward 45 degrees
        assert abs(pack.mean_angle_deg["sequential_flat"] - 45.0) < abs(
            pack.mean_angle_deg["sequential_original"] - 45.0
        )
    angles = seq_run.angles()
    v = [p.mean_angle_deg["sequential_flat"] for p in seq_run.packs]
    assert math.isclose(angles["sequential_flat"]["theta_mean_deg"], np.mean(v))
    assert math.isclose(
        angles["sequential_flat"]["theta_sem_deg"], np.std(v, ddof=1) / math.sqrt(2)
    )
    n_att, n_bad, _ = seq_run.failures("sequential_original")
    assert n_att == 2 * SEQ_SETTINGS.forcings and 0 <= n_bad <= n_att


def test_a_parallel_mapper_gives_the_serial_result(seq_run, seq_packs):
    calls = []

    def mapper(func, arguments):
        calls.append(len(arguments))
        return [func(*a) for a in reversed(arguments)][::-1]  # any order of execution

    again = sequential_swaps(seq_packs, [0, 1], SEQ_SETTINGS, SWAP, seed=5, point_id="seq/test",
                             mapper=mapper)  # fmt: skip
    assert calls == [2]

    def timeless(records):  # wall times differ between runs
        return [{s: {k: v for k, v in r.items() if k != "seconds"} for s, r in p["swaps"].items()}
                for p in records]  # fmt: skip

    assert timeless(again.pack_records()) == timeless(seq_run.pack_records())
    for a, b in zip(again.packs, seq_run.packs, strict=True):
        for name in SEQUENTIAL_EXPERIMENTS:
            np.testing.assert_array_equal(a.responses[name].profiles, b.responses[name].profiles)


def test_isotropic_swaps_toward_the_pooled_sequential_density(seq_packs):
    iso = [jammed(64, 1.4, seed=164)]
    settings = ResponseSettings(depth=3.0, forcings=3, rule="interior", floor_margin=1.0,
                                cluster=True)  # fmt: skip
    run = isotropic_swaps(iso, [0], seq_packs, settings, SWAP, seed=5, point_id="iso/test")
    np.testing.assert_array_equal(run.target, folded_density(seq_packs, SWAP.bins).density)
    assert run.experiments == ISOTROPIC_EXPERIMENTS
    (pack,) = run.packs
    rec = pack.records["isotropic_peaked"]
    # floor cut + ceiling: the isotropic variant with M of full row rank, so the swap runs
    assert "failed" not in rec, rec
    np.testing.assert_allclose(rec["target"], run.target, rtol=1e-12)
    assert rec["final_distance"] < rec["initial_distance"]
    assert pack.coordination["isotropic_ceiling_original"] > 0


# ------------------------------------------------------------------------------ estimators
X = np.arange(-10.0, 10.5, 0.5)


def _profiles(rng, phi_deg, packs, per_pack, depth=4.0, noise=0.3, pack_noise=0.0):
    """G_y (negative: compressive) with two Gaussian peaks at +-depth tan(phi), or one central
    peak for phi = 0; each pack adds its own offset (correlated realisations)."""
    xc = depth * math.tan(math.radians(phi_deg))
    shape = np.exp(-((X - xc) ** 2) / 2) + np.exp(-((X + xc) ** 2) / 2)
    rows, index = [], []
    for p in range(packs):
        offset = pack_noise * rng.standard_normal(X.size)
        for _ in range(per_pack):
            rows.append(-(shape + offset + noise * rng.standard_normal(X.size)))
            index.append(p)
    return np.array(rows), np.array(index)


def test_two_peak_contrast_sign_and_pack_resampling():
    rng = np.random.default_rng(1)
    cones, idx = _profiles(rng, 35.0, 8, 10)
    x_c = 4.0 * math.tan(math.radians(35.0))
    c, sig = two_peak_significance(cones, X, x_c, np.random.default_rng(2), pack_index=idx)
    assert c > 0 and sig > 5
    central, idx = _profiles(rng, 0.0, 8, 10)
    c, sig = two_peak_significance(central, X, x_c, np.random.default_rng(2), pack_index=idx)
    assert c < 0 and sig < -5
    # Realisations of a pack that share its offset are correlated: resampling packs gives the
    # wider (honest) error, so a smaller significance than resampling realisations.
    corr, idx = _profiles(rng, 35.0, 8, 10, noise=0.05, pack_noise=0.3)
    by_packs = two_peak_significance(corr, X, x_c, np.random.default_rng(3), pack_index=idx)
    by_rows = two_peak_significance(corr, X, x_c, np.random.default_rng(3))
    assert by_packs[0] == by_rows[0]
    assert 0 < by_packs[1] < 0.6 * by_rows[1]
    one = two_peak_significance(corr[:1], X, x_c, np.random.default_rng(3))
    assert math.isnan(one[1])


def test_noise_slope_is_the_library_estimator():
    rng = np.random.default_rng(4)
    profiles = -1.0 - rng.standard_normal((256, X.size))  # independent: c ~ N_R^-1/2
    nf, fit, c_last = swap_noise_function(profiles, np.random.default_rng(5), 10)
    assert nf.n_realisations.tolist() == [1, 2, 4, 8, 16, 32, 64, 128]
    assert fit == noise_slope(nf, min_size=4)
    assert abs(fit.slope + 0.5) < 0.1 and fit.n_points == 6
    assert c_last == nf.mean[-1]
    assert swap_noise_function(profiles[:3], np.random.default_rng(5), 10) == (None, None, math.nan)


def _store(name, profiles, pack_index, depth=4.0):
    arrays = {"profiles": np.stack([np.zeros_like(profiles), profiles], axis=-1),
              "bin_centres": X, "pack_index": pack_index,
              "condition_estimate": np.full(len(profiles), 10.0),
              "max_abs_force": np.linspace(1.0, 2.0, len(profiles))}  # fmt: skip
    return arrays, {"experiment": name, "depth": depth, "n_failed": 0, "mean_coordination": 3.0}


def test_summary_rows_name_their_estimators_and_units():
    rng = np.random.default_rng(6)
    ref, ref_idx = _profiles(rng, 30.0, 6, 20)
    flat, flat_idx = _profiles(rng, 0.0, 6, 20)
    stores = {"sequential_original": _store("sequential_original", ref, ref_idx),
              "sequential_flat": _store("sequential_flat", flat, flat_idx)}  # fmt: skip
    record = {
        "attempts": 10,
        "acceptances": 4,
        "initial_distance": 1.0,
        "final_distance": 0.5,
        "final_acceptance_rate": 0.1,
        "fallback_checks": 0,
        "seconds": 1.0,
        "mean_angle_before_deg": 40.0,
        "mean_angle_after_deg": 44.0,
        "stop_reason": "rate",
    }
    swaps = {"sequential_swaps": {
        "experiments": {"sequential_flat": {"theta_mean_deg": 44.0, "theta_sem_deg": 0.5,
                                            "coordination": 3.0, "n_packs": 6}},
        "packs": [{"pack_index": 0, "swaps": {"sequential_flat": record}},
                  {"pack_index": 1, "swaps": {"sequential_flat": {**record, "attempts": 20}}},
                  {"pack_index": 2, "swaps": {"sequential_flat": {"failed": "swap_failed: x"}}}],
    }}  # fmt: skip
    summary = summarise_swaps(stores, swaps, seed=3, n_splits=5)
    assert abs(summary.reference_phi_deg - 30.0) < 2.0
    assert math.isclose(summary.cone_x, 4.0 * math.tan(math.radians(summary.reference_phi_deg)))
    rows = {r["experiment"]: r for r in summary.rows}
    seq = rows["sequential_original"]
    assert seq["cone_status"] == "two_peaks" and abs(seq["phi_deg"] - 30.0) < 2.0
    assert seq["phi_error_unit"] == seq["two_peak_error_unit"] == "packs"
    assert seq["phi_err_deg"] > 0 and seq["two_peak_significance"] > 3
    assert rows["sequential_flat"]["two_peak_significance"] < -3
    assert rows["sequential_flat"]["theta_mean_deg"] == 44.0
    assert rows["sequential_original"]["theta_mean_deg"] is None  # not in the swap records
    assert seq == {**experiment_summary(*stores["sequential_original"], summary.cone_x, 3, 5),
                   **{k: seq[k] for k in ("theta_mean_deg", "theta_sem_deg", "coordination",
                                          "n_packs")}}  # fmt: skip
    assert seq["noise_max_n"] == 32 and np.isfinite(seq["noise_slope"])
    (stage,) = summary.stage_rows
    assert stage == stage_summaries(swaps)[0]
    assert stage["n_packs"] == 2 and stage["failed_packs"] == 1 and stage["attempts"] == 15.0
    payload = summary.to_json()
    assert "phi_error_unit" in payload["columns"]["phi_deg"]
    assert {n for n, _ in summary.noise} == set(stores)
    assert summary.panels["sequential_original"]["cone"].phi == seq["phi_deg"]


def test_angle_figures_record(seq_packs):
    figs = angle_figures({"sequential": seq_packs}, sources={"sequential": "a.zarr"})
    rec = figs.record["sequential"]
    assert rec["store"] == "a.zarr" and rec["n_packs"] == 2
    assert math.isclose(rec["theta_mean_deg"], mean_contact_angle(seq_packs).mean)
    assert figs.size_resolved is None and figs.kagome == []
    assert figs.record["kagome_window_deg"] == [15.0, 75.0]
    mean, sem = kagome_mean_angle(seq_packs)
    assert 15.0 < mean < 75.0 and sem > 0
    assert math.isnan(kagome_mean_angle(seq_packs[:1])[1])
