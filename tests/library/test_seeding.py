"""Seeds: derived generators are reproducible, distinct per identity and independent of order."""

from __future__ import annotations

import numpy as np
import pytest

from isostatic.seeding import as_generator, derive_rng, derive_seed_sequence, identity_entropy


def test_same_identity_same_stream_and_order_independent():
    a = [derive_rng(2012, "jammed", {"alpha": 1.4, "n": 64}, k).random(4) for k in range(5)]
    b = [
        derive_rng(2012, "jammed", {"n": 64, "alpha": 1.4}, k).random(4) for k in reversed(range(5))
    ]
    for x, y in zip(a, reversed(b), strict=True):
        np.testing.assert_array_equal(x, y)  # dict key order and call order do not matter


def test_different_identities_give_different_streams():
    draws = {derive_rng(2012, "sequential", 1.4, k).integers(0, 2**62) for k in range(200)}
    assert len(draws) == 200
    assert derive_rng(1, "x").random() != derive_rng(2, "x").random()


def test_entropy_is_stable_across_sessions():
    # A pinned value: the entropy must not depend on Python's hash seed or the platform. The
    # literal is SHA-256 of the canonical JSON '["lattice",0.2,3]' cut into little-endian
    # 32-bit words (recomputed below with hashlib, independently of the module).
    import hashlib
    import subprocess
    import sys

    pinned = [2723555124, 2003602737, 378959170, 2713644522]
    assert identity_entropy("lattice", 0.2, 3)[:4] == pinned
    digest = hashlib.sha256(b'["lattice",0.2,3]').digest()
    assert [int.from_bytes(digest[k : k + 4], "little") for k in range(0, 16, 4)] == pinned
    seq = derive_seed_sequence(2012, "lattice", 0.2, 3)
    assert seq.entropy[0] == 2012 and len(seq.entropy) == 9
    assert list(seq.entropy[1:5]) == pinned
    # Another interpreter with a fixed string-hash seed (this one's is random) derives the same
    # words.
    code = (
        "from isostatic.seeding import identity_entropy; "
        "print(identity_entropy('lattice', 0.2, 3)[:4])"
    )
    for hash_seed in ("12345",):
        out = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            check=True,
            env={"PYTHONHASHSEED": hash_seed, "PATH": "/usr/bin:/bin"},
            timeout=120,
        ).stdout
        assert out.strip() == str(pinned)


@pytest.mark.parametrize("bad", [None, -1, 1.5, "7", True])
def test_as_generator_refuses_non_reproducible_seeds(bad):
    with pytest.raises(ValueError, match="seed"):
        as_generator(bad)


def test_as_generator_accepts_int_sequence_and_generator():
    g = np.random.default_rng(3)
    assert as_generator(g) is g
    np.testing.assert_array_equal(
        as_generator(5).random(3), as_generator(np.random.SeedSequence(5)).random(3)
    )
