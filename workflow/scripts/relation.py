"""Script of the Snakemake rule relation: a thin call into isostatic.workflow.jobs.relation."""

from isostatic.experiments.angle_table import paper_values
from isostatic.experiments.eta_relation import EtaSettings
from isostatic.experiments.relation_study import RelationSettings
from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.relation import relation_job
from isostatic.workflow.logs import logged_job

OUTPUTS = ("json", "table", "figure", "estimators_figure", "eta_json", "eta_table", "eta_figure")


def _settings(record) -> ResponseSettings:
    return ResponseSettings(**{**record, "depths": tuple(record["depths"])})


def _stores(points, ensembles, responses, phi) -> list[tuple]:
    """``(point, ensemble store, response store, phi-estimates file)`` of each point."""
    return list(zip(points, ensembles, responses, phi, strict=True))


def main(sm) -> None:
    points = [SweepPoint(**record) for record in sm.params.points]
    lattices = [SweepPoint(**record) for record in sm.params.lattice_points]
    with logged_job(sm.log[0], "relation"):
        relation_job(
            dict(zip(sm.params.labels, sm.input.sequential, strict=True)),
            RelationSettings.from_config(sm.params.settings),
            _settings(sm.params.response),
            {k: sm.output[k] for k in OUTPUTS},
            seed=int(sm.params.seed),
            code=str(sm.params.code),
            threads=sm.threads,
            scheduler=sm.config["dask"]["scheduler"],
            log_path=sm.log[0],
            eta=EtaSettings.from_null_stress(sm.params.null_stress),
            paper={p.id: paper_values(p)[:2] for p in points},
            lattice_stores=_stores(lattices, sm.input.lattice, sm.input.lattice_responses,
                                   sm.input.lattice_phi),
            lattice_response=_settings(sm.params.lattice_response),
            sequential_responses=_stores(points, sm.input.sequential,
                                         sm.input.sequential_responses, sm.input.sequential_phi),
        )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
