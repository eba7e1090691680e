"""One real build per family at tiny N through the build job's task (issue 17, "Real builders").

The ensemble tests in ``test_ensemble.py`` replace every family adapter with a toy builder; here
:func:`isostatic.experiments.ensemble.build_pack` runs the registered builder of each family
(sequential N = 40, lattice N = 60, isotropic N = 32), the pack is written to an ensemble store
and read back, and its counting is checked independently of the builder's own bookkeeping:

* sequential packs and lattices are isostatic with a floor: the contact matrix M is square
  (``2 N_free = n``) and of full rank, so ``dim null M = 0``
  (:func:`isostatic.mechanics.rank.null_space_dimension`, and a dense numpy rank beside it);
* a jammed periodic pack has ``n = 2 N'`` contacts among its ``N'`` non-rattlers, the two uniform
  translations as its only floppy modes, hence ``dim null M = 2``, and its contacts are exactly
  the overlapping pairs of the stored positions and radii.
"""

from __future__ import annotations

import numpy as np
import pytest

from isostatic.experiments.ensemble import build_pack, builder_for
from isostatic.mechanics.matrices import contact_matrix
from isostatic.mechanics.rank import floppy_mode_count, null_space_dimension
from isostatic.network import ContactNetwork, minimum_image
from isostatic.workflow.config import point_by_id, validate_config
from isostatic.workflow.stores import read_ensemble, write_ensemble

SEED = 2012
CONFIG = validate_config(
    {
        "seed": SEED,
        "sweep": {
            "sequential": {"bidisperse_alpha": [1.4], "n_beads": [40]},
            "lattice": {"kind": ["diagonal"], "beta": [0.2], "n_beads": [60]},
            "isotropic": {"alpha": [1.4], "n_beads": [32]},
        },
    }
)
POINTS = {
    "sequential": "sequential/bidisperse_alpha1.4_N40",
    "lattice": "lattice/diagonal_beta0.2_N60",
    "isotropic": "isotropic/alpha1.4_N32",
}


def _gaps(net: ContactNetwork, pairs: np.ndarray) -> np.ndarray:
    """Surface gaps |r_j - r_i| - (a_i + a_j) of bead pairs, minimum image (mean diameters)."""
    d = minimum_image(
        net.positions[pairs[:, 1]] - net.positions[pairs[:, 0]], net.box, net.periodic
    )
    return np.linalg.norm(d, axis=1) - net.radii[pairs].sum(axis=1)


def _all_pairs(n: int) -> np.ndarray:
    i, j = np.triu_indices(n, k=1)
    return np.stack([i, j], axis=1)


def _round_trip(tmp_path, family: str, net: ContactNetwork) -> ContactNetwork:
    point = point_by_id(CONFIG, POINTS[family])
    store = tmp_path / f"{family}.zarr"
    write_ensemble(
        store,
        [net],
        attrs={"family": family, "parameters": point.parameters, "config_seed": SEED},
    )
    (back,) = read_ensemble(store)
    # Bit-exact: the store holds float64 and int64 as they are.
    assert back.positions.tobytes() == net.positions.tobytes()
    assert back.radii.tobytes() == net.radii.tobytes()
    assert np.array_equal(back.contacts, net.contacts)
    assert np.array_equal(back.fixed, net.fixed)
    assert np.array_equal(back.end_active, net.end_active)
    assert back.box == net.box and back.periodic == net.periodic
    return back


def _build(family: str):
    point = point_by_id(CONFIG, POINTS[family])
    outcome = build_pack(builder_for(family), family, point.parameters, SEED, 0)
    assert outcome.ok, (outcome.status, outcome.reason)
    assert outcome.network is not None
    return point, outcome.network


@pytest.mark.parametrize("family", ["sequential", "lattice"])
def test_real_floor_pack_is_square_and_full_rank(tmp_path, family):
    point, built = _build(family)
    net = _round_trip(tmp_path, family, built)
    n_free = int(np.count_nonzero(~net.fixed))
    m = contact_matrix(net)
    # Isostatic with a floor: as many contacts as free degrees of freedom, M invertible.
    assert m.shape == (2 * n_free, net.n_contacts)
    assert net.n_contacts == 2 * n_free
    assert null_space_dimension(net) == 0
    assert np.linalg.matrix_rank(m.toarray()) == 2 * n_free  # dense SVD, independent of rank.py
    if family == "sequential":
        # Sequential deposition: every bead rests on (exactly touches) its supports, the
        # requested number of free beads is placed, and no two beads overlap.
        assert n_free == point.parameters["n_beads"]
        assert np.max(np.abs(_gaps(net, net.contacts))) < 1e-9
        assert _gaps(net, _all_pairs(net.n_beads)).min() > -1e-9
    else:
        assert n_free == point.parameters["n_beads"]


