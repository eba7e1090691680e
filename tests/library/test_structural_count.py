"""The structural (matching) count of floor null spaces and the annealing that uses it."""

from __future__ import annotations

import numpy as np
import pytest

from isostatic.floors.annealing import anneal_floor
from isostatic.floors.cuts import floor_cut
from isostatic.floors.paths import floor_from_path
from isostatic.floors.structural_count import StructuralFloorCounter, verify_zero_floor
from isostatic.mechanics.matrices import contact_matrix
from isostatic.mechanics.rank import rank_analysis
from isostatic.mechanics.solvers import structural_rank
from isostatic.packs.jammed import jammed


@pytest.fixture(scope="module")
def packs():
    out = [jammed(n, 1.4, seed) for n, seed in ((64, 11), (128, 3), (128, 4))]
    assert all(net.info["status"] == "isostatic" for net in out)
    return out


def _dense(network):
    ra = rank_analysis(network, method="dense")
    assert not ra.ambiguous  # small packs: a clear gap, so the dense count is the reference
    return ra.null_space_dimension


def test_structural_deficiency_equals_the_dense_null_dimension_on_floors(packs):
    """The claim the structural energy rests on: on floors of isotropic packs (straight cuts and
    floors visited by annealing) dim null M by dense SVD = n - structural rank of M."""
    compared = 0
    for net in packs:
        counter = StructuralFloorCounter(net)
        run = anneal_floor(net, steps=40, seed=1, band_half_width=2.0, record_paths=True)
        for path in (*run.visited[::4], run.best_path):
            assert counter.count(path) == _dense(floor_from_path(net, path))
            compared += 1
        for height in np.linspace(0.0, net.box[1], 4, endpoint=False):
            cut = floor_cut(net, float(height))
            m = rank_analysis(cut, method="dense")
            matrix = contact_matrix(cut)
            assert m.null_space_dimension == matrix.shape[1] - structural_rank(matrix)
            compared += 1
    assert compared >= 40


def test_structural_count_does_not_depend_on_the_permutation(packs):
    net = packs[1]
    path = anneal_floor(net, steps=5, seed=2, band_half_width=2.0).final_path
    counts = {StructuralFloorCounter(net, seed=s).count(path) for s in range(5)}
    assert len(counts) == 1


def test_structural_annealing_finds_verified_zero_floors(packs):
    net = packs[2]
    run = anneal_floor(
        net, steps=300, seed=3, band_half_width=2.0, energy="structural", stop_after_zero=5
    )
    assert run.energy == "structural"
    assert run.first_zero_step >= 0 and run.zero_null_floors
    assert run.n_reduced == run.counters_built == 0
    assert run.n_full >= len(run.zero_null_floors)  # every zero verified by the rank rule
    # energies are non-negative integers ending no higher than they started
    assert run.energies.min() >= 0 and run.best_energy <= run.energies[0]
    for path in run.zero_null_floors[:3]:
        check = verify_zero_floor(net, path)
        assert check.null_space_dimension == 0 and check.verdict == "zero"
        assert _dense(floor_from_path(net, path)) == 0
    # the same seed gives the same run
    again = anneal_floor(
        net, steps=300, seed=3, band_half_width=2.0, energy="structural", stop_after_zero=5
    )
    assert np.array_equal(again.energies, run.energies)


def test_verify_zero_floor_reports_null_vectors_of_a_floor_that_has_them(packs):
    net = packs[1]
    counter = StructuralFloorCounter(net)
    run = anneal_floor(net, steps=1, seed=0, band_half_width=2.0)
    path = run.final_path
    k = counter.count(path)
    check = verify_zero_floor(net, path)
    assert check.null_space_dimension == k
    assert check.verdict == ("null" if k else "zero")


@pytest.mark.parametrize(
    "kwargs",
    [
        {"energy": "svd"},
        {"energy": "structural", "aim": 0.5},
        {"energy": "structural", "local_detours": True},
        {"energy": "structural", "confine": True},
        {"energy": "structural", "detour_half_width": 1.0},
    ],
)
def test_structural_energy_refuses_options_that_need_bands(packs, kwargs):
    with pytest.raises(ValueError, match="energy"):
        anneal_floor(packs[0], steps=2, seed=0, band_half_width=2.0, **kwargs)


def test_choose_floor_passes_over_singular_candidates(packs, monkeypatch):
    """A candidate whose lowest eigenvalue of D comes out <= 0 (singular to working precision,
    as eigsh returns for some structurally zero floors at N >= 512) is passed over, not fatal."""
    import isostatic.floors.annealing as annealing

    net = packs[0]
    a = floor_from_path(net, anneal_floor(net, steps=0, seed=0, band_half_width=2.0).final_path)
    b, c = a.replace(info={**a.info, "tag": "b"}), a.replace(info={**a.info, "tag": "c"})
    spectra = {"a": [-1e-21, 1e-3], "b": [2e-3, 4e-3], "c": [1e-4, 1e-3]}

    def fake(network, k):
        return np.array(spectra[network.info.get("tag", "a")][:k])

    monkeypatch.setattr(annealing, "lowest_eigenvalues", fake)
    ref = np.array([1e-3, 2e-3])
    choice = annealing.choose_floor([a, b, c], ref)
    assert np.isinf(choice.distances[0])
    expected = [np.sqrt(np.mean(np.log(np.array(spectra[t]) / ref) ** 2)) for t in "bc"]
    assert np.allclose(choice.distances[1:], expected)
    assert choice.index == 1 + int(np.argmin(expected))
    with pytest.raises(ValueError, match="every candidate"):
        annealing.choose_floor([a], ref)


def test_a_structural_zero_is_verified_and_a_missed_null_vector_counts(packs, monkeypatch):
    """The matching cannot see a Laman self-stress (b beads clear of the floor with more than
    2b - 3 contacts): a structural zero is re-counted by the rank rule, once per floor."""
    import isostatic.floors.structural_count as sc

    net = packs[2]
    run = anneal_floor(
        net, steps=300, seed=3, band_half_width=2.0, energy="structural", stop_after_zero=0
    )
    path = run.zero_null_floors[0]
    calls = []

    def fake(network, p):
        calls.append(1)
        return sc.ZeroFloorCheck(1, 1e-3, "null", "dense")

    monkeypatch.setattr(sc, "verify_zero_floor", fake)
    counter = StructuralFloorCounter(net)
    assert counter.structural_deficiency(path) == 0
    assert counter.count(path) == 1 and counter.count(path) == 1
    assert len(calls) == 1  # cached per floor
    assert counter.n_full == 1 and counter.n_nongeneric == 1
    assert StructuralFloorCounter(net, verify_zeros=False).count(path) == 0
