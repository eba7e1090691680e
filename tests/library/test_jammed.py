"""Tests of the O'Hern jammed-pack builder (paper Sec. IV.A).

Every physical check is recomputed here in plain numpy (all pairs, minimum image), independently
of the numba kernels that built the pack.
"""

from __future__ import annotations

import dataclasses
import importlib
import itertools
import math

import numpy as np
import pytest
from scipy import stats

from isostatic.errors import ConvergenceError
from isostatic.network import ContactNetwork
from isostatic.packs import _fire
from isostatic.packs.jammed import isostatic_target, jammed, remove_rattlers

jammed_module = importlib.import_module("isostatic.packs.jammed")

FAST_CASES = [(64, 0), (64, 1), (64, 2), (128, 0), (128, 1)]


@pytest.fixture(scope="module")
def packs() -> dict[tuple[int, int], ContactNetwork]:
    return {(n, s): jammed(n, 1.4, s) for n, s in FAST_CASES}


def all_pairs(net: ContactNetwork) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All pairs i < j: indices (m, 2), minimum-image vectors (m, 2), overlaps 1 - r / R_ij."""
    i, j = np.triu_indices(net.n_beads, k=1)
    d = net.positions[j] - net.positions[i]
    box = np.asarray(net.box)
    d -= box * np.round(d / box)
    r = np.hypot(d[:, 0], d[:, 1])
    overlap = 1.0 - r / (net.radii[i] + net.radii[j])
    return np.stack([i, j], axis=1), d, overlap


def net_forces(net: ContactNetwork) -> np.ndarray:
    """Net harmonic force on each bead from the network's contacts (eps per diameter)."""
    c = net.contacts
    d = net.contact_vectors()
    r = np.hypot(d[:, 0], d[:, 1])
    rij = net.radii[c[:, 0]] + net.radii[c[:, 1]]
    f = 2.0 * (1.0 - r / rij) / rij  # repulsive magnitude
    fvec = (f / r)[:, None] * d  # force on bead j, minus the force on bead i
    total = np.zeros_like(net.positions)
    np.add.at(total, c[:, 1], fvec)
    np.add.at(total, c[:, 0], -fvec)
    return total


@pytest.mark.parametrize("case", FAST_CASES)
def test_isostatic_and_force_balanced(packs, case):
    net = packs[case]
    info = net.info
    assert info["status"] == "isostatic", info["reason"]
    n_prime = net.n_beads
    assert net.n_contacts == 2 * n_prime == info["contacts"] == info["target_contacts"]
    assert info["nonrattlers"] == n_prime
    assert info["rattlers"] == case[0] - n_prime
    # Force balance, recomputed independently: every bead's net force is at the minimiser's
    # tolerance, i.e. 1e-7..1e-10 of a typical contact force (about the pressure).
    residual = np.max(np.hypot(*net_forces(net).T))
    assert residual < 2.0 * info["force_tol"]
    assert residual == pytest.approx(info["max_force_residual"], rel=1e-3, abs=1e-15)
    assert info["pressure"] > 1e3 * residual
    assert info["ambiguous_pairs"] == 0


@pytest.mark.parametrize("case", FAST_CASES)
def test_contacts_are_exactly_the_overlapping_pairs(packs, case):
    net = packs[case]
    pairs, _, overlap = all_pairs(net)
    found = {tuple(p) for p in pairs[overlap > net.info["contact_overlap"]]}
    assert found == {tuple(sorted(c)) for c in net.contacts.tolist()}
    # No ambiguous pair: nothing overlaps by less than the contact threshold.
    assert not np.any((overlap > 0) & (overlap <= net.info["contact_overlap"]))
    # Contacts overlap by far more than the threshold (P ~ overlap), so the count is robust.
    assert overlap[overlap > 0].min() > 10 * net.info["contact_overlap"]