def test_real_jammed_pack_has_2n_contacts_and_only_translations_floppy(tmp_path):
    point, built = _build("isotropic")
    net = _round_trip(tmp_path, "isotropic", built)
    n_prime = net.n_beads  # the builder removes rattlers
    assert net.info["rattlers"] + n_prime == point.parameters["n_beads"]
    assert not net.fixed.any() and net.periodic == (True, True)
    assert net.n_contacts == 2 * n_prime  # the paper's n = 2N'
    assert floppy_mode_count(net) == 2  # the two uniform translations of the periodic pack
    assert null_space_dimension(net) == 2  # so rank M = 2N' - 2: two states of self-stress
    assert np.linalg.matrix_rank(contact_matrix(net).toarray()) == 2 * n_prime - 2
    # Soft-sphere contacts are the overlapping pairs, and only those.
    contact_set = {tuple(sorted(map(int, c))) for c in net.contacts}
    pairs = _all_pairs(n_prime)
    overlapping = {tuple(map(int, p)) for p in pairs[_gaps(net, pairs) < 0.0]}
    assert overlapping == contact_set
    # Every non-rattler holds at least 3 contacts (2-D mechanical stability).
    degree = np.bincount(net.contacts.ravel(), minlength=n_prime)
    assert degree.min() >= 3


def test_matrix_bookkeeping_on_a_real_pack_with_empty_rows_and_columns():
    """bead_rows, contact_matrix and applied_vector on the real sequential pack extended by an
    isolated free bead (two empty rows of M, last) and a contact between two floor beads (an
    empty column, last): M keeps its full shape (2 N_free, n)."""
    from isostatic.errors import InvalidArgumentError, NetworkValidationError
    from isostatic.mechanics.matrices import applied_vector, bead_rows

    _, net = _build("sequential")
    floor = np.flatnonzero(net.fixed)[:2]
    far = net.positions[:, 1].max() + 10.0
    extended = ContactNetwork(
        positions=np.vstack([net.positions, [[0.5 * net.box[0], far]]]),
        radii=np.append(net.radii, 0.5),
        contacts=np.vstack([net.contacts, floor[None]]),
        box=net.box,
        periodic=net.periodic,
        fixed=np.append(net.fixed, False),
    )
    rows = bead_rows(extended)
    free = np.flatnonzero(~extended.fixed)
    assert rows.dtype == np.int64
    assert np.all(rows[extended.fixed] == -1)  # the documented sentinel, exactly
    np.testing.assert_array_equal(rows[free], 2 * np.arange(free.size))
    m = contact_matrix(extended)
    assert m.shape == (2 * free.size, extended.n_contacts)
    assert m[-2:].nnz == 0 and m[:, -1].nnz == 0
    np.testing.assert_array_equal(m[:, :-1].toarray()[:-2], contact_matrix(net).toarray())
    # Loads: (N, 2) -> (2 N_free,), (k, N, 2) -> (2 N_free, k); a force on a fixed bead has no
    # row to go to and is refused (it used to be dropped silently: issue 28.7).
    load = np.zeros((extended.n_beads, 2))
    load[free[0]] = (0.25, -1.0)
    b = applied_vector(extended, load)
    assert b.shape == (2 * free.size,) and b[0] == 0.25 and b[1] == -1.0
    assert np.count_nonzero(b) == 2
    assert applied_vector(extended, np.stack([load, 2 * load])).shape == (2 * free.size, 2)
    load[floor[0]] = (5.0, 5.0)
    with pytest.raises(InvalidArgumentError, match=f"fixed bead\\(s\\) {floor[0]}"):
        applied_vector(extended, load)
    for bad in (np.zeros((2, extended.n_beads + 1, 2)), np.zeros((extended.n_beads, 3))):
        with pytest.raises(NetworkValidationError, match="shape"):
            applied_vector(extended, bad)
