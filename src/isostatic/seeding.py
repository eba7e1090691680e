"""Reproducible random generators derived from a config seed and an item's identity.

Every random draw in the package comes from a generator made here, so that the same config gives
the same bytes whatever the number of workers or the order of tasks.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

import numpy as np

from isostatic.errors import InvalidArgumentError

__all__ = ["as_generator", "derive_rng", "derive_seed_sequence", "identity_entropy"]


def identity_entropy(*identity: Any) -> list[int]:
    """Stable 32-bit words from an identity (family name, parameters, pack index, ...).

    The identity is serialised as canonical JSON (sorted keys, floats by ``repr``), hashed with
    SHA-256 and cut into eight 32-bit words, so that it does not depend on Python's hash seed.
    """
    text = json.dumps(identity, sort_keys=True, default=repr, separators=(",", ":"))
    digest = hashlib.sha256(text.encode()).digest()
    return [int.from_bytes(digest[k : k + 4], "little") for k in range(0, 32, 4)]


def derive_seed_sequence(seed: int, *identity: Any) -> np.random.SeedSequence:
    """A SeedSequence from the config seed and an identity tuple."""
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidArgumentError(f"seed must be a non-negative integer; got {seed!r}")
    return np.random.SeedSequence([int(seed), *identity_entropy(*identity)])


def derive_rng(seed: int, *identity: Any) -> np.random.Generator:
    """A PCG64 generator for one item (e.g. ``derive_rng(2012, "jammed", 1.4, 256, pack)``)."""
    return np.random.Generator(np.random.PCG64(derive_seed_sequence(seed, *identity)))


def as_generator(seed: int | np.random.SeedSequence | np.random.Generator) -> np.random.Generator:
    """A Generator from an int seed, a SeedSequence or a Generator (returned as is).

    Builders accept any of these as ``seed``; ``None`` is refused because it is not reproducible.
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, np.random.SeedSequence):
        return np.random.Generator(np.random.PCG64(seed))
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0:
        return np.random.Generator(np.random.PCG64(int(seed)))
    raise InvalidArgumentError(
        f"seed must be a non-negative int, a numpy SeedSequence or a Generator; got {seed!r}"
    )
