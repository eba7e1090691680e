"""Moduli power-law fits in memory (experiments.moduli): per-pack records of several sizes ->
A N^-B against the requested N and against the non-rattler N, with the Poisson ratio per size.

(Named ``test_moduli_fits`` because tests/library/test_moduli.py exists and the test folders
have no ``__init__``: two test modules of one basename cannot be collected together.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic.experiments.moduli import (
    FIT_QUANTITIES,
    collect_moduli,
    fit_moduli,
    nonrattler_sizes,
    pack_moduli,
)
from isostatic.observables.moduli import effective_moduli
from isostatic.statistics import fit_power_law


def point_record(n: int, kept: list[int], scale: list[float], *, failed: int = 0) -> dict:
    """A moduli-job record: K = 3 N^-0.2, G = 2 N^-0.8, G_shear = 1.5 N^-0.5 per pack, each
    times a pack factor; nu = 0.1 + 0.01 x factor; ``failed`` extra packs with status failed."""
    packs = [
        {"pack": k, "status": "ok", "n_beads": m, "K": 3.0 * n**-0.2 * s, "G": 2.0 * n**-0.8 * s,
         "G_shear": 1.5 * n**-0.5 * s, "nu": 0.1 + 0.01 * s}
        for k, (m, s) in enumerate(zip(kept, scale, strict=True))
    ]  # fmt: skip
    packs += [{"pack": 100 + k, "status": "failed", "n_beads": n, "K": None, "G": None,
               "G_shear": None, "nu": None} for k in range(failed)]  # fmt: skip
    return {"parameters": {"n_beads": n, "alpha": 1.4}, "packs": packs}


def test_fits_recover_a_power_law_and_name_their_error_unit():
    points = [
        point_record(64, [62, 60, 61], [0.9, 1.0, 1.1], failed=1),
        point_record(128, [125, 122, 122], [0.95, 1.0, 1.05]),
        point_record(256, [250, 251, 249], [1.0, 0.98, 1.02]),
    ]
    data = collect_moduli(points)
    assert data["n_beads"].tolist() == [64] * 3 + [128] * 3 + [256] * 3  # failed pack left out
    result = fit_moduli(data, n_bootstrap=50, seed=2)
    # The pack factors average to 1 at every size: the per-size means are the exact laws.
    for key, b in zip(FIT_QUANTITIES, (0.2, 0.8, 0.5), strict=True):
        fit = result.fits[key]
        assert fit["status"] == "ok" and fit["error_unit"] == "packs"
        assert fit["B"] == pytest.approx(b, rel=1e-9)
        assert fit["B_err"] > 0 and fit["sizes"] == [64, 128, 256]
        ref = fit_power_law(data["n_beads"], data[key], n_bootstrap=50, seed=2)
        assert fit["B_err"] == pytest.approx(ref.B_err, rel=1e-12)
    # Against the non-rattler N (group means 61, 123, 250) the exponent differs.
    kept = result.fits_nonrattler["K"]
    assert kept["status"] == "ok" and kept["sizes"] == [61, 123, 250]
    assert result.mean_nonrattlers == {"64": 61.0, "128": 123.0, "256": 250.0}
    nu64 = result.poisson_ratio[0]
    assert nu64["n_beads"] == 64 and nu64["count"] == 3
    assert nu64["mean"] == pytest.approx(0.11)
    assert nu64["sem"] == pytest.approx(np.std([0.109, 0.11, 0.111], ddof=1) / math.sqrt(3))


def test_a_single_size_fails_with_its_reason():
    data = collect_moduli([point_record(64, [62, 60], [1.0, 1.0])])
    result = fit_moduli(data, n_bootstrap=20, seed=0)
    assert result.fits["K"]["status"] == "failed"
    assert "two sizes" in result.fits["K"]["reason"]
    assert result.poisson_ratio[0]["sem"] == pytest.approx(0.0)


def test_nonrattler_sizes_and_pack_moduli(small_jammed_pack):
    req = np.array([64, 64, 128, 128, 128], dtype=float)
    kept = np.array([62, 60, 125, 122, 122], dtype=float)
    np.testing.assert_allclose(nonrattler_sizes(req, kept), [61, 61, 123, 123, 123])
    result = pack_moduli([small_jammed_pack], margin=0.1)
    assert result.n_ok + result.n_failed == 1 == len(result.records)
    direct = effective_moduli(small_jammed_pack, margin=0.1)
    assert result.records[0]["status"] == direct.status
    if direct.status == "ok":
        assert result.n_ok == 1 and result.records[0]["K"] == pytest.approx(direct.K, rel=1e-12)


def test_a_size_with_one_surviving_pack_fails_the_fit_with_its_reason():
    """Issue 28.6: no exponent with an error of 0 from a single pack."""
    import numpy as np

    from isostatic.experiments.moduli import _fit

    sizes = np.array([64, 64, 128, 256, 256])
    values = np.array([1.0, 1.1, 0.7, 0.5, 0.52])
    record = _fit(sizes, values, n_bootstrap=50, seed=1)
    assert record["status"] == "failed"
    assert "128" in record["reason"]
    ok = _fit(np.array([64, 64, 128, 128]), np.array([1.0, 1.1, 0.7, 0.72]), 50, 1)
    assert ok["status"] == "ok" and ok["B_err"] > 0 and ok["error_unit"] == "packs"
