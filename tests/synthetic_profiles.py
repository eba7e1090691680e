"""Synthetic light-cone responses with a known cone, shared by the experiment and job tests."""

from __future__ import annotations

import math

import numpy as np

DEPTH = 5.0
X0 = DEPTH * math.tan(math.radians(30.0))  # true light cone: phi = 30 degrees


def synthetic_profiles(n_packs, per_pack, *, row_noise, pack_shift, seed):
    """G_y profiles (R, nbins, 2) with two Gaussian peaks at +-(X0 + shift) (negative: a
    compressive response), a per-pack peak shift of std ``pack_shift`` and additive per-row
    noise of std ``row_noise``; returns (profiles, bin_centres, pack_index)."""
    rng = np.random.default_rng(seed)
    x = np.arange(-12.0, 12.0 + 1e-9, 0.25)
    rows, packs = [], []
    for p in range(n_packs):
        s = X0 + pack_shift * rng.standard_normal()
        for _ in range(per_pack):
            g = -(np.exp(-((x - s) ** 2) / 2) + np.exp(-((x + s) ** 2) / 2))
            g = g + row_noise * rng.standard_normal(x.size)
            rows.append(np.stack([np.zeros_like(g), g], axis=1))
            packs.append(p)
    return np.array(rows), x, np.array(packs)
