"""Issue 28.1: a job reading another point's ensemble store refuses it, naming both points."""

import pytest

from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import point_by_id, validate_config
from isostatic.workflow.identity import StoreIdentityError
from isostatic.workflow.jobs.build import run_build_job
from isostatic.workflow.jobs.respond import run_response_job

CONFIG = validate_config(
    {
        "seed": 5,
        "sweep": {"sequential": {"bidisperse_alpha": [1.4, 2.0], "n_beads": [40]}},
        "ensemble": {"packs": {"sequential": 2}},
    }
)


def test_responses_refuse_an_ensemble_store_of_another_point(tmp_path):
    a = point_by_id(CONFIG, "sequential/bidisperse_alpha1.4_N40")
    b = point_by_id(CONFIG, "sequential/bidisperse_alpha2.0_N40")
    stores = {}
    for point in (a, b):
        stores[point.id] = run_build_job(
            point, tmp_path / f"{point.name}.zarr", n_packs=2, seed=5, max_failure_rate=0.5
        )
    settings = ResponseSettings.from_config(CONFIG, "sequential")
    # The alpha 2.0 store sits where the alpha 1.4 responses look for theirs.
    with pytest.raises(StoreIdentityError) as err:
        run_response_job(
            a, stores[b.id], tmp_path / "r.zarr", settings=settings, seed=5,
            max_failure_rate=0.5,
        )  # fmt: skip
    message = str(err.value)
    assert "point_id" in message and a.id in message and b.id in message
    assert not (tmp_path / "r.zarr").exists()
    # And another seed is refused as well.
    with pytest.raises(StoreIdentityError, match="config_seed"):
        run_response_job(
            a, stores[a.id], tmp_path / "r.zarr", settings=settings, seed=6,
            max_failure_rate=0.5,
        )  # fmt: skip
