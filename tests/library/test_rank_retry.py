"""rank_analysis(auto) on a matrix too large for the dense fallback retries the sparse iteration
with a longer budget before it gives up (a sequential pack of N = 8,192 needed it)."""

import pytest
import scipy.sparse as sp

import isostatic.mechanics.rank as rank_module
from isostatic.errors import ConvergenceError


def test_auto_retries_with_a_longer_budget(monkeypatch):
    calls = []
    real = rank_module._sparse

    def slow_to_converge(matrix, rtol, vectors, max_iterations, seed):
        calls.append(max_iterations)
        if max_iterations < 1000:
            raise ConvergenceError("did not converge (test)")
        return real(matrix, rtol, vectors, max_iterations, seed)

    monkeypatch.setattr(rank_module, "_sparse", slow_to_converge)
    # m + n = 8,201 > the dense fallback limit; not square (a square M would take the lu method)
    big = sp.eye(4100, 4101, format="csc")
    analysis = rank_module.rank_analysis(big)
    assert calls == [200, 1000] and analysis.rank == 4100


def test_auto_still_raises_when_no_budget_converges(monkeypatch):
    def never(matrix, rtol, vectors, max_iterations, seed):
        raise ConvergenceError(f"no convergence in {max_iterations}")

    monkeypatch.setattr(rank_module, "_sparse", never)
    with pytest.raises(ConvergenceError, match="4000"):
        rank_module.rank_analysis(sp.eye(4100, 4101, format="csc"))
