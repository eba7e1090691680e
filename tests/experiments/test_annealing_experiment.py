"""Annealed-floor study (issue 6): consistent, reproducible records on tiny jammed packs, in memory
(isostatic.experiments.annealing; the job's I/O is tests/workflow/test_annealing_study.py)."""

import json
import math

import numpy as np
import pytest

from isostatic.experiments.annealing import annealing_study, isostatic_packs_by_size, start_heights
from isostatic.floors.paths import canonical_path, floor_from_path, floor_key
from isostatic.mechanics.rank import rank_analysis
from isostatic.packs.jammed import jammed

HEIGHTS = (0.0, 0.25, 0.5, 0.75)


@pytest.fixture(scope="module")
def packs():
    out = {64: [], 96: []}
    for n in out:
        for s in range(2):
            net = jammed(n, 1.4, seed=100 + 10 * n + s)
            assert net.info["status"] == "isostatic"
            out[n].append(net)
    return out


@pytest.fixture(scope="module")
def study(packs):
    return annealing_study(packs, seed=7, steps=60, heights=HEIGHTS, n_reference=2)


def test_records_are_consistent(study, packs):
    assert len(study.runs) == sum(len(v) for v in packs.values()) * len(HEIGHTS)
    for run in study.runs:
        assert run.failure == ""
        net = packs[run.n_beads][run.pack]
        assert math.isclose(run.height, run.height_fraction * net.box[1])
        assert run.energies.shape == (run.steps + 1,)
        assert run.energies[0] == run.start_energy
        assert run.best_energy == run.energies.min() >= 0
        assert (run.n_zero_floors > 0) == (run.best_energy == 0)
        assert 0.0 <= run.acceptance_rate <= 1.0
        assert run.n_reduced + run.n_full >= 1
    for n in study.sizes:
        frac, count = study.zero_fraction(n)
        assert count == len(packs[n]) * len(HEIGHTS)
        assert 0.0 <= frac <= 1.0
        zero = sum(r.n_zero_floors > 0 for r in study.runs if r.n_beads == n)
        assert frac == zero / count


def test_chosen_floors_have_zero_null_space_by_dense_svd(study, packs):
    packs_with_zero = {(r.n_beads, r.pack) for r in study.runs if r.n_zero_floors > 0}
    assert packs_with_zero, "no zero-null-space floor at all: the test needs one"
    assert {(c.n_beads, c.pack) for c in study.choices} == packs_with_zero
    for choice in study.choices:
        assert choice.failure == ""
        net = packs[choice.n_beads][choice.pack]
        floor = floor_from_path(net, choice.path)
        dense = rank_analysis(floor, method="dense")
        assert dense.null_space_dimension == 0 == choice.verified_null_dimension
        assert len(choice.eigenvalues) == study.reference_eigenvalues[choice.n_beads].shape[1]
        assert all(e > 0 for e in choice.eigenvalues)
        ref = np.exp(np.log(study.reference_eigenvalues[choice.n_beads]).mean(axis=0))
        dist = np.sqrt(np.mean(np.log(np.array(choice.eigenvalues) / ref) ** 2))
        assert math.isclose(dist, choice.distance, rel_tol=1e-9)
        assert 1 <= choice.n_candidates


def test_reproducible_and_json(study, packs):
    # runs are seeded per (N, pack, height): re-running one size reproduces its records exactly
    lines = []
    again = annealing_study({64: packs[64]}, seed=7, steps=60, heights=HEIGHTS, n_reference=2,
                            progress=lines.append)  # fmt: skip
    # One progress line per pack, numbered, with its runs.
    assert len(lines) == len(packs[64])
    assert lines[0].startswith(f"N = 64: pack 1 of {len(packs[64])} annealed (")

    def strip(d):
        d = dict(d)
        d.pop("seconds")
        d.pop("cpu_seconds")
        return d

    full = study.to_dict()
    part = again.to_dict()
    assert [strip(r) for r in part["runs"]] == [
        strip(r) for r in full["runs"] if r["n_beads"] == 64
    ]
    assert part["choices"] == [c for c in full["choices"] if c["n_beads"] == 64]
    assert part["reference_eigenvalues"]["64"] == full["reference_eigenvalues"]["64"]
    json.loads(json.dumps(full))
    other = annealing_study({64: packs[64]}, seed=8, steps=60, heights=HEIGHTS, n_reference=2)
    assert [r.energies.tolist() for r in other.runs] != [
        r.energies.tolist() for r in study.runs if r.n_beads == 64
    ]


def test_distinct_zero_floors_counted_once(packs):
    from isostatic.floors.annealing import anneal_floor
    from isostatic.seeding import derive_rng

    net = packs[64][0]
    res = anneal_floor(
        net, steps=60, seed=derive_rng(7, "annealing", 64, 0, 2), height=0.5 * net.box[1]
    )
    keys = [canonical_path(list(p)) for p in res.zero_null_floors]
    assert len(keys) == len(set(keys))
    # Distinct floors are distinct networks: their cut ends differ.
    cuts = [floor_key(net, p) for p in res.zero_null_floors]
    assert len(cuts) == len(set(cuts))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"steps": 0}, "steps"),
        ({"heights": (1.0,)}, "heights"),
        ({"heights": ()}, "heights"),
        ({"n_reference": 0}, "n_reference"),
        ({"max_packs": 0}, "max_packs"),
    ],
)
def test_bad_parameters(packs, kwargs, name):
    args = {"seed": 1, "steps": 5, "heights": (0.0,), "n_reference": 1, **kwargs}
    with pytest.raises(ValueError, match=name):
        annealing_study({64: packs[64][:1]}, **args)