@pytest.mark.parametrize("case", FAST_CASES)
def test_no_rattlers_and_geometry(packs, case):
    net = packs[case]
    assert net.coordination().min() >= 3
    assert remove_rattlers(net.n_beads, net.contacts).all()
    assert net.periodic == (True, True)
    lx, ly = net.box
    assert lx == ly
    assert np.all(net.positions >= 0) and np.all(net.positions < lx)
    assert 2 * net.radii.mean() == pytest.approx(1.0, abs=1e-14)
    # Bidisperse 1.4: two radii only, ratio 1.4.
    values = np.unique(np.round(net.radii, 12))
    assert values.size == 2 and values[1] / values[0] == pytest.approx(1.4, rel=1e-9)
    phi_backbone = np.pi * np.sum(net.radii**2) / (lx * ly)
    assert phi_backbone == pytest.approx(net.info["phi_backbone"], rel=1e-12)
    assert phi_backbone <= net.info["phi"] < 0.87
    # Virial pressure recomputed: sum f r / (2 L^2).
    c = net.contacts
    r = net.contact_lengths()
    rij = net.radii[c[:, 0]] + net.radii[c[:, 1]]
    pressure = np.sum(2 * (1 - r / rij) / rij * r) / (2 * lx * ly)
    assert pressure == pytest.approx(net.info["pressure"], rel=1e-9)
    lo, hi = net.info["accept_window"]
    assert lo <= pressure <= hi


def test_deterministic_given_seed(packs):
    again = jammed(64, 1.4, 1)
    first = packs[(64, 1)]
    np.testing.assert_array_equal(again.positions, first.positions)
    np.testing.assert_array_equal(again.contacts, first.contacts)
    assert again.info["minimiser_steps"] == first.info["minimiser_steps"]
    gen = jammed(64, 1.4, np.random.default_rng(1))
    np.testing.assert_array_equal(gen.positions, first.positions)
    other = packs[(64, 2)]
    assert other.positions.shape != first.positions.shape or not np.array_equal(
        other.positions, first.positions
    )


def test_goodrich_target_and_polydisperse():
    net = jammed(96, 1.4, 5, target="goodrich", dispersity="polydisperse")
    assert net.info["status"] == "isostatic", net.info["reason"]
    assert net.n_contacts == 2 * net.n_beads - 1 == isostatic_target(net.n_beads, "goodrich")
    assert net.info["target"] == "goodrich"
    assert net.radii.max() / net.radii.min() <= 1.4 + 1e-12
    assert np.unique(net.radii).size > 10
    assert np.max(np.hypot(*net_forces(net).T)) < 2 * net.info["force_tol"]


def test_gave_up_is_recorded_not_raised():
    net = jammed(64, 1.4, 0, max_minimisations=3)
    assert net.info["status"] == "gave_up"
    assert "max_minimisations=3" in net.info["reason"]
    assert net.info["minimisations"] == 3
    # Still a valid, force-balanced network of whatever was reached (here: unjammed, empty).
    assert isinstance(net, ContactNetwork)


def test_isostatic_target_counts():
    assert isostatic_target(100) == 200
    assert isostatic_target(100, "paper") == 200
    assert isostatic_target(100, "goodrich") == 199
    with pytest.raises(ValueError, match="target"):
        isostatic_target(10, "maxwell")


def test_rattler_removal_iterates():
    # Triangle 0-1-2 fully connected to 3 (a K4: everyone has 3 contacts), bead 4 touches 0, 1
    # and 5; bead 5 touches only 4. Removing 5 leaves 4 with 2 contacts, so 4 goes too.
    contacts = np.array([[0, 1], [0, 2], [1, 2], [0, 3], [1, 3], [2, 3], [4, 0], [4, 1], [4, 5]])
    alive = remove_rattlers(7, contacts)
    np.testing.assert_array_equal(alive, [True, True, True, True, False, False, False])
    assert not remove_rattlers(3, np.array([[0, 1], [1, 2], [0, 2]])).any()


def test_kernel_forces_are_minus_the_energy_gradient():
    rng = np.random.default_rng(7)
    box = 5.0
    x = rng.uniform(0, box, size=(20, 2))
    radii = rng.uniform(0.4, 0.6, size=20)
    pairs, _ = _fire.overlapping_pairs(x, radii, box)
    assert pairs.shape[0] > 5

    def energy(pos):
        i, j = np.triu_indices(20, k=1)
        d = pos[j] - pos[i]
        d -= box * np.round(d / box)
        r = np.hypot(d[:, 0], d[:, 1])
        delta = np.clip(1 - r / (radii[i] + radii[j]), 0, None)
        return np.sum(delta**2)

    forces = _fire.pair_forces(x, radii, box, pairs)
    h = 1e-6
    grad = np.zeros_like(x)
    for b in range(20):
        for a in range(2):
            xp, xm = x.copy(), x.copy()
            xp[b, a] += h
            xm[b, a] -= h
            grad[b, a] = (energy(xp) - energy(xm)) / (2 * h)
    np.testing.assert_allclose(forces, -grad, atol=1e-8)


def test_fire_reaches_force_tolerance_from_random_overlaps():
    rng = np.random.default_rng(3)
    n = 50
    radii = np.full(n, 0.5)
    box = np.sqrt(n * np.pi * 0.25 / 0.6)
    x = rng.uniform(0, box, size=(n, 2))
    status, steps, fmax, energy, _ = _fire.fire_minimise(
        x, radii, box, 1e-13, 0.05, 0.3, 10**6, 0.3
    )
    assert status == _fire.CONVERGED and fmax < 1e-13 and steps > 0
    # phi = 0.6 is far below jamming: the minimum has no overlaps at all.
    assert energy < 1e-24
    assert np.all((x >= 0) & (x < box))


def _random_bidisperse(n, phi, seed):
    """Random positions of n beads (half of radius 0.5 / 1.2, half 0.7 / 1.2, mean diameter 1)
    in the periodic square box of packing fraction phi: ``(x, radii, box)``."""
    radii = np.where(np.arange(n) < n // 2, 0.5 / 1.2, 0.7 / 1.2)
    box = float(np.sqrt(np.pi * np.sum(radii**2) / phi))
    return np.random.default_rng(seed).uniform(0, box, size=(n, 2)), radii, box


def test_fire_converges_below_the_round_off_of_absolute_positions():
    # A compressed bidisperse pack (phi = 0.86, N = 512, box ~ 22 d, ulp(L) = 3.6e-15): forces
    # from absolute positions have round-off ~1e-14, but FIRE works on displacements from the
    # pair-list build and reaches 1e-15; the returned absolute positions then carry only their
    # own rounding (residual ~ eps * L per contact).
    x, radii, box = _random_bidisperse(512, 0.86, seed=1)
    status, _, fmax, energy, _ = _fire.fire_minimise(x, radii, box, 1e-15, 0.05, 0.29, 10**5, 0.1)
    assert status == _fire.CONVERGED and fmax < 1e-15
    pairs, overlap = _fire.overlapping_pairs(x, radii, box)
    residual = np.max(np.hypot(*_fire.pair_forces(x, radii, box, pairs).T))
    assert residual < 100 * np.finfo(float).eps * box
    assert energy == pytest.approx(np.sum(overlap**2), rel=1e-9)
    # Restarting from the rounded positions finds the same minimum at once.
    status, steps, fmax, _, _ = _fire.fire_minimise(x, radii, box, 1e-15, 0.05, 0.29, 10**5, 0.1)
    assert status == _fire.CONVERGED and steps < 2000


def _fused_force_loop(x, radii, box, pairs):
    """One plain-Python loop over the pairs, in order: the harmonic pair force added to both
    beads as it is computed (the kernel's fused loop before its force pass was split)."""
    f, energy, half = np.zeros_like(x), 0.0, 0.5 * box
    for i, j in pairs:
        d = [float(x[j, a] - x[i, a]) for a in (0, 1)]
        dx, dy = (c - box if c >= half else c + box if c < -half else c for c in d)
        rij = radii[i] + radii[j]
        r2 = dx * dx + dy * dy
        if r2 >= rij * rij:
            continue
        r = math.sqrt(r2)
        delta = 1.0 - r / rij
        fr = 2.0 * delta / (rij * r)
        f[i, 0] -= fr * dx
        f[i, 1] -= fr * dy
        f[j, 0] += fr * dx
        f[j, 1] += fr * dy
        energy += delta * delta
    return f, energy


def test_split_force_pass_equals_the_fused_loop_bit_for_bit():
    # FIRE's force pass gathers the pair separations, computes the force terms in a vectorised
    # loop and scatters them in pair order; with zero displacements it must give exactly what
    # the fused loop over the same pairs gives (the same expressions, the same summation order),
    # touching and non-touching pairs (the skin) alike. pair_forces is that pass too.
    x, radii, box = _random_bidisperse(400, 0.84, seed=7)
    _fire.fire_minimise(x, radii, box, 1e-4, 0.05, 0.29, 10**4, 0.1)
    pairs = _fire._candidate_pairs(x, radii, box, 0.1)
    rij = _fire._touching_lengths(radii, pairs)
    touching = np.sum(_fire._pair_vectors(x, box, pairs) ** 2, axis=1) < rij**2
    assert 0 < touching.sum() < len(pairs)  # both kinds of pair are exercised
    split = np.zeros_like(x)
    energy = _fire._forces_relative(
        np.zeros_like(x), pairs, _fire._pair_vectors(x, box, pairs), rij,
        _fire._work_arrays(len(pairs)), split,
    )  # fmt: skip
    fused, fused_energy = _fused_force_loop(x, radii, box, pairs)
    assert energy == fused_energy
    assert np.array_equal(split, fused)
    assert np.array_equal(_fire.pair_forces(x, radii, box, pairs), fused)


def test_fire_refuses_coincident_bead_centres():
    # The vectorised force terms divide by r without a zero check: r = 0 gives a NaN force,
    # which must stop FIRE with the package's error, not pass for a small force.
    radii = np.full(4, 0.5)
    x = np.array([[1.0, 1.0], [1.0, 1.0], [3.0, 3.0], [2.2, 1.0]])
    with pytest.raises(ConvergenceError, match="NaN"):
        _fire.fire_minimise(x, radii, 5.0, 1e-13, 0.05, 0.3, 100, 0.1)


def test_default_tolerances_tighten_above_1024_beads():
    # Module docstring, "Larger packs": force_tol 1e-13 * 1024 / N, contact_overlap at least ten
    # times the round-off of absolute positions. The defaults are recorded in info.
    small = jammed(64, 1.4, 0).info
    assert small["force_tol"] == 1e-13 and small["contact_overlap"] == 1e-12
    kw = jammed_module.default_tolerances(8192, 1.4)
    assert kw["force_tol"] == pytest.approx(1.25e-14)
    assert kw["contact_overlap"] == pytest.approx(2.5e-15 * np.sqrt(8192))
    assert kw["contact_overlap"] > 10 * kw["force_tol"]


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"n_beads": 8}, "n_beads"),
        ({"n_beads": 64.0}, "n_beads"),
        ({"alpha": 0.9}, "alpha"),
        ({"alpha": float("nan")}, "alpha"),
        ({"seed": None}, "seed"),
        ({"seed": -1}, "seed"),
        ({"dispersity": "tridisperse"}, "dispersity"),
        ({"target": "maxwell"}, "target"),
        ({"phi_init": 0.9}, "phi_init"),
        ({"dphi0": 0.0}, "dphi0"),
        ({"dphi_min": 1.0}, "dphi_min"),
        ({"force_tol": -1.0}, "force_tol"),
        ({"contact_overlap": 1e-14}, "contact_overlap"),
        ({"pressure_window": (1e-6, 1e-8)}, "pressure_window"),
        ({"accept_window": (1e-7, 1e-6)}, "pressure_window"),
        ({"max_steps": 0}, "max_steps"),
        ({"max_minimisations": 2.5}, "max_minimisations"),
        ({"dt0": 1.0, "dt_max": 0.1}, "dt_max"),
    ],
)
def test_bad_parameters_are_named(kwargs, name):
    args = {"n_beads": 64, "alpha": 1.4, "seed": 0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        jammed(args.pop("n_beads"), args.pop("alpha"), args.pop("seed"), **args)


@pytest.mark.slow
def test_ensemble_of_1024_matches_published_statistics():
    """phi_J, rattler fraction and an isotropic contact-angle distribution (O'Hern 2003)."""
    n_packs = 20
    nets = [jammed(1024, 1.4, 1000 + k) for k in range(n_packs)]
    ok = [net for net in nets if net.info["status"] == "isostatic"]
    assert len(ok) >= 0.8 * n_packs
    for net in ok:
        assert net.n_contacts == 2 * net.n_beads
        assert net.info["ambiguous_pairs"] == 0
        assert net.info["max_force_residual"] < 2 * net.info["force_tol"]
        assert net.coordination().min() >= 3
    phi = np.mean([net.info["phi"] for net in nets])
    assert 0.835 <= phi <= 0.845
    rattler_fraction = np.mean([net.info["rattlers"] / 1024 for net in nets])
    assert 0.03 <= rattler_fraction <= 0.08
    # Folded angle with the vertical, uniform on [0, pi/2] for an isotropic pack.
    angles = np.concatenate([np.arccos(np.abs(net.contact_normals()[:, 1])) for net in ok])
    assert stats.kstest(angles, stats.uniform(0, np.pi / 2).cdf).pvalue > 1e-3


@pytest.mark.parametrize(("n", "box", "skin"), [(40, 4.0, 0.3), (300, 14.0, 0.1), (300, 14.0, 0.0)])
def test_cell_list_finds_exactly_the_brute_force_pairs(n, box, skin):
    # The first case has fewer than 3 cells a side (all-pairs branch), the others a cell list.
    rng = np.random.default_rng(11)
    x = rng.uniform(0, box, size=(n, 2))
    radii = rng.uniform(0.35, 0.7, size=n)
    found = _fire._candidate_pairs(x, radii, box, skin)
    i, j = np.triu_indices(n, k=1)
    d = x[j] - x[i]
    d -= box * np.round(d / box)
    near = np.hypot(d[:, 0], d[:, 1]) < radii[i] + radii[j] + skin
    expected = {(a, b) for a, b in zip(i[near].tolist(), j[near].tolist(), strict=True)}
    assert len(expected) > n // 2
    assert found.shape[0] == len(expected)  # no pair twice
    assert {tuple(p) for p in found.tolist()} == expected
    assert np.all(found[:, 0] < found[:, 1])


def _state(phi, pressure):
    return jammed_module._Eval(phi, pressure, 0, 0, 0, 0, pressure > 0)


def test_next_phi_extrapolates_the_linear_pressure_to_the_target():
    # Synthetic harmonic branch P = k (phi - phi_J): two jammed states give the target exactly.
    k, phi_j, p_star = 0.83, 0.8412, 1e-7
    states = [_state(phi_j + p / k, p) for p in (3e-4, 2e-5)]
    lo = _state(0.840, 0.0)
    guess = jammed_module._next_phi(lo, states[0], states, p_star)
    assert guess == pytest.approx(phi_j + p_star / k, abs=1e-13)
    # One jammed state: the measured bulk slope stands in for k.
    one = jammed_module._next_phi(lo, states[0], states[:1], p_star)
    assert one == pytest.approx(states[0].phi - (3e-4 - p_star) / jammed_module._BULK_SLOPE)
    # A guess outside the bracket falls back to bisection.
    tight = _state(phi_j + 3e-4 / k - 1e-6, 0.0)
    assert jammed_module._next_phi(tight, states[0], states[:1], p_star) == pytest.approx(
        0.5 * (tight.phi + states[0].phi)
    )


def test_energy_bound_on_the_pressure_behind_the_early_stop():
    # P = sum f r / (2 A) <= sqrt(3 N E) / A when each bead has at most 6 overlapping pairs.
    rng = np.random.default_rng(5)
    n = 200
    radii = np.where(np.arange(n) < n // 2, 0.5, 0.7) / 1.2
    box = np.sqrt(np.pi * np.sum(radii**2) / 0.845)
    x = rng.uniform(0, box, size=(n, 2))
    _fire.fire_minimise(x, radii, box, 1e-6, 0.05, 0.25, 10**5, 0.1)
    pairs, overlap = _fire.overlapping_pairs(x, radii, box)
    assert pairs.shape[0] <= 3 * n
    energy = np.sum(overlap[overlap > 0] ** 2)
    pressure = jammed_module._virial_pressure(x, radii, box, pairs)
    assert 0 < pressure <= np.sqrt(3 * n * energy) / box**2


def test_stuck_branches_restart_and_are_reported(monkeypatch):
    # Declare every branch stuck: the build restarts _MAX_RESTARTS times from new random
    # states, then gives up and says why. (Restarts draw fresh states, so a seed that brackets
    # on its first branch need not bracket again: every count search is made to fail.)
    _every_search_stuck(monkeypatch)
    net = jammed(64, 1.4, 10)
    info = net.info
    assert info["status"] == "gave_up"
    assert info["restarts"] == jammed_module._MAX_RESTARTS
    assert "restarts" in info["reason"] and "jumps over the target" in info["reason"]
    again = jammed(64, 1.4, 10)
    np.testing.assert_array_equal(again.positions, net.positions)


# Small packs whose contact-count search runs long enough to bracket the target: 64 beads,
# seeds 4 and 9, and 128 beads, seed 8, step twice in one direction inside a bracket (where the
# paper's reverse-and-halve rule relaxes again at a phi it has already evaluated); 64 beads,
# seed 38, brackets with an unjammed swell end (the half-pressure guess).
SEARCH_CASES = [(64, s) for s in range(12)] + [(128, s) for s in range(10)] + [(64, 38)]


@pytest.fixture(scope="module")
def traced_packs() -> dict[tuple[int, int], ContactNetwork]:
    return {(n, s): jammed(n, 1.4, s, trace=True) for n, s in SEARCH_CASES}


def _count_searches(trace: list[tuple]) -> list[list[tuple]]:
    """One list per contact-count search: its starting state (the last minimisation of stage 1,
    trace stage 1) followed by its stage-2 minimisations."""
    searches, current = [], []
    for row in trace:
        if row[6] == 2:
            current.append(row)
        else:
            if len(current) > 1:
                searches.append(current)
            current = [row]
    if len(current) > 1:
        searches.append(current)
    return searches


def _wants_swelling(pressure: float, excess: int, accept_window) -> bool:
    """The search's direction rule, from a trace row: shrink a jammed state (P above the accept
    window's floor) that is hyperstatic or above its top; swell everything else. (An unjammed
    stop has P < 1e-2 of the floor, so P alone tells it apart.)"""
    lo, hi = accept_window
    return not (pressure > lo and (excess > 0 or pressure > hi))


def test_count_search_bisects_its_bracket_and_never_relaxes_twice_at_one_phi(traced_packs):
    same_direction_steps = 0  # bracketed steps where the paper's rule would revisit a phi
    bracketed_steps = 0
    guesses = 0
    for case, net in traced_packs.items():
        window = net.info["accept_window"]
        for search in _count_searches(net.info["trace"]):
            # Trace rows (phi, P, ...) of the largest phi that wants swelling and the smallest
            # that wants shrinking.
            swell = shrink = None
            seen: set[float] = set()
            previous = None
            slopes = []
            for row in search:
                phi = row[0]
                assert phi not in seen, (case, phi)
                seen.add(phi)
                if swell is not None and shrink is not None:
                    # Strictly inside the bracket (bit for bit: the trace records the phi the
                    # search asked for) ...
                    assert swell[0] < phi < shrink[0], (case, swell[0], phi, shrink[0])
                    bracketed_steps += 1
                    if _wants_swelling(*previous) == _wants_swelling(row[1], row[4], window):
                        same_direction_steps += 1
                    if phi != swell[0] + 0.5 * (shrink[0] - swell[0]):
                        # ... at its midpoint, or, when the swell end is unjammed or below
                        # the accept floor, at half the shrink end's pressure on a linear
                        # P(phi) whose slope is one per search and near the measured bulk
                        # slope of harmonic bidisperse packs (0.77-0.92).
                        assert swell[1] <= window[0], case
                        slopes.append(0.5 * shrink[1] / (shrink[0] - phi))
                        guesses += 1
                if _wants_swelling(row[1], row[4], window):
                    swell = row if swell is None or phi > swell[0] else swell
                else:
                    shrink = row if shrink is None or phi < shrink[0] else shrink
                previous = (row[1], row[4], window)
            if slopes:
                assert 0.5 < min(slopes) and max(slopes) < 1.5, (case, slopes)
                # The implied slopes agree to the rounding of phi (~1e-16) over the step.
                np.testing.assert_allclose(slopes, slopes[0], rtol=1e-4)
    # The ensemble exercises the cases the bracket exists for (measured: 19 bracketed steps, 10
    # in the direction of the step before, at (64, 4), (64, 9), (128, 8) and (64, 38), and 2
    # half-pressure guesses at (64, 38)).
    assert bracketed_steps >= 4 and same_direction_steps >= 2 and guesses >= 1


@pytest.mark.parametrize("case", SEARCH_CASES)
def test_bracketed_search_packs_are_isostatic(traced_packs, case):
    # The same physical checks as for FAST_CASES, on packs whose search bracketed the target.
    one = {case: traced_packs[case]}
    test_isostatic_and_force_balanced(one, case)
    test_contacts_are_exactly_the_overlapping_pairs(one, case)
    test_no_rattlers_and_geometry(one, case)


def test_descent_step_bounds_the_pressure_drop():
    # Synthetic harmonic branch P = k (phi - phi_J) with k = 0.9, off the 0.8 used before a
    # secant exists: every step must land jammed (P > 0), a factor <= 3 (bulk slope) or
    # <= _DESCENT (secant) below, and never below p_star.
    k, phi_j, p_star = 0.9, 0.8412, 1e-7
    top = _state(phi_j + 5e-4 / k, 5e-4)
    lo = _state(0.840, 0.0)
    first, aim = jammed_module._descent_phi(top, [top], p_star, lo)
    assert aim == pytest.approx(5e-4 / 3)
    p_first = k * (first - phi_j)
    # Slope 0.8 < k overestimates the step: drop 2/3 of P predicted, 3/4 realised.
    assert p_first == pytest.approx(5e-4 - 0.9 / 0.8 * (5e-4 - 5e-4 / 3))
    assert 0 < p_first < 5e-4
    second_state = _state(first, p_first)
    second, aim = jammed_module._descent_phi(second_state, [top, second_state], p_star, lo)
    assert aim == pytest.approx(p_first / jammed_module._DESCENT)
    # With the secant the step is exact: a factor _DESCENT.
    assert k * (second - phi_j) == pytest.approx(p_first / jammed_module._DESCENT, rel=1e-9)
    near = _state(phi_j + 3e-7 / k, 3e-7)
    last, aim = jammed_module._descent_phi(near, [second_state, near], p_star, lo)
    assert aim == p_star
    assert k * (last - phi_j) == pytest.approx(p_star, rel=1e-6)
    # A step that would cross the last unjammed state bisects instead.
    close_lo = _state(second + 1e-9, 0.0)
    guard, _ = jammed_module._descent_phi(second_state, [top, second_state], p_star, close_lo)
    assert guard == pytest.approx(0.5 * (close_lo.phi + second_state.phi))


def test_stage_one_reaches_the_window_from_above():
    # Once jammed above the pressure window, stage 1 only decompresses, through jammed states,
    # each a bounded factor below the last (no relaxation in between lands unjammed).
    net = jammed(256, 1.4, np.random.SeedSequence([2012, 256, 0]), trace=True)
    assert net.info["status"] == "isostatic"
    stage1 = [t for t in net.info["trace"] if t[6] == 1]
    first_jam = next(i for i, t in enumerate(stage1) if t[1] > 1e-6)
    descent = stage1[first_jam:]
    pressures = [t[1] for t in descent]
    assert all(p > 1e-8 for p in pressures)
    steps = list(itertools.pairwise(pressures))
    assert all(b < a for a, b in steps)
    assert all(a / b < 3 * jammed_module._DESCENT for a, b in steps)


def test_a_pack_that_comes_unjammed_below_a_jammed_state_swells_again():
    # SeedSequence([7, 128, 11]): jammed at phi = 0.832 (P = 5.7e-4), the first decompression
    # lands unjammed (the pack rearranged: its jamming point moved up by ~7e-3). Stage 1 must
    # then swell from there by dphi0 and never relax inside the old bracket again, where every
    # relaxation would re-form the network.
    net = jammed(128, 1.4, np.random.SeedSequence([7, 128, 11]), trace=True)
    assert net.info["status"] == "isostatic"
    stage1 = [t for t in net.info["trace"] if t[6] == 1]
    i = next(i for i in range(1, len(stage1)) if stage1[i][0] < stage1[i - 1][0])
    top, landing = stage1[i - 1], stage1[i]
    assert top[1] > 1e-6 and top[10] and not landing[10]  # jammed above the window, then not
    assert stage1[i + 1][0] == pytest.approx(landing[0] + 2e-3, abs=1e-15)
    assert all(t[0] > top[0] for t in stage1[i + 1 :])


def _linear_network(phi, phi_c=0.8413, k=0.8, n=40, opening=(0.84129, 2e-13)):
    """Synthetic fixed network: overlaps and P linear in phi, P = k (phi - phi_c). Every contact
    closes at phi_c except one, whose overlap falls to ``opening[1]`` at ``opening[0]``."""
    rng = np.random.default_rng(3)
    rates = rng.uniform(0.2, 1.0, size=n)
    overlap = rates * (phi - phi_c)
    phi_open, at = opening
    rate = 2.0
    overlap[7] = at + rate * (phi - phi_open)  # the first to open on decompression
    state = jammed_module._Eval(phi, k * (phi - phi_c), 0, 0, 2, 0, True)
    return state, overlap


def test_opening_pressure_extrapolates_each_overlap_of_a_fixed_network():
    # The count drops where the first overlap falls to contact_overlap; on a fixed network the
    # overlaps and the pressure are linear in phi, so two states give that pressure exactly.
    co = 2e-13
    a, ov_a = _linear_network(0.8413 + 1e-7)
    b, ov_b = _linear_network(0.8413 + 5e-8)
    p_open = jammed_module._opening_pressure(a, ov_a, b, ov_b, co)
    # Contact 7 would open only below the network's own jamming point phi_c; the others reach
    # contact_overlap just above it (P = k co / rate <= 8e-13).
    assert 0.0 < p_open < 1e-12
    # A contact that opens above phi_c: P at its opening, whichever state comes first.
    phi_open = 0.8413 + 1e-8
    a, ov_a = _linear_network(0.8413 + 1e-7, opening=(phi_open, co))
    b, ov_b = _linear_network(0.8413 + 5e-8, opening=(phi_open, co))
    expected = 0.8 * 1e-8
    assert jammed_module._opening_pressure(a, ov_a, b, ov_b, co) == pytest.approx(expected)
    assert jammed_module._opening_pressure(b, ov_b, a, ov_a, co) == pytest.approx(expected)
    # No overlap falls on decompression: nothing opens.
    assert jammed_module._opening_pressure(a, -ov_a, b, -ov_b, co) == 0.0


class _ScriptedProtocol(jammed_module._Protocol):
    """Stage 2 on a synthetic branch: every relaxation lands on one fixed hyperstatic network
    (excess +2, overlaps linear in phi), which first loses a contact at ``phi_open``."""

    def __init__(self, phi_open):
        kw = jammed_module._settings(
            256, 1.4, force_tol=None, contact_overlap=None, dt0=None, dt_max=None,
            phi_init=0.8, dphi0=2e-3, dphi_min=1e-12, pressure_window=(1e-8, 1e-6),
            accept_window=(1e-9, 1e-3), skin=0.1, max_steps=10, max_minimisations=400,
        )  # fmt: skip
        super().__init__(np.zeros((256, 2)), np.full(256, 0.5), 10.0, None, target="paper",
                         kw=kw, trace=False)  # fmt: skip
        self.phi_open = phi_open
        self.relaxed = []

    def relax(self, phi, stage, p_decision=None):
        self.relaxed.append(phi)
        state, overlap = _linear_network(phi, opening=(self.phi_open, self.kw["contact_overlap"]))
        if state.pressure <= self.a_lo:
            state = jammed_module._Eval(phi, max(state.pressure, 0.0), 0, 0, 0, 0, False)
        return dataclasses.replace(state, network=(np.arange(overlap.size), overlap))


def test_a_network_that_keeps_its_excess_down_to_the_floor_is_left_early():
    # Opening below the accept window's floor (P = 0.8 * 5e-10 = 4e-10 < 1e-9): the second
    # hyperstatic state already proves the branch has no target count; leave it there.
    p = _ScriptedProtocol(phi_open=0.8413 + 5e-10)
    start, overlap = _linear_network(0.8413 + 1e-6 / 0.8, opening=(p.phi_open, 1e-12))
    start_p = dataclasses.replace(start, network=(np.arange(overlap.size), _linear_network(
        start.phi, opening=(p.phi_open, p.kw["contact_overlap"]))[1]))  # fmt: skip
    with pytest.raises(jammed_module._Stuck, match="below the accept window's floor"):
        p.count_search(start_p, 0.8)
    assert len(p.relaxed) == 1
    # Opening inside the window (P = 8e-9): the search goes on past the second state.
    q = _ScriptedProtocol(phi_open=0.8413 + 1e-8)
    start_q = dataclasses.replace(start, network=(np.arange(overlap.size), _linear_network(
        start.phi, opening=(q.phi_open, q.kw["contact_overlap"]))[1]))  # fmt: skip
    with pytest.raises(jammed_module._Fail):
        q.kw["max_minimisations"] = 8
        q.counters["minimisations"] = 0
        q.relax = _budgeted(q)
        q.count_search(start_q, 0.8)
    assert len(q.relaxed) >= 3


def _budgeted(protocol):
    scripted = protocol.relax

    def relax(phi, stage, p_decision=None):
        if len(protocol.relaxed) >= protocol.kw["max_minimisations"]:
            raise jammed_module._Fail("budget")
        return scripted(phi, stage, p_decision)

    return relax


def _every_search_stuck(monkeypatch):
    def stuck(self, ev, slope):
        raise jammed_module._Stuck(f"the contact count jumps over the target near P={ev.pressure}")

    monkeypatch.setattr(jammed_module._Protocol, "count_search", stuck)


def test_restarts_draw_a_new_random_state_at_phi_init(monkeypatch):
    # Every branch stuck: each restart relaxes a fresh random state at phi_init (trace stage 0)
    # and swells from there by dphi0, not from next to the old jamming point.
    _every_search_stuck(monkeypatch)
    net = jammed(64, 1.4, 10, trace=True)
    trace = net.info["trace"]
    restarts = [i for i, t in enumerate(trace) if t[6] == 0]
    assert len(restarts) == jammed_module._MAX_RESTARTS
    for i in restarts:
        assert trace[i][0] == 0.8 and not trace[i][10]
        assert trace[i + 1][0] == pytest.approx(0.802, abs=1e-15)
