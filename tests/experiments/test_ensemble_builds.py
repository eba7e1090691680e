"""One pack of a sweep point and the ensemble's failure bookkeeping
(isostatic.experiments.ensemble), in memory with the real builders at tiny N and toy builders."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from isostatic.errors import ConvergenceError
from isostatic.experiments.ensemble import (
    EnsembleBuild,
    build_pack,
    builder_for,
    check_build_request,
    default_width,
    failed_outcome,
    pack_seed_sequence,
)
from isostatic.packs.sequential import minimum_width
from isostatic.seeding import derive_seed_sequence

POINT = SimpleNamespace(family="lattice", parameters={"kind": "diagonal", "beta": 0.2,
                        "n_beads": 60}, id="lattice/diagonal_beta0.2_N60")  # fmt: skip


def gives_up(parameters, seed):
    raise ConvergenceError("gave up (test)")


def not_a_network(parameters, seed):
    return "a pack"


def broken(parameters, seed):
    raise KeyError("a bug, not an outcome")


def test_a_real_pack_is_built_from_its_seed_alone():
    a = build_pack(builder_for("lattice"), "lattice", POINT.parameters, 2012, 3)
    b = build_pack(builder_for("lattice"), "lattice", POINT.parameters, 2012, 3)
    ss = derive_seed_sequence(2012, "lattice", dict(POINT.parameters), 3)
    assert a.ok and a.status == "ok" and a.reason == "" and a.seconds > 0  # no status: "ok"
    assert a.entropy == tuple(int(w) for w in np.atleast_1d(ss.entropy))
    assert pack_seed_sequence(2012, "lattice", POINT.parameters, 3).entropy == ss.entropy
    assert a.network.positions.tobytes() == b.network.positions.tobytes()
    # A lattice with a floor is isostatic: 2 N_free = n contacts.
    assert 2 * int((~a.network.fixed).sum()) == a.network.n_contacts
    c = build_pack(builder_for("lattice"), "lattice", POINT.parameters, 2012, 4)
    assert c.network.positions.tobytes() != a.network.positions.tobytes()


def test_builder_failures_are_outcomes_and_bugs_propagate():
    raised = build_pack(gives_up, "toy", {}, 1, 0)
    assert not raised.ok and raised.status == "error" and raised.network is None
    assert raised.reason == "ConvergenceError: gave up (test)"
    wrong = build_pack(not_a_network, "toy", {}, 1, 1)
    assert wrong.status == "error" and "not a ContactNetwork" in wrong.reason
    with pytest.raises(KeyError):
        build_pack(broken, "toy", {}, 1, 2)
    lost = failed_outcome(1, "toy", {}, 5, RuntimeError("worker died"))
    assert lost.pack_index == 5 and lost.reason == "RuntimeError: worker died" and not lost.ok
    assert lost.entropy == build_pack(gives_up, "toy", {}, 1, 5).entropy
    with pytest.raises(ValueError, match="family = 'toy'"):
        builder_for("toy")


def test_ensemble_bookkeeping_counts_failures_in_pack_order():
    ok = build_pack(builder_for("lattice"), "lattice", POINT.parameters, 7, 0)
    bad = build_pack(gives_up, "lattice", POINT.parameters, 7, 1)
    flagged = build_pack(
        lambda p, s: ok.network.replace(info={"status": "gave_up", "reason": "stuck"}),
        "lattice", POINT.parameters, 7, 2,
    )  # fmt: skip
    build = EnsembleBuild(POINT, 7, (ok, bad, flagged), 1.23456)
    assert [o.pack_index for o in build.failures] == [1, 2]
    assert flagged.status == "gave_up" and flagged.reason == "stuck" and not flagged.ok
    assert build.networks == [ok.network] and build.failure_rate == pytest.approx(2 / 3)
    assert build.failure_message(0.7) is None and build.failure_message(None) is None
    message = build.failure_message(0.5)
    assert message.startswith(f"{POINT.id}: 2 of 3 packs failed (rate 0.667 > ")
    assert "stuck" in message and "ConvergenceError" in message
    scalars = build.scalars()
    assert scalars["pack_index"].tolist() == [0]
    assert scalars["seed_entropy"].dtype == np.uint64
    assert tuple(int(w) for w in scalars["seed_entropy"][0]) == ok.entropy
    attrs = build.attrs()
    assert attrs["builder"] == "isostatic.packs.lattices.lattice" and attrs["n_failed"] == 2
    assert attrs["failures"][1] == {"pack_index": 2, "status": "gave_up", "reason": "stuck"}
    assert attrs["build_seconds"] == 1.235
    assert EnsembleBuild(POINT, 7, (), 0.0).failure_rate == 0.0


@pytest.mark.parametrize(
    ("args", "name"),
    [((0, 1, 1, None), "n_packs"), ((2, -1, 1, None), "seed"), ((2, 1, 0, None), "threads"),
     ((True, 1, 1, None), "n_packs"), ((2, 1, 1, 1.5), "max_failure_rate")],
)  # fmt: skip
def test_bad_build_requests_are_refused(args, name):
    with pytest.raises(ValueError, match=name):
        check_build_request(*args)


def test_default_width_is_square_unless_the_builder_needs_more():
    # sqrt(N) diameters for a large pack; the builder's minimum width for a small one.
    assert default_width(400, 1.4) == 20.0 > minimum_width(1.4)
    assert default_width(16, 3.0) == float(minimum_width(3.0)) > math.sqrt(16)
