"""Two correction steps of the corrected semi-normal equations (``normal``, ``deflated``).

Measured on a closed-line kagome lattice of the paper's size (N = 2,340, beta = 0.2, seed 6):
one floppy mode, kappa(M) ~ 1.4e7. With one correction step a consistent load came back with a
backward error of 1.6e-12 (refused); with two, 7e-16. The default sweep lost a whole pack of
cluster loads to the one-step rounding (backward errors 1.7-2.9e-13 against the bound 1e-13).
"""

from __future__ import annotations

import numpy as np
import pytest

import isostatic.mechanics.solvers as solvers_module
from isostatic.errors import ForceBalanceError
from isostatic.mechanics.solvers import ForceSolver
from isostatic.packs import lattice


@pytest.fixture(scope="module")
def closed_line_kagome():
    net = lattice("kagome_horizontal", 2340, 0.2, 6)
    solver = ForceSolver(net)
    assert solver.method == "deflated" and solver.floppy_basis().shape[1] == 1
    assert solver.condition_estimate > 1e7
    v = solver.floppy_basis()
    rhs = np.random.default_rng(0).standard_normal((solver.matrix.shape[0], 5))
    return solver, rhs - v @ (v.T @ rhs)  # consistent loads: no floppy component


def test_two_correction_steps_reach_rounding_level_at_kappa_1e7(closed_line_kagome):
    solver, rhs = closed_line_kagome
    assert solvers_module.CORRECTION_STEPS == 2
    sol = solver.solve_rhs(rhs)
    assert np.max(sol.backward_error) < 1e-14
    # Independent check of force balance: M f = F to the backward error's scale.
    res = np.linalg.norm(solver.matrix_csr @ sol.forces.T - rhs, axis=0)
    assert np.all(res <= 1e-14 * (solver.norm_2 * np.linalg.norm(sol.forces, axis=1) + 1))


def test_one_correction_step_is_not_enough_there(closed_line_kagome, monkeypatch):
    solver, rhs = closed_line_kagome
    monkeypatch.setattr(solvers_module, "CORRECTION_STEPS", 1)
    with pytest.raises(ForceBalanceError, match="backward error"):
        solver.solve_rhs(rhs)