def test_appendix_b_statistics_from_straight_floors(study, packs):
    from isostatic.floors.cuts import floor_cut

    for n in study.sizes:
        runs = [r for r in study.runs if r.n_beads == n]
        for r in runs[:3]:  # independent count: dense SVD of the straight floor
            net = packs[n][r.pack]
            assert (
                r.straight_null
                == rank_analysis(floor_cut(net, r.height), method="dense").null_space_dimension
            )
        b = study.appendix_b(n)
        dims = np.array([r.straight_null for r in runs], dtype=float)
        length = np.mean([packs[n][r.pack].box[0] for r in runs])
        alpha = dims.mean() / length
        assert math.isclose(b["alpha_per_diameter"], alpha, rel_tol=1e-12)
        assert math.isclose(b["p_no_null_measured"], np.mean(dims == 0), rel_tol=1e-12)
        assert math.isclose(b["p_no_null_binomial"], (1 - alpha) ** length, rel_tol=1e-12)
        e0 = 3 * math.sqrt(2 / (math.pi * length)) * 2**length * (1 - alpha) ** length
        assert math.isclose(b["E0_estimate"], e0, rel_tol=1e-9)
        crit = study.eigenvalue_criterion(n)
        chosen = [c.distance for c in study.choices if c.n_beads == n]
        assert crit["chosen_distances"] == chosen
        assert all(min(c.candidate_distances) == c.distance
                   for c in study.choices if c.n_beads == n)  # fmt: skip


def test_start_heights():
    assert start_heights(10.0, fractions=(0.0, 0.5)) == [0.0, 5.0]
    assert start_heights(10.0, spacing=2.0) == [0.0, 2.0, 4.0, 6.0, 8.0]
    assert start_heights(10.0, spacing=2.0, max_starts=2) == [0.0, 4.0]
    with pytest.raises(ValueError, match="start_spacing"):
        start_heights(10.0, spacing=0.0)


def test_responses_on_annealed_and_straight_floors(packs):
    from isostatic.forcing import ResponseSettings

    settings = ResponseSettings(depth=2.0, forcings=4, rule="interior", floor_margin=0.5,
                                cluster=True)  # fmt: skip
    st = annealing_study({64: packs[64]}, seed=7, steps=60, heights=HEIGHTS, n_reference=2,
                         responses=settings, response_splits=5)  # fmt: skip
    assert st.choices, "the test needs a chosen floor"
    entry = st.responses["64"]
    for kind in ("annealed", "straight"):
        e = entry[kind]
        assert e["packs"] == len([c for c in st.choices if not c.failure])
        assert e["realisations"] + e["failed"] >= 1
        if e["realisations"]:
            prof = np.array(e["profiles_Gy"])
            assert prof.shape == (e["realisations"], len(e["bin_centres"]))
            np.testing.assert_allclose(prof.mean(axis=0), e["mean_Gy"], rtol=1e-12)
    json.loads(json.dumps(st.to_dict()))


def test_repeats_run_every_height_again_with_their_own_seeds(packs):
    nets = {64: packs[64][:1]}
    options = {"energy": "structural", "band_half_width": 2.0}
    one = annealing_study(nets, seed=7, steps=30, heights=(0.0, 0.5), n_reference=1,
                          anneal_options=options)  # fmt: skip
    two = annealing_study(nets, seed=7, steps=30, heights=(0.0, 0.5), n_reference=1,
                          anneal_options=options, repeats=2)  # fmt: skip
    assert len(two.runs) == 2 * len(one.runs) == 4
    assert [r.repeat for r in two.runs] == [0, 1, 0, 1]
    # repeat 0 is the single run (same seed identity); repeat 1 is another draw
    first = [r for r in two.runs if r.repeat == 0]
    assert [list(r.energies) for r in first] == [list(r.energies) for r in one.runs]
    # the straight floor of a height is counted once (Appendix B statistics)
    assert [r.straight_null >= 0 for r in two.runs] == [True, False, True, False]
    assert two.appendix_b(64)["straight_floors"] == 2
    # the straight floors were counted structurally (energy "structural"): same as dense SVD
    from isostatic.floors.cuts import floor_cut

    for r in two.runs:
        if r.straight_null >= 0:
            cut = floor_cut(nets[64][0], r.height)
            assert r.straight_null == rank_analysis(cut, method="dense").null_space_dimension
    assert two.parameters["repeats"] == 2
    with pytest.raises(ValueError, match="repeats"):
        annealing_study(nets, seed=7, steps=3, heights=(0.0,), repeats=0)


def test_packs_grouped_by_nominal_size_and_non_isostatic_skipped(packs):
    import dataclasses

    net = packs[64][0]
    broken = dataclasses.replace(net, info={**net.info, "status": "hyperstatic"})
    grouped, skipped = isostatic_packs_by_size([packs[96][0], broken, net, packs[64][1]])
    assert sorted(grouped) == [64, 96]
    assert [id(n) for n in grouped[64]] == [id(net), id(packs[64][1])]
    assert [id(n) for n in grouped[96]] == [id(packs[96][0])]
    assert skipped == {"64": 1}
