"""Hyperstatic hard-ceiling experiment and the density of states before/after the ceiling
(isostatic.workflow.jobs.respond.run_isotropic_job, isostatic.workflow.jobs.spectrum)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from isostatic.floors.cuts import floor_cut, hard_ceiling
from isostatic.floors.preparations import HYPERSTATIC_FACTOR, ISOTROPIC_PREPARE
from isostatic.forcing import ResponseSettings
from isostatic.mechanics.matrices import applied_vector
from isostatic.mechanics.rank import floppy_mode_count
from isostatic.mechanics.solvers import ForceSolver
from isostatic.observables.realisations import pack_responses
from isostatic.packs.hyperstatic import nearest_neighbour_contacts
from isostatic.packs.jammed import jammed
from isostatic.workflow.config import point_by_id, validate_config
from isostatic.workflow.jobs.analyse import hard_top_job
from isostatic.workflow.jobs.respond import run_isotropic_job
from isostatic.workflow.jobs.spectrum import density_of_states_job
from isostatic.workflow.stores import read_responses, write_ensemble
from networks import dense_min_norm

POINT = "isotropic/alpha1.4_N64"


@pytest.fixture(scope="module")
def packs():
    nets = [jammed(64, 1.4, seed=s) for s in (1, 2)]
    assert all(n.info["status"] == "isostatic" for n in nets)
    return nets


def iso_config() -> dict:
    return validate_config(
        {
            "seed": 5,
            "sweep": {"isotropic": {"alpha": [1.4], "n_beads": [64]}},
            "ensemble": {"forcings_per_pack": {"isotropic": 3}},
            "response": {"depth": 2.0, "isotropic_floor_margin": 0.5},
        }
    )


def iso_store(tmp_path, networks):
    """A store of ``networks`` with the identity of POINT (the jobs' readers check it)."""
    point = point_by_id(iso_config(), POINT)
    return write_ensemble(
        tmp_path / "iso.zarr",
        networks,
        attrs={
            "family": "isotropic",
            "parameters": dict(point.parameters),
            "config_seed": 5,
            "point_id": point.id,
        },
        scalars={"pack_index": np.arange(len(networks), dtype=np.int64)},
    )


def test_hyperstatic_ceiling_experiment_on_tiny_packs(tmp_path, packs):
    config = iso_config()
    store = iso_store(tmp_path, packs)
    out = {k: tmp_path / f"{k}.zarr" for k in ("floor", "ceiling", "hyper")}
    config = validate_config(config)
    paths = run_isotropic_job(
        point_by_id(config, POINT), store,
        {"floor": out["floor"], "ceiling": out["ceiling"], "hyperstatic_ceiling": out["hyper"]},
        settings=ResponseSettings.from_config(config, "isotropic"), seed=config["seed"],
        max_failure_rate=config["ensemble"]["max_failure_rate"], threads=1,
    )  # fmt: skip
    assert len(paths) == 3
    hyp, hattrs = read_responses(out["hyper"])
    cei, cattrs = read_responses(out["ceiling"])
    assert hattrs["experiment"] == "hyperstatic_ceiling" and hattrs["n_failed"] == 0
    # Nearest-neighbour contacts at factor 1.4: Z well above the isostatic 4 (paper: ~5.6).
    assert HYPERSTATIC_FACTOR == 1.4
    assert hattrs["mean_coordination"] > 5.0
    assert cattrs["mean_coordination"] == pytest.approx(4.0, abs=0.1)
    # Same forcings as the isostatic packs with a ceiling.
    np.testing.assert_array_equal(hyp["pack_index"], cei["pack_index"])
    np.testing.assert_array_equal(hyp["forcing_bead"], cei["forcing_bead"])
    assert hyp["profiles"].shape[0] == 6
    # Min-norm solve of the wide M: force balance holds to round-off, the load is a point force.
    assert np.all(hyp["residual"] < 1e-9)
    assert set(hyp["method"].tolist()) <= {"normal", "deflated"}
    assert np.all(hyp["cluster_beads"] == 1)
    assert np.all(np.isfinite(hyp["profiles"]))
    # The compressive response below the forcing bead carries the whole unit load downwards:
    # the G_y line integral is negative and of order one.
    assert np.all(hyp["integral"][:, 1] < 0)
    # The hyperstatic network really is the floor cut + nearest neighbours + ceiling.
    net = ISOTROPIC_PREPARE["hyperstatic_ceiling"](packs[0])
    ref = hard_ceiling(nearest_neighbour_contacts(floor_cut(packs[0]), factor=1.4))
    np.testing.assert_array_equal(net.contacts, ref.contacts)
    np.testing.assert_array_equal(net.fixed, ref.fixed)
    assert net.n_contacts > packs[0].n_contacts
    # The stored realisation is the min-norm response: recompute the first one of pack 0 and
    # check its forces against an independent dense pseudo-inverse.
    settings = ResponseSettings.from_config(config, "isotropic")
    edges = hyp["bin_edges"]
    first = int(np.flatnonzero(hyp["pack_index"] == 0)[0])
    bead = int(hyp["forcing_bead"][first])
    again = pack_responses(net, [bead], settings, (edges[0], edges[-1]), 0)
    np.testing.assert_allclose(again.profiles[0], hyp["profiles"][first], rtol=1e-9, atol=1e-12)
    load = np.zeros((net.n_beads, 2))
    load[bead] = (0.0, -1.0)
    f = ForceSolver(net).solve(load).forces
    np.testing.assert_allclose(f, dense_min_norm(net, applied_vector(net, load)), atol=1e-9)

    png, fit = tmp_path / "hard_top.png", tmp_path / "hard_top.json"
    point = point_by_id(config, POINT)
    hard_top_job(point, out["ceiling"], out["floor"], png, fit, hyperstatic_path=out["hyper"])
    record = json.loads(fit.read_text())
    assert record["hyperstatic_hard_ceiling"]["n_realisations"] == 6
    assert record["hyperstatic_hard_ceiling"]["mean_coordination"] > 5.0
    assert png.stat().st_size > 10_000


def test_dos_job_on_a_tiny_store_ceiling_removes_the_floor_zero_modes(tmp_path, packs):
    config = iso_config()
    store = iso_store(tmp_path, packs)
    json_path, png = tmp_path / "dos.json", tmp_path / "dos.png"
    point = point_by_id(config, POINT)
    record = density_of_states_job(point, store, json_path, png, n_packs=2, bins=10, log_bins=6)
    assert json.loads(json_path.read_text())["point"] == POINT
    assert png.stat().st_size > 10_000
    var = record["variants"]
    assert record["failures"] == []
    edges = np.asarray(record["bin_edges"])
    d_omega = edges[1] - edges[0]
    for k, net in enumerate(packs):
        cut = floor_cut(net)
        n_boundary = len(cut.info["boundary_beads"])
        # Floor only: 2N rows and the floppy modes of the floor cut as zero modes.
        assert var["floor"]["n_modes"][k] == 2 * net.n_beads
        assert var["floor"]["zero_modes"][k] == floppy_mode_count(cut, method="dense") > 0
        # The ceiling removes the boundary rows, and with them every zero mode.
        assert var["ceiling"]["n_modes"][k] == 2 * (net.n_beads - n_boundary)
        assert var["ceiling"]["zero_modes"][k] == 0
        assert var["hyperstatic_ceiling"]["zero_modes"][k] == 0
        assert var["hyperstatic_ceiling"]["coordination"][k] > 5.0
    for v in ("floor", "ceiling", "hyperstatic_ceiling"):
        density = np.asarray(var[v]["density"])
        # Common bins on [0, max omega]: every mode is counted, D integrates to 1.
        assert density.sum() * d_omega == pytest.approx(1.0, rel=1e-12)
    # The zero modes sit in the first bin: it is higher before the ceiling by at least the
    # zero-mode share (the ceiling can also shift other low modes).
    zeros = np.asarray(var["floor"]["zero_modes"]) / np.asarray(var["floor"]["n_modes"])
    zero_share = float(np.mean(zeros / d_omega))
    assert var["floor"]["first_bin_density"] >= zero_share
    assert var["floor"]["first_bin_density"] > var["ceiling"]["first_bin_density"]
