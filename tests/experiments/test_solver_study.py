"""The solver speed/accuracy study (isostatic.experiments.solver_study) records every method
honestly, failures included; its JSON form (isostatic.workflow.jobs.solver_study) keeps them."""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from isostatic.experiments.solver_study import compare_solvers, reference_forces
from isostatic.plotting.speed_accuracy import plot_solver_comparison
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jobs.solver_study import records_to_json
from networks import henneberg, hyperstatic


def test_compare_solvers_records_all_methods_and_direct_methods_are_exact(tmp_path):
    nets = {"iso": henneberg(80, seed=1), "hyper": hyperstatic(henneberg(80, seed=2), 15, seed=3)}
    records, refs = compare_solvers(nets, n_loads=4, repeats=1, iterative_tolerances=(1e-6, 1e-12))
    assert refs == {"iso": "dense SVD", "hyper": "dense SVD"}
    by = {(r.label, r.method, r.tolerance): r for r in records}
    assert ("iso", "lu", None) in by and ("hyper", "lu", None) not in by  # lu needs square M
    for label in nets:
        for method in ("auto", "normal", "deflated", "dense"):
            r = by[(label, method, None)]
            assert r.status == "ok" and r.error < 1e-12 and r.residual < 1e-12, (label, method)
        # A loose iterative tolerance is visibly less accurate than a tight one.
        assert by[(label, "lsqr", 1e-6)].error > by[(label, "lsqr", 1e-12)].error
    assert by[("iso", "lu", None)].is_auto_choice and by[("hyper", "normal", None)].is_auto_choice
    axes = plot_solver_comparison(records)
    # One point per successful record in each of the two time-per-rhs panels.
    n_ok = sum(r.status == "ok" for r in records)
    assert [len(ax.collections) for ax in axes[:2]] == [n_ok, n_ok]
    out = save_figure(axes[0].figure, tmp_path / "chart.png")
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_extended_precision_reference_matches_dense():
    net = henneberg(300, seed=4)
    rhs = np.zeros((2 * net.free_beads().size, 2))
    rhs[-1, 0] = -1.0
    rhs[-3, 1] = 1.0
    dense, name_dense = reference_forces(net, rhs, dense_limit=10_000)
    refined, name_refined = reference_forces(net, rhs, dense_limit=0)
    assert name_dense == "dense SVD" and "extended-precision" in name_refined
    np.testing.assert_allclose(refined, dense, rtol=0, atol=1e-12 * np.abs(dense).max())


def test_rank_comparison_records_a_sparse_count_that_did_not_converge(monkeypatch, tmp_path):
    # The default sweep of 2026-12-15 (f860c7d) stopped here: one pack's subspace iteration
    # ended at residual 2.99e-10 > tolerance 2.35e-10. The study must record it, not crash.
    import isostatic.mechanics.rank as rank
    from isostatic.errors import ConvergenceError
    from isostatic.experiments.solver_study import compare_rank_methods
    from isostatic.plotting.speed_accuracy import plot_rank_comparison

    real = rank.rank_analysis
    nets = {"good": henneberg(60, seed=5), "bad": hyperstatic(henneberg(80, seed=6), 5, seed=7)}
    bad_rows = 2 * nets["bad"].free_beads().size

    def flaky(matrix, method="auto", **kw):
        if method == "sparse" and matrix.shape[0] == bad_rows:
            raise ConvergenceError("sparse rank: subspace iteration did not converge (test)")
        return real(matrix, method=method, **kw)

    monkeypatch.setattr(rank, "rank_analysis", flaky)
    by = {r.label: r for r in compare_rank_methods(nets)}
    assert by["good"].sparse_status == "ok" and by["good"].agree
    assert by["good"].sparse_null_space_dimension == by["good"].dense_null_space_dimension
    bad = by["bad"]
    assert bad.sparse_status.startswith("ConvergenceError") and not bad.agree
    assert bad.sparse_null_space_dimension == -1 and bad.dense_null_space_dimension >= 0
    ax = plot_rank_comparison(list(by.values()))
    assert [t.get_text() for t in ax.texts] == ["sparse did not converge"]


def test_a_floppy_network_with_no_balanceable_cluster_is_recorded_not_a_crash(monkeypatch):
    # The slow end-to-end run of 2026-12-24 (an AMD EPYC guest; the Intel one before passed)
    # stopped here with ZeroDivisionError: on the N = 512 floor-only network (9 floppy modes,
    # s_min 1.1e-9 s_max) no cluster force met the solver's bounds, so no load was left. The
    # network is now listed without a reference and the others are still timed.
    import isostatic.experiments.solver_study as study
    from isostatic.errors import InconsistentLoadError
    from networks import remove_contacts

    def refuse(*args, **kwargs):
        raise InconsistentLoadError("no cluster (test)")

    monkeypatch.setattr(study, "cluster_force", refuse)
    nets = {
        "floppy": remove_contacts(henneberg(60, seed=8), 3, seed=9),
        "iso": henneberg(60, seed=1),
    }
    records, refs = compare_solvers(nets, n_loads=2, repeats=1, iterative_tolerances=(1e-8,))
    assert (
        refs["floppy"].startswith("no reference: no cluster force") and "(test)" in refs["floppy"]
    )
    assert refs["iso"] == "dense SVD"
    assert {r.label for r in records} == {"iso"}


def test_records_to_json_keeps_failures_and_writes_nan_as_null():
    # A failed method has NaN times and errors; JSON has no NaN, so they become null, and the
    # record (with its reason) is kept, not dropped.
    nets = {"iso": henneberg(40, seed=11)}
    records, refs = compare_solvers(nets, n_loads=2, repeats=1, iterative_tolerances=(1e-8,))
    failed = dataclasses.replace(records[0], status="ConvergenceError: test", error=np.nan)
    out = records_to_json([*records, failed], refs)
    assert out["references"] == {"iso": "dense SVD"}
    assert len(out["records"]) == len(records) + 1
    assert out["records"][-1]["error"] is None and out["records"][-1]["status"].startswith("Conv")
    assert all(r["error"] is not None for r in out["records"][:-1])
    assert json.loads(json.dumps(out, allow_nan=False)) == out
