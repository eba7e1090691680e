"""Reduced, fast versions of the physics that only ``slow`` tests covered (issue 17).

* The jamming protocol (O'Hern et al. 2003; paper Sec. V): 5 packs of N = 64, bidisperse 1.4:
  packing fraction at jamming in [0.80, 0.86] (0.84 for large N; small periodic packs scatter by
  about 0.01), fewer than 15 % rattlers, exactly n = 2N' contacts, every contact an overlapping
  pair, and a contact-angle distribution with the isotropic mean of 45 degrees.
* The bulk modulus decreasing with N (paper Fig. ModulusDecay: K ~ N^-0.21) between N = 32 and
  128 on four packs each.
* One row of the paper's Table AnglesVsPeakPositions at reduced size: the vertical-strut kagome
  lattice (beta = 0.2; paper <theta> = 59.8 +- 2.9, phi = 60 +- 3), and the bidisperse 1.4
  sequential packs with a wide band (paper 43.4 +- 0.6 and 40 +- 3).

Bands are fixed numbers stated with their origin, never scaled by an error the code reports.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.network import ContactNetwork, minimum_image
from isostatic.observables.light_cone import light_cone_angle
from isostatic.observables.moduli import effective_moduli
from isostatic.observables.realisations import common_x_range, pack_responses
from isostatic.packs.jammed import jammed
from isostatic.packs.lattices import lattice
from isostatic.packs.sequential import sequential
from isostatic.seeding import derive_rng, derive_seed_sequence

SEED = 2012


def _folded_angles_deg(net: ContactNetwork, keep: np.ndarray | None = None) -> np.ndarray:
    """Folded angle of each contact's line of centres with the vertical, from positions."""
    c = net.contacts if keep is None else net.contacts[keep]
    d = minimum_image(net.positions[c[:, 1]] - net.positions[c[:, 0]], net.box, net.periodic)
    return np.degrees(np.arccos(np.abs(d[:, 1]) / np.linalg.norm(d, axis=1)))


# ------------------------------------------------------------------------------ jamming
def test_jamming_protocol_on_five_packs_of_64():
    n = 64
    nets = [jammed(n, 1.4, seed=derive_seed_sequence(SEED, "physics_fast", n, k)) for k in range(5)]
    angles = []
    for net in nets:
        info = net.info
        assert info["status"] == "isostatic", info.get("reason")
        # Rattlers are removed: N' = N - rattlers beads remain, with exactly 2N' contacts.
        assert net.n_beads + info["rattlers"] == n
        assert info["rattlers"] < 0.15 * n
        assert net.n_contacts == 2 * net.n_beads
        assert net.coordination().min() >= 3
        # Contacts are the overlapping pairs (minimum image) and only those.
        i, j = np.triu_indices(net.n_beads, k=1)
        d = minimum_image(net.positions[j] - net.positions[i], net.box, net.periodic)
        overlap = np.linalg.norm(d, axis=1) < net.radii[i] + net.radii[j]
        assert {(int(a), int(b)) for a, b in zip(i[overlap], j[overlap], strict=True)} == {
            tuple(sorted(map(int, c))) for c in net.contacts
        }
        # The backbone packing fraction from the stored beads and box.
        area = net.box[0] * net.box[1]
        assert info["phi_backbone"] == pytest.approx(np.pi * np.sum(net.radii**2) / area, rel=1e-9)
        assert 0.80 <= info["phi"] <= 0.86
        assert info["phi_backbone"] < info["phi"]
        angles.append(_folded_angles_deg(net))
    a = np.concatenate(angles)
    # Isotropic packs: the folded angle is uniform on [0, 90] deg, mean 45, standard deviation
    # 90 / sqrt(12) = 26 deg; over ~620 contacts the mean is good to 1.0 deg (1 sigma).
    assert a.size > 600
    assert abs(a.mean() - 45.0) < 4.0
    assert abs(a.std() - 90.0 / math.sqrt(12.0)) < 3.0


# ------------------------------------------------------------------------------ moduli
def test_moduli_decrease_from_32_to_128_beads():
    means = {}
    for n in (32, 128):
        rows, tried = [], 0
        # A pack may give up at the contact-count target (about half did at N = 32 before
        # restarts drew fresh states; none of these 16 does now): keep trying.
        while len(rows) < 8:
            assert tried < 12, f"fewer than 8 isostatic packs of N={n} in {tried} tries"
            net = jammed(n, 1.4, seed=derive_seed_sequence(SEED, "moduli_fast", n, tried))
            tried += 1
            if net.info["status"] != "isostatic":
                continue
            m = effective_moduli(net)
            assert m.status == "ok", m.reason
            assert np.all(m.residual < 1e-9)
            assert m.K > 0 and m.G_shear > 0
            rows.append(m.K)
        means[n] = float(np.mean(rows))
    # Paper: K ~ N^-0.21, a ratio of 0.75 over a factor 4 in N; at these sizes the ratio is
    # about 0.5-0.65 and eight packs give K to ~15 % (1 sigma) per size (K of single N = 32
    # packs spans 0.16-0.58; four packs gave a ratio of 0.85). G (paper N^-0.85) scatters
    # from pack to pack by more than its mean at N = 32, so a few packs cannot order it.
    assert means[128] < 0.85 * means[32]


