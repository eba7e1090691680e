"""Shared fixtures: the paper's 3-bead network, a cached small jammed pack, a tiny config."""

from __future__ import annotations

import copy

import pytest

from networks import three_bead_network


@pytest.fixture
def three_bead():
    """The paper's Fig. SampleComputation network (``networks.three_bead_network``)."""
    return three_bead_network()


@pytest.fixture(scope="session")
def small_jammed_pack():
    """One isostatic jammed pack of 64 beads (alpha 1.4, seed 1), built once per session."""
    from isostatic.packs.jammed import jammed

    pack = jammed(64, 1.4, seed=1)
    assert pack.info["status"] == "isostatic"
    return pack


#: The smallest sweep that exercises every family (ensemble sizes set by the factory).
_TINY = {
    "seed": 11,
    "sweep": {
        "sequential": {"bidisperse_alpha": [1.4], "n_beads": [80]},
        "lattice": {"kind": ["diagonal"], "beta": [0.2], "n_beads": [100]},
        "isotropic": {"alpha": [1.4], "n_beads": [32]},
    },
}


@pytest.fixture
def tiny_config():
    """Factory of small validated configs: ``tiny_config(packs=3, forcings=4, **sections)``."""
    from isostatic.workflow.config import validate_config

    def make(packs: int = 3, forcings: int = 4, **sections) -> dict:
        raw = copy.deepcopy(_TINY)
        raw["ensemble"] = {
            "packs": dict.fromkeys(("sequential", "lattice", "isotropic"), packs),
            "forcings_per_pack": dict.fromkeys(("sequential", "lattice", "isotropic"), forcings),
        }
        raw.update(sections)
        return validate_config(raw)

    return make
