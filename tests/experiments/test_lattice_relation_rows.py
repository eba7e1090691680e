"""The lattice sweep points as rows of the relation study (relation_study.sweep_point_row):
phi is the angle table's, eta comes from the same realisations solved again, and the exact
lattices have closed forms for eta that the rows must reproduce.

Closed forms (beta = 0, forces along the straight lines of bonds):

* diagonal: every bond makes 45 degrees with the vertical, so any bond stress has
  sigma_xx = sigma_yy: eta = 1 under any load, and the cones run along the bonds, tan(phi) = 1;
* vertical-strut kagome: a vertical load on a strut bead goes down its strut (sigma_xx = 0);
  on a bead between struts it splits onto the two lines at 60 degrees (sigma_xx / sigma_yy =
  tan^2 60 = 3). Under the uniform top load eta = 3 q, q the share of the load on the beads
  between struts, although the cones sit at 60 degrees: the law sqrt(eta) = tan(phi) fails;
* open-line horizontal kagome: the cones run along the lines at 30 degrees and the horizontal
  lines carry tension of zero mean across the width (min-norm forces): eta = tan^2 30 = 1/3.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from isostatic.errors import InvalidArgumentError
from isostatic.experiments.angle_table import angle_table_row, usable_rows
from isostatic.experiments.eta_relation import EtaSettings, eta_study, stored_eta, uniform_load
from isostatic.experiments.relation_study import (
    LATTICE_THETA_READING,
    RelationSettings,
    relation_rows,
    relation_study,
    sweep_point_row,
)
from isostatic.experiments.responses import ensemble_responses, response_arrays
from isostatic.forcing import ResponseSettings
from isostatic.observables.angles import contact_angles
from isostatic.packs.lattices import lattice
from isostatic.seeding import derive_rng

RESPONSE = ResponseSettings(forcings=6, depths=(3, 4, 5, 6, 7))
SEED = 5


def store(kind: str, beta: float, packs: int = 3, n_beads: int = 600, *, anywhere=False):
    """A lattice sweep point as the workflow has it: packs (builder indices 0..P-1), the
    response store's arrays and attributes (made as the response job makes them; with
    ``anywhere``, forced outside the open-line lattice's forcing window too, as an older store
    could be)."""
    nets = [lattice(kind, n_beads, beta, derive_rng(1, kind, p)) for p in range(packs)]
    pid = f"lattice/{kind}_beta{beta:g}_N{nets[0].n_beads - int(nets[0].fixed.sum())}"
    forced = nets
    if anywhere:
        forced = [dataclasses.replace(n, info={**n.info, "forcing_x_range": None}) for n in nets]
    got = ensemble_responses(forced, RESPONSE, SEED, [((pid,), None)])[0]
    arrays = response_arrays(got.results)
    attrs = {"depth": RESPONSE.depth, "bin_width": float(got.results[0].bin_width),
             "config_seed": SEED, "point_id": pid}  # fmt: skip
    params = {"kind": kind, "beta": beta, "n_beads": n_beads}
    point = SimpleNamespace(id=pid, family="lattice", parameters=params)
    return point, nets, arrays, attrs


def row_of(point, nets, arrays, attrs, n_resamples=40):
    return sweep_point_row(
        point.id, "lattice", point.parameters["kind"], nets, arrays, attrs, RESPONSE, seed=SEED,
        n_resamples=n_resamples, eta=EtaSettings(),
    )  # fmt: skip


def test_a_perfect_diagonal_lattice_has_eta_one_and_tan_phi_one():
    row = row_of(*store("diagonal", 0.0))
    for method in ("point", "uniform"):
        assert row.eta.eta[method].estimate == pytest.approx(1.0, rel=1e-9)
        assert row.eta.eta[method].unit == "packs"
    assert row.in_theta_fit and row.theta.estimate == pytest.approx(45.0, abs=1e-9)
    rec = eta_study([(row.label, row.family, row.phi, row.eta)]).records[0]
    assert rec["resolved"] and rec["phi_estimator"] == "depth_fit"
    # The depth fit of the cone finds the bond angle within its error and the bin resolution.
    assert rec["tan_phi"] == pytest.approx(1.0, abs=2 * rec["tan_phi_error"] + 0.01)
    assert rec["sqrt_eta_point"] == pytest.approx(1.0, rel=1e-9)
    assert abs(rec["z_point"]) < 2 and abs(rec["z_uniform"]) < 2


def test_the_vertical_strut_kagome_lattice_breaks_the_law_by_its_closed_form():
    point, nets, arrays, attrs = store("kagome_vertical", 0.0)
    row = row_of(point, nets, arrays, attrs)
    # q: share of the uniform load on the beads without a vertical bond, pack by pack (equal
    # for the perfect lattice).
    shares = []
    for net in nets:
        load = uniform_load(net)[0, :, 1]
        strut = np.zeros(net.n_beads, dtype=bool)
        strut[net.contacts[np.degrees(contact_angles(net)) < 1.0].ravel()] = True
        shares.append(load[~strut].sum() / load.sum())
    assert np.ptp(shares) < 1e-12 and 0.0 < shares[0] < 1.0
    assert row.eta.eta["uniform"].estimate == pytest.approx(3.0 * shares[0], rel=1e-9)
    rec = eta_study([(row.label, row.family, row.phi, row.eta)]).records[0]
    assert rec["phi_deg"] == pytest.approx(60.0, abs=1.5)  # the cones do sit at 60 degrees
    assert rec["sqrt_eta_uniform"] < rec["tan_phi"] - 0.3 and not rec["holds_uniform"]
    # <theta> is the table's window (the 60-degree bonds), kept out of the phi-vs-<theta> fit.
    assert row.theta_reading == LATTICE_THETA_READING and not row.in_theta_fit
    assert row.theta.estimate == pytest.approx(60.0, abs=1e-9) and "window" in row.theta_note


def test_the_open_line_kagome_lattice_has_eta_a_third():
    row = row_of(*store("kagome_horizontal_open", 0.0))
    for method in ("point", "uniform"):
        assert row.eta.eta[method].estimate == pytest.approx(1.0 / 3.0, rel=1e-9)
    assert row.phi.estimates[row.headline].estimate == pytest.approx(30.0, abs=1.5)


@pytest.mark.parametrize("kind", ["kagome_vertical", "kagome_horizontal_open", "diagonal"])
def test_phi_and_theta_are_the_angle_tables_and_eta_uses_its_realisations(kind):
    point, nets, arrays, attrs = store(kind, 0.2, anywhere=True)
    row = row_of(point, nets, arrays, attrs)
    table = angle_table_row(point, nets, arrays, attrs, seed=SEED)
    name, err = row.headline, math.hypot(row.phi.estimates[row.headline].error,
                                         row.phi.resolution[row.headline])  # fmt: skip
    assert name == table["phi_headline_estimator"]
    assert row.phi.estimates[name].estimate == table["phi_headline_deg"]
    assert err == table["phi_headline_err_deg"] and row.resolved == table["phi_headline_resolved"]
    if not row.in_theta_fit:
        assert row.theta.estimate == pytest.approx(table["theta_mean_deg"], rel=1e-12)
    # The open-line lattice analyses the forcings inside its window only: so does eta.
    used = int(usable_rows(arrays, nets).sum())
    assert row.phi.n_realisations == used == row.eta.n_realisations == table["realisations"]
    if kind == "kagome_horizontal_open":
        assert used < arrays["profiles"].shape[0]


def test_eta_refuses_a_store_made_with_other_settings():
    _, nets, arrays, _ = store("diagonal", 0.2, packs=2)
    other = ResponseSettings(forcings=6, depths=(3, 4, 5, 6, 7), strip_height=2.0)
    rows = np.ones(arrays["profiles"].shape[0], dtype=bool)
    with pytest.raises(InvalidArgumentError, match="differ from the response store"):
        stored_eta(nets, arrays, rows, other, EtaSettings(), seed=1, identity=("t",),
                   n_resamples=10)  # fmt: skip
    row, responses = stored_eta(nets, arrays, rows, RESPONSE, EtaSettings(), seed=1,
                                identity=("t",), n_resamples=10)  # fmt: skip
    assert row.n_realisations == rows.sum() and all(r.extra_forces is not None for r in responses)


def test_lattice_points_join_the_study_and_only_the_diagonal_one_the_theta_fit():
    # Weak disorder: near the closed forms, with errors (the perfect lattices have none, and a
    # row without an error cannot weigh in a fit).
    settings = RelationSettings(
        bond_angles=(30.0, 40.0, 55.0), lattice_beta=0.05, lattice_n_beads=500, lattice_packs=3,
        swap_targets=(), swap_base="seq", swap_packs=2, swap_neighbours=2.0,
        theta_reading="large_downward", n_resamples=40,
    )  # fmt: skip
    lattices = {}
    for kind in ("diagonal", "kagome_vertical"):
        point, nets, arrays, attrs = store(kind, 0.05)
        lattices[point.id] = {"kind": kind, "networks": nets, "pack_ids": [0, 1, 2],
                              "arrays": arrays, "attrs": attrs, "response": RESPONSE}  # fmt: skip
    rows = relation_rows({}, settings, RESPONSE, seed=SEED, eta=EtaSettings(), lattices=lattices)
    assert [r.family for r in rows] == ["rhombic"] * 3 + ["lattice"] * 2
    study = relation_study(rows)
    fit = study.fits["depth_fit"]
    assert "lattice/kagome_vertical_beta0.05_N624" not in fit.labels
    assert any(label.startswith("lattice/diagonal") for label in fit.labels)
    # The lattices lie on phi = <theta> (rhombic 30, 40, 55 and the diagonal lattice).
    assert fit.b == pytest.approx(1.0, abs=0.05) and fit.a == pytest.approx(0.0, abs=2.0)
    # Every row enters the null-stress fit; without the strut kagome lattice (its law broken:
    # eta is near 3 q, not tan^2 60) the rows obey sqrt(eta) = tan(phi) both ways.
    eta = eta_study([(r.label, r.family, r.phi, r.eta) for r in rows])
    assert [r["family"] for r in eta.records].count("lattice") == 2
    obeying = eta_study([(r.label, r.family, r.phi, r.eta) for r in rows
                         if "kagome" not in r.label])  # fmt: skip
    for method in ("point", "uniform"):
        line = obeying.fits[method]
        assert line.error_unit == "packs" and line.x.size == 4
        assert abs(line.b - 1.0) < 3 * line.b_error + 0.02
        assert abs(line.a) < 3 * line.a_error + 0.02
    # With the strut lattice the rows scatter beyond their errors: it is the worst row, the
    # errors are scaled, and its own z says the law fails there.
    full = eta.fits["uniform"]
    kagome = full.labels.index(next(k for k in full.labels if "kagome" in k))
    assert int(np.argmax(np.abs(full.residual_sigma))) == kagome
    assert full.chi2_dof > 4 and full.error_scale == pytest.approx(math.sqrt(full.chi2_dof))
    assert eta.records[-1]["z_uniform"] < -2 and not eta.records[-1]["holds_uniform"]