# ------------------------------------------------------------------------------ angle table
def _responses(nets, depth, forcings, tag):
    settings = ResponseSettings(
        depth=depth, bin_width=0.5, strip_height=1.0, forcings=forcings, rule="surface",
        surface_band=2.0, floor_margin=1.0,
    )  # fmt: skip
    x_range = common_x_range(nets, settings.bin_width)
    rows = []
    for k, net in enumerate(nets):
        beads = choose_forcings(
            forcing_candidates(net, settings), forcings, derive_rng(SEED, tag, k)
        )
        pr = pack_responses(net, beads, settings, x_range, k)
        ok = np.array([s == "ok" for s in pr.status])
        rows.append(pr.profiles[ok])
    x = 0.5 * (pr.bin_edges[1:] + pr.bin_edges[:-1])
    return np.concatenate(rows), x


def test_kagome_vertical_row_at_reduced_size():
    # 4 lattices of 600 beads x 20 forcings (the paper: 2340 beads).
    nets = [lattice("kagome_vertical", 600, 0.2, seed=derive_seed_sequence(SEED, "kv", k))
            for k in range(4)]  # fmt: skip
    theta = []
    for net in nets:
        a = _folded_angles_deg(net, ~net.fixed[net.contacts].any(axis=1))
        # The strut families at +-30 deg from the horizontal (60 deg from the vertical); the
        # vertical struts (near 0) are left out, as in the table's bond window.
        theta.append(a[(a > 15.0) & (a < 75.0)].mean())
    # Position noise beta = 0.2 scatters each bond by a few degrees; the mean over ~700 bonds
    # per lattice sits within 3 deg of 60 (paper 59.8 +- 2.9).
    assert abs(np.mean(theta) - 60.0) < 3.0
    profiles, x = _responses(nets, 5.0, 20, "kv_forcing")
    assert profiles.shape[0] >= 70
    # The central peak of forcings on the vertical struts is excluded, as in the table.
    cone = light_cone_angle(profiles[:, :, 1], x, 5.0, n_bootstrap=0, central_window=0.3)
    assert cone.status == "two_peaks"
    # Band: the paper's 60 +- 3 widened by the spread of phi over independent 80-realisation
    # ensembles of this size (about 2 deg); it excludes 45 (isotropic) and 30 (the other kagome).
    assert 54.0 < cone.phi < 66.0


def test_sequential_bidisperse_row_at_reduced_size():
    # 6 packs of N = 200 x 20 forcings (the paper: 512 beads, 10^3 realisations).
    nets = [
        sequential(200, math.sqrt(200), 1.4, seed=derive_seed_sequence(SEED, "seq_row", k))
        for k in range(6)
    ]
    theta = []
    for net in nets:
        keep = ~net.fixed[net.contacts].any(axis=1)
        c = net.contacts[keep]
        d = minimum_image(net.positions[c[:, 1]] - net.positions[c[:, 0]], net.box, net.periodic)
        a = np.degrees(np.arccos(np.abs(d[:, 1]) / np.linalg.norm(d, axis=1)))
        large = net.radii > 0.5 * (net.radii[~net.fixed].min() + net.radii[~net.fixed].max())
        down = np.concatenate([large[c[:, 0]] & (d[:, 1] < 0), large[c[:, 1]] & (d[:, 1] > 0)])
        theta.append(np.concatenate([a, a])[down].mean())
    # Paper 43.4 +- 0.6; these small packs from above give ~41 (pack-to-pack spread ~1 deg).
    assert 38.0 < np.mean(theta) < 46.0
    profiles, x = _responses(nets, 5.0, 20, "seq_forcing")
    assert profiles.shape[0] >= 100
    cone = light_cone_angle(profiles[:, :, 1], x, 5.0, n_bootstrap=0)
    # Two light cones (an elastic medium would give one central peak), at the paper's angle
    # within its +-3 plus the ~5 deg spread of 120-realisation ensembles at this size.
    assert cone.status == "two_peaks"
    assert 30.0 < cone.phi < 50.0
    # The paper's point: the light cone follows the contact angles.
    assert abs(cone.phi - np.mean(theta)) < 10.0
