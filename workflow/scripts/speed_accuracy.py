"""Script of the Snakemake rule speed_accuracy: solver and null-space-count studies."""

from isostatic.plotting.speed_accuracy import plot_rank_comparison, plot_solver_comparison
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jobs.solver_study import (
    compare_rank_methods,
    compare_solvers,
    records_to_json,
    study_networks,
)
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    with logged_job(sm.log[0], "speed_accuracy") as log:
        _run(sm, log)


def _run(sm, log) -> None:
    nets = study_networks(sm.params.seed, sizes=tuple(sm.params.sizes))
    log.info("built %d networks: %s", len(nets), ", ".join(nets))
    records, refs = compare_solvers(nets, n_loads=sm.params.n_loads)
    for r in records:
        log.info("%s %s tol=%s: %s", r.label, r.method, r.tolerance, r.status)
    write_json_atomic(sm.output.solvers_json, records_to_json(records, refs))
    save_figure(plot_solver_comparison(records)[0].figure, sm.output.solvers_png)
    ranks = compare_rank_methods(nets)
    for r in ranks:
        log.info(
            "rank %s: sparse %.3fs (%s) dense %.3fs agree=%s",
            r.label,
            r.sparse_seconds,
            r.sparse_status,
            r.dense_seconds,
            r.agree,
        )
    write_json_atomic(sm.output.rank_json, records_to_json(ranks))
    save_figure(plot_rank_comparison(ranks).figure, sm.output.rank_png)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake
