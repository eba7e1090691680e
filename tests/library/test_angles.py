"""Contact-angle statistics (paper Sec. VI)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic import ContactNetwork
from isostatic.observables.angles import (
    angle_distribution,
    contact_angles,
    contact_angles_from_beads,
    large_beads,
    mean_contact_angle,
    mean_downward_angle,
    size_resolved_angle_distribution,
)
from isostatic.packs.lattices import lattice

S3 = math.sqrt(3.0)


def paper_triangle() -> ContactNetwork:
    """The paper's Fig. SampleComputation: beads 1-3 (indices 0-2) on a rough floor.

    Contacts A-F in order: A 1-2, B 1-3 (30 degrees), C 2-3 (horizontal), D 2-floor
    (30 degrees), E 2-floor (straight down), F 3-floor (45 degrees). Diameter 1.
    """
    h = math.sqrt(0.5)
    positions = [
        (0.0, S3 / 2),  # 1
        (-0.5, 0.0),  # 2
        (0.5, 0.0),  # 3
        (-1.0, -S3 / 2),  # floor under D
        (-0.5, -1.0),  # floor under E
        (0.5 + h, -h),  # floor under F
    ]
    contacts = [(0, 1), (0, 2), (1, 2), (1, 3), (1, 4), (2, 5)]
    fixed = [False, False, False, True, True, True]
    return ContactNetwork(positions, np.full(6, 0.5), contacts, fixed=fixed)


def test_paper_triangle_exact_angles():
    net = paper_triangle()
    np.testing.assert_allclose(
        np.degrees(contact_angles(net)), [30, 30, 90, 30, 0, 45], rtol=0, atol=1e-12
    )
    ends = np.degrees(contact_angles_from_beads(net))
    # Bead 1 sees beads 2 and 3 at 150 degrees from the upward vertical; they see it at 30.
    np.testing.assert_allclose(ends[0], [150, 30], atol=1e-12)
    np.testing.assert_allclose(ends[1], [150, 30], atol=1e-12)
    np.testing.assert_allclose(ends[2], [90, 90], atol=1e-12)
    np.testing.assert_allclose(ends[4], [180, 0], atol=1e-12)
    np.testing.assert_allclose(ends.sum(axis=1), 180.0, atol=1e-12)
    # Bead-bead contacts only (default) and with the floor contacts.
    assert mean_contact_angle(net).mean == pytest.approx(50.0, abs=1e-12)
    assert math.isnan(mean_contact_angle(net).sem)
    assert mean_contact_angle(net, include_fixed=True).mean == pytest.approx(37.5, abs=1e-12)
    # Downward from every bead: A and B from bead 1 at 30, C horizontal split between ends.
    assert mean_downward_angle(net, beads="all").mean == pytest.approx(50.0, abs=1e-12)
    # With the floor: bead 2 goes down along D (30), E (0); bead 3 along F (45).
    got = mean_downward_angle(net, beads="all", include_fixed=True).mean
    assert got == pytest.approx(37.5, abs=1e-12)


def test_exact_axes_and_periodic_image():
    # A contact across the periodic side is read by minimum image.
    net = ContactNetwork(
        [(0.1, 0.0), (9.9, 0.0), (0.1, 1.0), (0.1 + 0.5, 1.0 + S3 / 2)],
        np.full(4, 0.5),
        [(0, 1), (0, 2), (2, 3)],
        box=(10.0, 5.0),
        periodic=(True, False),
    )
    np.testing.assert_allclose(np.degrees(contact_angles(net)), [90, 0, 30], atol=1e-12)
    np.testing.assert_allclose(
        np.degrees(contact_angles_from_beads(net)), [[90, 90], [0, 180], [30, 150]], atol=1e-12
    )


def test_end_resolved_distribution_is_symmetric_and_normalised():
    packs = [lattice("diagonal", 300, 0.3, seed=s) for s in range(3)]
    for bins in (90, 37):
        dist = angle_distribution(packs, bins=bins)
        widths = np.diff(dist.edges)
        assert np.sum(dist.density * widths) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(dist.density, dist.density[::-1], atol=1e-12)
        assert dist.edges[0] == 0.0 and dist.edges[-1] == pytest.approx(np.pi)
    # Explicit edges covering half the range hold half the angles.
    half = angle_distribution(packs, bins=np.linspace(0, np.pi / 2, 10))
    assert np.sum(half.density * np.diff(half.edges)) == pytest.approx(0.5, abs=1e-12)
    # Independent check of one bin against a direct count.
    theta = np.concatenate(
        [contact_angles_from_beads(p)[~p.fixed[p.contacts].any(1)] for p in packs]
    )
    theta = theta.ravel()
    edges = angle_distribution(packs, bins=18).edges
    inside = np.count_nonzero((theta >= edges[3]) & (theta < edges[4]))
    dens = angle_distribution(packs, bins=18).density[3]
    assert dens == pytest.approx(inside / (theta.size * (edges[4] - edges[3])), rel=1e-12)


def test_perfect_lattice_distributions_are_deltas():
    net = lattice("kagome_vertical", rows=6, columns=3)
    dist = angle_distribution(net, bins=180)  # 1-degree bins
    mass = dist.density * np.diff(dist.edges)
    nonzero = np.flatnonzero(mass > 0)
    centres = np.degrees(0.5 * (dist.edges[:-1] + dist.edges[1:]))[nonzero]
    # 0 and 180 land in the first and last bins; 60 and 120 sit on bin edges, which numpy
    # assigns to the bin above.
    np.testing.assert_allclose(centres, [0.5, 60.5, 120.5, 179.5], atol=1e-9)
    counted = net.contacts[~net.fixed[net.contacts].any(1)].shape[0]
    vertical = np.count_nonzero(np.abs(np.degrees(contact_angles(net))) < 1e-9)
    vertical -= 2 * 3  # the struts' floor bonds are not counted
    assert mass[0] == pytest.approx(vertical / (2 * counted), abs=1e-12)


def test_mean_angles_of_perfect_lattices():
    # Closed forms from the bond counts: floor bonds excluded by default.
    rows, cols = 5, 4
    diag = lattice("diagonal", rows=rows, columns=cols)
    assert mean_contact_angle(diag).mean == pytest.approx(45.0, abs=1e-12)
    kh = lattice("kagome_horizontal", rows=rows, columns=cols)
    n90, n30 = 2 * rows * cols, 4 * rows * cols - 2 * cols
    expected = (90 * n90 + 30 * n30) / (n90 + n30)
    assert mean_contact_angle(kh).mean == pytest.approx(expected, abs=1e-12)
    assert mean_contact_angle(kh, include_fixed=True).mean == pytest.approx(50.0, abs=1e-12)
    kv = lattice("kagome_vertical", rows=rows, columns=cols)
    assert mean_contact_angle(kv, include_fixed=True).mean == pytest.approx(40.0, abs=1e-12)
    # Downward from all beads reproduces the folded mean exactly (horizontal bonds split).
    for net in (diag, kh, kv):
        a, b = mean_downward_angle(net, beads="all"), mean_contact_angle(net)
        assert a.mean == pytest.approx(b.mean, abs=1e-12)


def test_standard_error_over_packs():
    packs = [lattice("kagome_horizontal", 200, 0.2, seed=s) for s in range(6)]
    per_pack = [mean_contact_angle(p).mean for p in packs]
    got = mean_contact_angle(packs)
    assert got.mean == pytest.approx(np.mean(per_pack), abs=1e-12)
    assert got.sem == pytest.approx(np.std(per_pack, ddof=1) / math.sqrt(6), rel=1e-12)
    assert got.sem > 0
    down = mean_downward_angle(packs, beads="all")
    assert down.mean == pytest.approx(got.mean, abs=1e-10)


def bidisperse_pack(seed: int, n: int = 200) -> ContactNetwork:
    """A random bidisperse network (radius ratio 3.5) with random contacts and a fixed floor."""
    rng = np.random.default_rng(seed)
    radii = np.where(rng.random(n) < 0.5, 1.0, 3.5)
    radii /= 2 * radii.mean()
    positions = rng.uniform(0, 10, size=(n, 2))
    pairs = set()
    while len(pairs) < 2 * n:
        i, j = rng.integers(0, n, 2)
        if i != j:
            pairs.add((min(i, j), max(i, j)))
    fixed = positions[:, 1] < 1.0
    return ContactNetwork(positions, radii, sorted(pairs), fixed=fixed)


def test_size_classes_sum_to_total():
    packs = [bidisperse_pack(s) for s in range(4)]
    res = size_resolved_angle_distribution(packs, bins=45)
    full = angle_distribution(packs, bins=45)
    np.testing.assert_allclose(res.small + res.large, full.density, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.total, full.density, rtol=0, atol=1e-12)
    widths = np.diff(res.edges)
    assert np.sum(res.large * widths) == pytest.approx(res.fraction_large, abs=1e-12)
    # The class fraction counts contact ends at large beads directly.
    ends = np.concatenate([p.contacts[~p.fixed[p.contacts].any(1)].ravel() for p in packs])
    radii = np.concatenate(
        [p.radii[p.contacts[~p.fixed[p.contacts].any(1)]].ravel() for p in packs]
    )
    assert res.fraction_large == pytest.approx(np.mean(radii > 0.5 * (radii.min() + radii.max())))
    assert ends.size == radii.size
    # Classes need not be symmetric; a threshold below every radius puts everything in "large".
    everything = size_resolved_angle_distribution(packs, bins=45, threshold=1e-6)
    np.testing.assert_allclose(everything.large, full.density, atol=1e-12)
    assert everything.fraction_large == 1.0


def test_size_class_is_decided_per_end():
    # One small bead resting on one large bead straight below: the small bead's end sees
    # its partner at 180 degrees, the large bead's end at 0.
    net = ContactNetwork([(0.0, 0.0), (0.0, 1.0)], [0.8, 0.2], [(0, 1)])
    assert large_beads(net).tolist() == [True, False]
    res = size_resolved_angle_distribution(net, bins=4)
    width = np.pi / 4
    np.testing.assert_allclose(res.large * width, [0.5, 0, 0, 0])
    np.testing.assert_allclose(res.small * width, [0, 0, 0, 0.5])
    # Downward from the large bead: there is none; from the small one: 0 degrees.
    with pytest.raises(ValueError, match="large"):
        mean_downward_angle(net, beads="large")
    assert mean_downward_angle(net, beads="small").mean == pytest.approx(0.0, abs=1e-12)


def test_downward_from_large_beads_by_hand():
    # A large bead on two small ones at 40 degrees; a small bead on the large one at 10.
    big, small = 0.7, 0.3
    a = math.radians(40)
    b = math.radians(10)
    positions = [
        (0.0, 0.0),  # large
        (-math.sin(a), -math.cos(a)),  # small, below-left
        (math.sin(a), -math.cos(a)),  # small, below-right
        (math.sin(b), math.cos(b)),  # small, above
    ]
    net = ContactNetwork(positions, [big, small, small, small], [(0, 1), (0, 2), (0, 3)])
    assert mean_downward_angle(net).mean == pytest.approx(40.0, abs=1e-12)
    assert mean_downward_angle(net, beads="small").mean == pytest.approx(10.0, abs=1e-12)
    assert mean_downward_angle(net, threshold=0.5).mean == pytest.approx(40.0, abs=1e-12)
    assert mean_contact_angle(net).mean == pytest.approx(30.0, abs=1e-12)


def test_lattice_peaks_survive_disorder_in_the_mean():
    # Paper Sec. VI: diagonal lattice <theta> = 45 degrees.
    packs = [lattice("diagonal", 2340, 0.2, seed=s) for s in range(4)]
    got = mean_contact_angle(packs)
    assert got.mean == pytest.approx(45.0, abs=0.5)
    assert 0 < got.sem < 0.2


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda n: angle_distribution(n, bins=0), "bins"),
        (lambda n: angle_distribution(n, bins=[0.0, 4.0]), "bin edges"),
        (lambda n: angle_distribution(n, bins=[1.0, 0.5]), "bins"),
        (lambda n: angle_distribution([]), "networks"),
        (lambda n: angle_distribution([n, "pack"]), r"networks\[1\]"),
        (lambda n: mean_downward_angle(n, beads="medium"), "beads"),
        (lambda n: mean_downward_angle(n, threshold=-1.0), "threshold"),
        (lambda n: size_resolved_angle_distribution(n, threshold=0.0), "threshold"),
    ],
)
def test_bad_arguments_are_named(call, match):
    with pytest.raises(ValueError, match=match):
        call(paper_triangle())


def test_pack_without_countable_contacts():
    net = ContactNetwork([(0.0, 0.0), (0.0, 1.0)], [0.5, 0.5], [(0, 1)], fixed=[True, False])
    with pytest.raises(ValueError, match="include_fixed"):
        mean_contact_angle(net)
    with pytest.raises(ValueError, match="include_fixed"):
        angle_distribution(net)
    assert mean_contact_angle(net, include_fixed=True).mean == pytest.approx(0.0)


# ---------------------------------------------------------------------------- ordering, carriers
def test_bond_order_of_a_triangular_crystal_is_perfect():
    from isostatic.observables.angles import bond_order_profile
    from isostatic.packs.triangular import periodic_triangular_lattice

    # Rows horizontal: bonds at 90 (in-row) and 30 degrees (folded) from the vertical.
    crystal = periodic_triangular_lattice(6, 8)
    prof = bond_order_profile(crystal, 3, window=1.0)
    assert np.allclose(prof.near_fraction, 1.0)
    assert np.allclose(prof.psi6, 1.0)
    assert prof.near_uniform == pytest.approx(3 * 1.0 / 90)
    # The diagonal lattice (bonds at 45 degrees) has none near 30/90, and bonds at 45 + 90 m give
    # exp(6 i t) = -i, +i alternately: opposite pairs cancel, psi6 = 0 for every bead (floor
    # contacts are left out, so bottom beads keep their two upward bonds, a cancelling pair).
    diag = bond_order_profile(lattice("diagonal", rows=6, columns=4), 2)
    assert np.allclose(diag.near_fraction, 0.0)
    assert np.allclose(diag.psi6, 0.0, atol=1e-12)


def _downward_closure(net, bead):
    """Beads below ``bead`` through support chains of a sequential pack (contacts 2t, 2t+1 are
    (support, bead t)), including ``bead`` itself; floor beads are left out."""
    supports = {}
    for c in range(0, net.n_contacts, 2):
        supports[int(net.contacts[c, 1])] = (int(net.contacts[c, 0]), int(net.contacts[c + 1, 0]))
    seen, stack = set(), [bead]
    while stack:
        b = stack.pop()
        if b in seen or net.fixed[b]:
            continue
        seen.add(b)
        stack.extend(supports[b])
    return seen


def test_force_carrying_fractions_follow_the_support_tree():
    from isostatic.mechanics.solvers import ForceSolver
    from isostatic.observables.angles import force_carrying_fractions
    from isostatic.packs.sequential import sequential

    net = sequential(200, 10.0, 2.0, seed=4)
    big = large_beads(net)
    free = ~net.fixed
    solver = ForceSolver(net)
    top = int(np.argmax(np.where(free, net.positions[:, 1], -np.inf)))
    load = np.zeros((net.n_beads, 2))
    load[top, 1] = -1.0
    forces = solver.solve(load).forces
    # A downward point force in a sequential pack reaches exactly the beads of its support
    # tree (M is block triangular in deposition order); generic packs have no exact zeros there.
    tree = _downward_closure(net, top)
    carried = np.zeros(net.n_beads, dtype=bool)
    carried[sorted(tree)] = True
    expect_large = carried[big & free].mean()
    expect_small = carried[~big & free].mean()
    got_large, got_small = force_carrying_fractions(net, forces)
    assert got_large == pytest.approx(expect_large)
    assert got_small == pytest.approx(expect_small)
    stacked = force_carrying_fractions(net, np.stack([forces, forces]))
    assert stacked[0].shape == (2,) and stacked[0][1] == pytest.approx(expect_large)
    with pytest.raises(ValueError, match="contacts per load"):
        force_carrying_fractions(net, forces[:-1])
