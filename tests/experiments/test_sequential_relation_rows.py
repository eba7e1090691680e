"""The sequential sweep points as rows of the relation study (relation_study.sweep_point_row):
their phi is the angle table's (one phi per sweep point in both tables), eta and the readings of
<theta> come from the same realisations solved again, and relation_rows uses the stores when
given them."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from isostatic.experiments.angle_table import angle_table_row, usable_rows
from isostatic.experiments.eta_relation import EtaSettings
from isostatic.experiments.relation_study import (
    RelationSettings,
    relation_rows,
    sweep_point_row,
)
from isostatic.experiments.responses import ensemble_responses, response_arrays
from isostatic.forcing import ResponseSettings
from isostatic.packs.sequential import sequential

RESPONSE = ResponseSettings(forcings=6, depths=(3, 4, 5, 6, 7))
SEED = 5


def store(packs: int = 3):
    """A sequential sweep point as the workflow has it: packs, the response store's arrays and
    attributes (made as the response job makes them)."""
    nets = [sequential(n_beads=120, width=9.0, alpha=1.4, dispersity="bidisperse", seed=s)
            for s in range(packs)]  # fmt: skip
    pid = "sequential/bidisperse_alpha1.4_N120"
    got = ensemble_responses(nets, RESPONSE, SEED, [((pid,), None)])[0]
    arrays = response_arrays(got.results)
    attrs = {"depth": RESPONSE.depth, "bin_width": float(got.results[0].bin_width),
             "config_seed": SEED, "point_id": pid}  # fmt: skip
    params = {"dispersity": "bidisperse", "alpha": 1.4, "n_beads": 120}
    return SimpleNamespace(id=pid, family="sequential", parameters=params), nets, arrays, attrs


def test_a_sequential_rows_phi_is_the_angle_tables_and_eta_its_realisations():
    point, nets, arrays, attrs = store()
    row = sweep_point_row(point.id, "sequential", "bidisperse", nets, arrays, attrs, RESPONSE,
                          seed=SEED, n_resamples=40, eta=EtaSettings())  # fmt: skip
    table = angle_table_row(point, nets, arrays, attrs, seed=SEED)
    name = row.headline
    err = math.hypot(row.phi.estimates[name].error, row.phi.resolution[name])
    assert row.family == "sequential" and row.in_theta_fit
    assert name == table["phi_headline_estimator"]
    assert row.phi.estimates[name].estimate == table["phi_headline_deg"]
    assert err == table["phi_headline_err_deg"] and row.resolved == table["phi_headline_resolved"]
    used = int(usable_rows(arrays, nets).sum())
    assert row.phi.n_realisations == used == row.eta.n_realisations == table["realisations"]
    # The readings come from the same solves: a reading per pack of every realisation's forces.
    assert row.readings is not None
    assert np.isfinite(row.eta.eta["point"].estimate) or row.eta.notes


def test_relation_rows_take_a_sequential_points_phi_from_its_store_when_given():
    point, nets, arrays, attrs = store()
    settings = RelationSettings(
        bond_angles=(), lattice_beta=0.05, lattice_n_beads=500, lattice_packs=3,
        swap_targets=(), swap_base=point.id, swap_packs=2, swap_neighbours=2.0,
        theta_reading="large_downward", n_resamples=40,
    )  # fmt: skip
    spec = {"kind": "bidisperse", "networks": nets, "pack_ids": [0, 1, 2], "arrays": arrays,
            "attrs": attrs, "response": RESPONSE}  # fmt: skip
    stored = relation_rows({point.id: nets}, settings, RESPONSE, seed=SEED,
                           stored={point.id: spec})[0]  # fmt: skip
    solved = relation_rows({point.id: nets}, settings, RESPONSE, seed=SEED)[0]
    table = angle_table_row(point, nets, arrays, attrs, seed=SEED)
    assert stored.phi.estimates[stored.headline].estimate == table["phi_headline_deg"]
    # Without the store the row draws and solves its own forcings: another set of realisations.
    assert solved.phi.estimates[solved.headline].estimate != pytest.approx(
        table["phi_headline_deg"], abs=1e-12)
    assert stored.theta.estimate == pytest.approx(solved.theta.estimate, abs=1e-12)
