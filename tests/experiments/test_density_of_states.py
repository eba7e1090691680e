"""Density of states before and after the hard ceiling, and of the hyperstatic packs
(isostatic.experiments.density_of_states), in memory on two small jammed packs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from isostatic.errors import IsostaticError
from isostatic.experiments.density_of_states import (
    DOS_VARIANTS,
    density_of_states_study,
    pack_spectra,
    spectra_summary,
)
from isostatic.floors.cuts import floor_cut
from isostatic.mechanics.rank import floppy_mode_count
from isostatic.packs.jammed import jammed


@pytest.fixture(scope="module")
def packs():
    nets = [jammed(64, 1.4, seed=s) for s in (1, 2)]
    assert all(n.info["status"] == "isostatic" for n in nets)
    return nets


def test_the_ceiling_removes_the_floor_zero_modes_and_densities_integrate_to_one(packs):
    study = density_of_states_study(packs, [7, 9], n_packs=5, bins=10, log_bins=6)
    assert study.n_packs == 2  # fewer packs than asked for: all of them
    assert [(s.pack_index, s.variant) for s in study.spectra] == [
        (p, v) for p in (7, 9) for v in DOS_VARIANTS
    ]
    var = study.summary["variants"]
    assert study.summary["failures"] == []
    assert study.summary["error_unit"] == "packs"
    edges = np.asarray(study.summary["bin_edges"])
    d_omega = study.summary["d_omega"]
    assert d_omega == pytest.approx(edges[1] - edges[0], rel=1e-12)
    for k, net in enumerate(packs):
        cut = floor_cut(net)
        n_boundary = len(cut.info["boundary_beads"])
        assert var["floor"]["pack_index"][k] == (7, 9)[k]
        # Floor only: 2N rows and the floppy modes of the floor cut as zero modes.
        assert var["floor"]["n_modes"][k] == 2 * net.n_beads
        assert var["floor"]["zero_modes"][k] == floppy_mode_count(cut, method="dense") > 0
        # The ceiling removes the boundary rows, and with them every zero mode.
        assert var["ceiling"]["n_modes"][k] == 2 * (net.n_beads - n_boundary)
        assert var["ceiling"]["zero_modes"][k] == 0
        assert var["hyperstatic_ceiling"]["zero_modes"][k] == 0
        assert var["hyperstatic_ceiling"]["coordination"][k] > 5.0
    for v in DOS_VARIANTS:
        density = np.asarray(var[v]["density"])
        # Common bins on [0, max omega]: every mode is counted, D integrates to 1.
        assert density.sum() * d_omega == pytest.approx(1.0, rel=1e-12)
        assert len(var[v]["log_density"]) == 6
    zeros = np.asarray(var["floor"]["zero_modes"]) / np.asarray(var["floor"]["n_modes"])
    assert var["floor"]["first_bin_density"] >= float(np.mean(zeros / d_omega))
    assert var["floor"]["first_bin_density"] > var["ceiling"]["first_bin_density"]
    # The study is its two steps on the first n_packs packs.
    lines = []
    one = density_of_states_study(packs, n_packs=1, bins=10, log_bins=6, progress=lines.append)
    assert lines == ["pack 1 of 1: spectra of 3 boundaries"]
    direct = spectra_summary(pack_spectra(packs[0], 0), bins=10, log_bins=6)
    # (compared as JSON text: one pack has NaN standard errors, and NaN != NaN)
    assert one.n_packs == 1 and json.dumps(one.summary) == json.dumps(direct)


def test_study_refuses_bad_requests(packs):
    with pytest.raises(ValueError, match="n_packs"):
        density_of_states_study(packs, n_packs=0)
    with pytest.raises(IsostaticError, match="no pack"):
        density_of_states_study([], n_packs=1)
    with pytest.raises(ValueError, match="bins"):
        density_of_states_study(packs, n_packs=1, bins=3)


def test_pack_spectra_records_failures_and_summary_refuses_an_empty_variant(packs):
    cut = floor_cut(packs[0])  # already has a boundary: floor_cut refuses it
    spectra = pack_spectra(cut, 3, variants=("floor",))
    assert spectra[0].status == "boundary_failed" and "floor_cut" in spectra[0].reason
    assert spectra[0].n_zero_modes == -1
    with pytest.raises(Exception, match="no pack gave a density of states"):
        spectra_summary(spectra)
    with pytest.raises(ValueError, match="variant"):
        pack_spectra(packs[0], variants=("nope",))
