"""Response experiments: per-pack computation against an independent dense solve, forcing rules,
worker-count invariance, failure bookkeeping, and the analysis on tiny synthetic stores."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from isostatic.experiments.angle_table import PAPER_VALUES
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.network import ContactNetwork, minimum_image
from isostatic.observables.realisations import common_x_range, pack_responses
from isostatic.packs.sequential import sequential
from isostatic.seeding import derive_rng
from isostatic.workflow.config import point_by_id, validate_config
from isostatic.workflow.jobs.analyse import (
    angle_table_job,
    light_cone_job,
    noise_function_job,
)
from isostatic.workflow.jobs.respond import ResponseFailureError, run_response_job
from isostatic.workflow.stores import (
    read_arrays,
    read_packs,
    read_responses,
    write_arrays,
    write_ensemble,
    write_responses,
)


def small_pack(seed: int = 1, n: int = 80, width: float = 9.0) -> ContactNetwork:
    return sequential(n_beads=n, width=width, alpha=1.4, dispersity="bidisperse", seed=seed)


def dense_reference(net: ContactNetwork, bead: int, depth: float, bw: float, h: float, lo, hi):
    """Own M, dense solve, own G and own binning (point weighting) of one downward point force."""
    n_beads, n_c = net.n_beads, net.n_contacts
    i, j = net.contacts[:, 0], net.contacts[:, 1]
    d = minimum_image(net.positions[j] - net.positions[i], net.box, net.periodic)
    length = np.hypot(d[:, 0], d[:, 1])
    nrm = d / length[:, None]
    m = np.zeros((2 * n_beads, n_c))
    for c in range(n_c):
        for end, bead_k, sign in ((0, i[c], 1.0), (1, j[c], -1.0)):
            if net.end_active[c, end] and not net.fixed[bead_k]:
                m[2 * bead_k : 2 * bead_k + 2, c] += sign * nrm[c]
    rows = np.flatnonzero(np.repeat(~net.fixed, 2))
    load = np.zeros(2 * n_beads)
    load[2 * bead + 1] = -1.0
    f = np.linalg.solve(m[rows], load[rows])  # square and invertible for sequential packs
    g_y = f * length * nrm[:, 1] * (-nrm[:, 1])  # F_hat = (0, -1), |F| = 1
    r_i, r_j = net.radii[i], net.radii[j]
    point = net.positions[i] + (r_i / (r_i + r_j))[:, None] * d
    y0 = net.positions[bead, 1] - depth
    rel = point[:, 0] - net.positions[bead, 0]
    rel -= net.box[0] * np.floor(rel / net.box[0] + 0.5)
    nbins = round((hi - lo) / bw)
    prof = np.zeros(nbins)
    for c in range(n_c):
        dy = point[c, 1] - y0
        k = math.floor((rel[c] - lo) / bw)
        if -h / 2 <= dy < h / 2 and 0 <= k < nbins:
            prof[k] += g_y[c]
    return prof / (bw * h), f


def test_pack_responses_match_an_independent_dense_computation():
    net = small_pack()
    settings = ResponseSettings(depth=3.0, bin_width=0.5, strip_height=1.0, forcings=4)
    beads = choose_forcings(forcing_candidates(net, settings), 4, derive_rng(5, "t"))
    assert beads.size == 4
    x_range = common_x_range([net], 0.5)
    res = pack_responses(net, beads, settings, x_range)
    assert res.status == ("ok",) * 4
    assert np.all(res.residual < 1e-12)
    for k, b in enumerate(beads):
        ref, f = dense_reference(net, int(b), 3.0, 0.5, 1.0, *x_range)
        np.testing.assert_allclose(res.profiles[k, :, 1], ref, rtol=1e-9, atol=1e-12)
        assert res.max_abs_force[k] == pytest.approx(np.abs(f).max(), rel=1e-9)
        # A downward force gives a compressive (negative) G_y response on average.
        assert res.integral[k, 1] < 0
    np.testing.assert_allclose(res.forcing_position, net.positions[beads])


def test_forcing_candidates_follow_the_rule_and_choice_is_seeded():
    net = small_pack(seed=2, n=150, width=10.0)
    s = ResponseSettings(depth=4.0, forcings=5, surface_band=2.0, floor_margin=1.0)
    cand = forcing_candidates(net, s)
    assert cand.size >= 5
    y = net.positions[:, 1]
    floor = y[net.fixed].max()
    assert not net.fixed[cand].any()
    assert np.all(y[cand] >= floor + 5.0)
    # Every candidate is within the band of the highest free bead within one diameter in x.
    for b in cand:
        dx = minimum_image(net.positions - net.positions[b], net.box, net.periodic)[:, 0]
        near = (~net.fixed) & (np.abs(dx) <= 1.0)
        assert y[b] >= y[near].max() - 2.0
    a = choose_forcings(cand, 5, derive_rng(1, "response", "p", 0))
    b = choose_forcings(cand, 5, derive_rng(1, "response", "p", 0))
    c = choose_forcings(cand, 5, derive_rng(1, "response", "p", 1))
    np.testing.assert_array_equal(a, b)
    assert len(set(a.tolist())) == 5 and not np.array_equal(a, c)
    # Interior rule (isotropic packs): above depth + margin and in the upper half.
    si = ResponseSettings(depth=2.0, forcings=3, rule="interior", floor_margin=2.0)
    ci = forcing_candidates(net, si)
    assert ci.size and np.all(y[ci] >= floor + 4.0)


def test_common_x_range_has_a_centred_bin_and_fits_every_pack():
    nets = [small_pack(width=9.0), small_pack(seed=3, width=8.2)]
    lo, hi = common_x_range(nets, 0.5)
    assert lo == -hi and (hi / 0.5 - 0.5) == round(hi / 0.5 - 0.5)
    assert hi <= 4.1


def floppy_pack() -> tuple[ContactNetwork, int]:
    """A sequential pack with one support contact of its last bead removed (one floppy mode)."""
    net = small_pack(seed=4)
    top = net.n_beads - 1
    while net.fixed[top]:
        top -= 1
    # The last deposited bead: the free bead with the largest index among its support contacts.
    c = np.flatnonzero((net.contacts == top).any(axis=1))
    keep = np.ones(net.n_contacts, dtype=bool)
    keep[c[0]] = False
    return net.replace(contacts=net.contacts[keep], end_active=net.end_active[keep]), top


def test_failing_realisation_is_recorded_with_its_status(tmp_path):
    net, top = floppy_pack()
    settings = ResponseSettings(depth=3.0, forcings=3, cluster=False)
    others = [b for b in forcing_candidates(net, settings) if b != top][:2]
    beads = [top, *others]
    res = pack_responses(net, beads, settings, common_x_range([net], 0.5), pack_index=7)
    assert res.status[0] == "solve_failed"
    assert "not in the image of M" in res.reason[0]
    assert np.all(np.isnan(res.profiles[0]))
    assert res.status[1:] == ("ok", "ok")
    path = write_responses(tmp_path / "r.zarr", [res], {"depth": 3.0, "point_id": "x/y"})
    arrays, attrs = read_responses(path)
    assert arrays["profiles"].shape[0] == 2  # failures are never stored as profiles
    assert arrays["failures/status"].tolist() == ["solve_failed"]
    assert arrays["failures/forcing_bead"].tolist() == [top]
    assert arrays["failures/pack_index"].tolist() == [7]
    assert attrs["n_failed"] == 1 and attrs["failure_rate"] == pytest.approx(1 / 3)


BIDISPERSE = "sequential/bidisperse_alpha1.4_N80"


def tiny_config(**ensemble) -> dict:
    return validate_config(
        {
            "seed": 11,
            "sweep": {"sequential": {"bidisperse_alpha": [1.4], "n_beads": [80]}},
            "ensemble": {"forcings_per_pack": {"sequential": 3}, **ensemble},
            "response": {"depth": 3.0},
        }
    )


def ensemble_store(tmp_path, networks, name="e.zarr", point_id=BIDISPERSE):
    """A store of ``networks`` that carries the identity of ``point_id`` (readers check it)."""
    dispersity, alpha = ("polydisperse", 2.0) if "polydisperse" in point_id else ("bidisperse", 1.4)
    config = validate_config(
        {"seed": 11, "sweep": {"sequential": {f"{dispersity}_alpha": [alpha], "n_beads": [80]}}}
    )
    point = point_by_id(config, point_id)
    return write_ensemble(
        tmp_path / name,
        networks,
        attrs={
            "family": "sequential",
            "parameters": dict(point.parameters),
            "config_seed": 11,
            "point_id": point.id,
        },
        scalars={"pack_index": np.arange(len(networks), dtype=np.int64)},
    )


def _run_response(point_id, config, store, out, threads=1, log_path=None):
    """run_response_job with the values the Snakefile passes as params, taken from a config."""
    config = validate_config(config)
    point = point_by_id(config, point_id)
    return run_response_job(
        point, store, out, settings=ResponseSettings.from_config(config, point.family),
        seed=config["seed"], max_failure_rate=config["ensemble"]["max_failure_rate"],
        threads=threads, log_path=log_path,
    )  # fmt: skip


def test_job_gives_identical_arrays_with_one_or_two_workers(tmp_path):
    config = tiny_config()
    store = ensemble_store(tmp_path, [small_pack(seed=s) for s in (1, 2, 3)])
    point = "sequential/bidisperse_alpha1.4_N80"
    one = _run_response(point, config, store, tmp_path / "one.zarr", threads=1)
    two = _run_response(point, config, store, tmp_path / "two.zarr", threads=2,
                        log_path=tmp_path / "log.txt")  # fmt: skip
    a1, attrs1 = read_arrays(one)
    a2, attrs2 = read_arrays(two)
    assert sorted(a1) == sorted(a2)
    for name in a1:
        np.testing.assert_array_equal(a1[name], a2[name], err_msg=name)
    assert a1["profiles"].shape[0] == 9 and attrs1["n_failed"] == 0
    assert {k: v for k, v in attrs1.items() if k != "created"} == {
        k: v for k, v in attrs2.items() if k != "created"
    }
    assert "pack 2 done" in (tmp_path / "log.txt").read_text()


def test_auto_cluster_makes_a_floppy_pack_balanceable_and_leaves_rigid_packs_alone():
    net, top = floppy_pack()
    settings = ResponseSettings(depth=3.0, forcings=3)  # cluster="auto"
    others = [b for b in forcing_candidates(net, settings) if b != top][:2]
    res = pack_responses(net, [top, *others], settings, common_x_range([net], 0.5))
    assert res.status == ("ok",) * 3
    assert res.cluster_beads[0] >= 2 and np.all(res.residual < 1e-9)
    rigid = small_pack()
    beads = forcing_candidates(rigid, settings)[:3]
    auto = pack_responses(rigid, beads, settings, common_x_range([rigid], 0.5))
    point = pack_responses(
        rigid, beads, ResponseSettings(depth=3.0, forcings=3, cluster=False),
        common_x_range([rigid], 0.5),
    )  # fmt: skip
    assert auto.cluster_beads.tolist() == [1, 1, 1]
    np.testing.assert_array_equal(auto.profiles, point.profiles)


def test_job_fails_above_the_failure_rate_and_writes_nothing(tmp_path):
    # Packs too shallow for depth + margin: every realisation fails with "no_candidate".
    shallow = [small_pack(seed=s, n=20, width=9.0) for s in (1, 2)]
    config = tiny_config(max_failure_rate=0.4)
    store = ensemble_store(tmp_path, shallow)
    out = tmp_path / "r.zarr"
    with pytest.raises(ResponseFailureError, match="max_failure_rate"):
        _run_response("sequential/bidisperse_alpha1.4_N80", config, store, out)
    assert not out.exists()


def synthetic_response_store(path, phi_deg, depth=5.0, r=60, seed=0, point_id="p", extra=None):
    """G_y profiles with two Gaussian peaks at +-depth tan(phi), plus noise (and ``extra``
    arrays)."""
    rng = np.random.default_rng(seed)
    x = np.arange(-10.0, 10.01, 0.5)
    x0 = depth * math.tan(math.radians(phi_deg))
    base = -(np.exp(-((x - x0) ** 2) / 0.8) + np.exp(-((x + x0) ** 2) / 0.8)) / 2.0
    prof = np.zeros((r, x.size, 2))
    prof[:, :, 1] = base + 0.05 * rng.standard_normal((r, x.size))
    edges = np.concatenate([x - 0.25, [x[-1] + 0.25]])
    arrays = {"profiles": prof, "bin_centres": x, "bin_edges": edges,
              "pack_index": np.repeat(np.arange(r // 10), 10), **(extra or {})}  # fmt: skip
    attrs = {"depth": depth, "bin_width": 0.5, "point_id": point_id, "config_seed": 3,
             "n_failed": 0, "skipped": ""}  # fmt: skip
    return write_arrays(path, arrays, attrs, schema="isostatic.responses")


def test_angle_table_on_tiny_synthetic_stores(tmp_path):
    config = validate_config({"seed": 3, "sweep": {"sequential": {
        "bidisperse_alpha": [1.4], "polydisperse_alpha": [2.0], "n_beads": [80]}}})  # fmt: skip
    p_bi = point_by_id(config, "sequential/bidisperse_alpha1.4_N80")
    p_poly = point_by_id(config, "sequential/polydisperse_alpha2.0_N80")
    nets_bi = [small_pack(seed=s) for s in (1, 2)]
    nets_poly = [
        sequential(n_beads=80, width=9.0, alpha=2.0, dispersity="polydisperse", seed=s)
        for s in (1, 2)
    ]
    e1 = ensemble_store(tmp_path, nets_bi, "e1.zarr")
    e2 = ensemble_store(tmp_path, nets_poly, "e2.zarr", "sequential/polydisperse_alpha2.0_N80")
    r1 = synthetic_response_store(tmp_path / "r1.zarr", 40.0, point_id=p_bi.id)
    r2 = synthetic_response_store(tmp_path / "r2.zarr", 30.0, seed=1, point_id=p_poly.id)
    csv_path, md_path = tmp_path / "t.csv", tmp_path / "t.md"
    phis = [tmp_path / "phi1.json", tmp_path / "phi2.json"]
    for point, ens, resp, phi in zip((p_bi, p_poly), (e1, e2), (r1, r2), phis, strict=True):
        light_cone_job(point, ens, resp, phi, tmp_path / "lc.png", tmp_path / "lc.json")
    lines = []
    rows = angle_table_job([p_bi, p_poly], [e1, e2], [r1, r2], phis, csv_path, md_path,
                           progress=lines.append)  # fmt: skip
    assert lines == [f"row 1 of 2: {p_bi.id}", f"row 2 of 2: {p_poly.id}"]
    with open(csv_path, newline="") as fh:
        got = list(csv.DictReader(fh))
    assert [g["type"] for g in got] == ["bidisperse", "polydisperse"]
    bi, poly = rows
    # The science of the row (<theta> by the paper's rules recomputed inline, phi by the
    # named estimators) is tested in memory in tests/experiments/test_angle_table.py; here the
    # job's reading of the stores and its CSV / Markdown.
    assert bi["theta_rule"] == "large-bead downward contacts"
    assert poly["theta_rule"] == "all contacts"
    assert got[0]["phi_estimator"] == "depth-5 mean-profile peak"
    assert got[0]["phi_error_unit"] == "packs"  # 6 packs of 10 realisations in the store
    assert float(got[0]["phi_deg"]) == pytest.approx(bi["phi_deg"], rel=1e-12)
    assert bi["phi_status"] == "two_peaks"
    # Fixed tolerance from the synthetic store: the three-point parabola on these Gaussian
    # peaks (std 0.63, bins 0.5) is biased by at most 0.12 deg (noise-free), and the noise
    # (0.05 per bin, 60 realisations) moves phi by ~0.06 deg (1 sigma): 0.12 + 5 x 0.06 < 0.5.
    assert abs(bi["phi_deg"] - 40.0) < 0.5
    assert abs(poly["phi_deg"] - 30.0) < 0.5
    assert bi["packs"] == 2 and bi["realisations"] == 60 and bi["N"] == 80
    assert (bi["paper_theta_deg"], bi["paper_phi_deg"]) == (43.4, 40.0)
    assert poly["paper_phi_deg"] == PAPER_VALUES[("sequential", "polydisperse", 2.0)][2]
    assert float(got[0]["packing_fraction"]) == pytest.approx(
        np.mean([n.info["packing_fraction"] for n in nets_bi])
    )
    md = md_path.read_text()
    assert md.count("\n| sequential |") == 2 and "43.4 +- 0.6" in md


def test_light_cone_and_noise_figures_from_synthetic_stores(tmp_path):
    config = validate_config(
        {"seed": 3, "sweep": {"sequential": {"bidisperse_alpha": [1.4], "n_beads": [80]}}}
    )
    point = point_by_id(config, "sequential/bidisperse_alpha1.4_N80")
    store = synthetic_response_store(tmp_path / "r.zarr", 40.0, point_id=point.id)
    ens = ensemble_store(tmp_path, [small_pack(seed=s) for s in range(6)])
    light_cone_job(point, ens, store, tmp_path / "phi.json", tmp_path / "lc.png",
                   tmp_path / "lc.json")  # fmt: skip
    fit = json.loads((tmp_path / "lc.json").read_text())
    assert fit["fit"]["status"] == "two_peaks" and abs(fit["fit"]["phi"] - 40.0) < 2.0
    # The figure's angle is the table's headline estimator, its error over packs.
    assert fit["phi_estimator"] == "depth-5 mean-profile peak" and fit["error_unit"] == "packs"
    assert fit["fit"]["phi_error"] >= fit["fit"]["resolution"]
    assert (tmp_path / "lc.png").stat().st_size > 10_000
    noise_function_job([("synthetic", store)], 3, 5, tmp_path / "n.png", tmp_path / "n.json")
    curve = json.loads((tmp_path / "n.json").read_text())["curves"][0]
    assert curve["N_R"] == [1, 2, 4, 8, 16]
    # Independent noise: c ~ N_R^-1/2 while the noise dominates the difference.
    assert -0.75 < curve["log_log_slope"] < -0.3
    # The slope is noise_slope's: weighted, with an error, and the JSON says so.
    assert 0 < curve["log_log_slope_err"] < 0.2
    assert "noise_slope" in json.loads((tmp_path / "n.json").read_text())["slope_estimator"]


def test_light_cone_figure_prints_the_angle_tables_phi_on_a_forcing_window(tmp_path):
    # Packs that name a forcing window (as the open-line kagome lattice does): the figure and
    # its JSON analyse the forcings inside it, as the angle table does, and print its headline.
    config = validate_config(
        {"seed": 3, "sweep": {"sequential": {"bidisperse_alpha": [1.4], "n_beads": [80]}}}
    )
    point = point_by_id(config, "sequential/bidisperse_alpha1.4_N80")
    nets = [small_pack(seed=s) for s in range(6)]
    nets = [dataclasses.replace(n, info={**n.info, "forcing_x_range": [0.0, 5.0]}) for n in nets]
    ens = ensemble_store(tmp_path, nets)
    x = np.random.default_rng(4).uniform(0.0, 9.0, 60)
    store = synthetic_response_store(tmp_path / "r.zarr", 40.0, point_id=point.id,
                                     extra={"forcing_position": np.column_stack([x, 0 * x])})
    phi = tmp_path / "phi.json"
    light_cone_job(point, ens, store, phi, tmp_path / "lc.png", tmp_path / "lc.json")
    fit = json.loads((tmp_path / "lc.json").read_text())
    (row,) = angle_table_job([point], [ens], [store], [phi], tmp_path / "t.csv",
                             tmp_path / "t.md")  # fmt: skip
    inside = int(np.count_nonzero(x <= 5.0))
    assert fit["n_realisations"] == row["realisations"] == inside < 60
    assert fit["n_stored_realisations"] == 60
    # The figure's cone is the table's paper-estimator column, value and error.
    assert fit["fit"]["phi"] == pytest.approx(row["phi_deg"], rel=1e-12)
    assert fit["fit"]["phi_error"] == pytest.approx(row["phi_err_deg"], rel=1e-12)
    assert fit["phi_estimator"] == row["phi_estimator"]


def multi_depth_store(path, plain, point_id, phi_deg, packs=2, overwrite=False):
    """``plain``'s store with the same cone at depths 3, 5 and 7 (peaks at +-d tan(phi)),
    ``packs`` packs of 60 / packs realisations."""
    arrays, _ = read_arrays(plain)
    x = np.asarray(arrays["bin_centres"])
    depths = np.array([3.0, 5.0, 7.0])
    rng = np.random.default_rng(0)
    multi = np.zeros((60, depths.size, x.size, 2))
    for j, d in enumerate(depths):
        x0 = d * math.tan(math.radians(phi_deg))
        base = -(np.exp(-((x - x0) ** 2) / 0.8) + np.exp(-((x + x0) ** 2) / 0.8)) / 2.0
        multi[:, j, :, 1] = base + 0.05 * rng.standard_normal((60, x.size))
    arrays = {k: arrays[k] for k in ("profiles", "bin_centres", "bin_edges")}
    arrays.update(depth_profiles=multi, depths=depths,
                  pack_index=np.repeat(np.arange(packs), 60 // packs))  # fmt: skip
    attrs = {"depth": 5.0, "bin_width": 0.5, "point_id": point_id, "config_seed": 3,
             "n_failed": 0, "skipped": ""}  # fmt: skip
    return write_arrays(path, arrays, attrs, schema="isostatic.responses", overwrite=overwrite)


def test_light_cone_job_maps_depth_profiles_and_refuses_a_store_without(tmp_path):
    config = validate_config(
        {"seed": 3, "sweep": {"sequential": {"bidisperse_alpha": [1.4], "n_beads": [80]}}}
    )
    point = point_by_id(config, "sequential/bidisperse_alpha1.4_N80")
    ens = ensemble_store(tmp_path, [small_pack(seed=s) for s in (1, 2)])
    plain = synthetic_response_store(tmp_path / "plain.zarr", 40.0, point_id=point.id)
    with pytest.raises(ValueError, match="depth_profiles"):
        light_cone_job(point, ens, plain, tmp_path / "phi0.json", tmp_path / "lc0.png",
                       tmp_path / "lc0.json", tmp_path / "none.png")  # fmt: skip
    assert not (tmp_path / "none.png").exists() and not (tmp_path / "lc0.png").exists()
    assert not (tmp_path / "phi0.json").exists()
    store = multi_depth_store(tmp_path / "multi.zarr", plain, point.id, 40.0)
    light_cone_job(point, ens, store, tmp_path / "phi.json", tmp_path / "lc.png",
                   tmp_path / "lc.json", tmp_path / "map.png")  # fmt: skip
    assert (tmp_path / "map.png").stat().st_size > 10_000


def test_a_phi_estimates_file_is_read_only_beside_the_store_it_was_computed_from(tmp_path):
    # The light-cone job's phi-estimates file replaces a second pack bootstrap in the angle
    # table and the relation study, so its reader refuses a file of another point or seed, and
    # one computed from a response store that has since changed.
    from isostatic.experiments.angle_table import point_phi_estimates
    from isostatic.workflow.identity import StoreIdentityError
    from isostatic.workflow.phi_file import read_phi_estimates

    config = validate_config({"seed": 3, "sweep": {"sequential": {
        "bidisperse_alpha": [1.4, 2.0], "n_beads": [80]}}})  # fmt: skip
    point = point_by_id(config, "sequential/bidisperse_alpha1.4_N80")
    other = point_by_id(config, "sequential/bidisperse_alpha2.0_N80")
    ens = ensemble_store(tmp_path, [small_pack(seed=s) for s in range(6)])
    plain = synthetic_response_store(tmp_path / "plain.zarr", 40.0, point_id=point.id)
    store = multi_depth_store(tmp_path / "r.zarr", plain, point.id, 40.0, packs=6)
    phi = tmp_path / "phi.json"
    light_cone_job(point, ens, store, phi, tmp_path / "lc.png", tmp_path / "lc.json")
    got = read_phi_estimates(phi, point, store, 3)
    networks, pack_ids = read_packs(ens)
    arrays, attrs = read_responses(store)
    want = point_phi_estimates(point, networks, arrays, attrs, seed=3, pack_ids=pack_ids)
    assert got.estimates["depth_fit"].unit == "packs"
    for name, e in want.estimates.items():
        np.testing.assert_array_equal(got.estimates[name].samples, e.samples)
    with pytest.raises(StoreIdentityError, match="point_id"):
        read_phi_estimates(phi, other, store, 3)
    with pytest.raises(StoreIdentityError, match="config_seed"):
        read_phi_estimates(phi, point, store, 4)
    # The file's layout is the one docs/store_schema.md describes, key by key.
    doc = (Path(__file__).resolve().parents[2] / "docs" / "store_schema.md").read_text()
    doc = doc[doc.index("## Phi-estimates files"):]
    record = json.loads(phi.read_text())
    keys = {*record, *record["phi"], *record["phi"]["estimates"], *record["responses"],
            *record["phi"]["estimates"]["depth_fit"], *record["phi"]["extra"]}  # fmt: skip
    assert not [k for k in keys if f"`{k}`" not in doc], "undocumented keys"
    # The public reader gives the same estimates, and checks what it is asked to.
    from isostatic.workflow.readers import open_phi_estimates

    public = open_phi_estimates(phi, expect={"point_id": point.id}, responses=store)
    assert public.estimates["depth_fit"].estimate == want.estimates["depth_fit"].estimate
    assert open_phi_estimates(phi).n_packs == 6
    # The same point's store, made again with other responses: the file is stale.
    multi_depth_store(tmp_path / "r.zarr", plain, point.id, 41.0, packs=6, overwrite=True)
    with pytest.raises(StoreIdentityError, match=r"responses\.sha256"):
        read_phi_estimates(phi, point, store, 3)
    with pytest.raises(StoreIdentityError, match=r"responses\.sha256"):
        open_phi_estimates(phi, responses=store)
