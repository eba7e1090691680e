"""Strong lattice disorder through the response job: every realisation solved, a finite headline
phi (issue: beta = 0.5 used to abort the run, every diagonal-lattice realisation refused)."""

import numpy as np
import pytest

from isostatic.experiments.angle_table import angle_table_row
from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import sweep_points, validate_config
from isostatic.workflow.jobs.build import run_build_job
from isostatic.workflow.jobs.respond import run_response_job
from isostatic.workflow.stores import read_ensemble, read_responses


@pytest.mark.parametrize("beta", [0.5, 1.0])
def test_diagonal_lattice_at_strong_disorder_gives_a_finite_headline_phi(tmp_path, beta):
    config = validate_config(
        {
            "seed": 3,
            "sweep": {"lattice": {"kind": ["diagonal"], "beta": [beta], "n_beads": [400]}},
            "ensemble": {"packs": {"lattice": 3}, "forcings_per_pack": {"lattice": 8}},
        }
    )
    assert config["response"]["solver"] == "auto_lu"  # the default that makes this work
    (point,) = sweep_points(config)
    store = run_build_job(point, tmp_path / "e.zarr", n_packs=3, seed=3, max_failure_rate=0.5)
    out = run_response_job(
        point, store, tmp_path / "r.zarr",
        settings=ResponseSettings.from_config(config, "lattice"), seed=3, max_failure_rate=0.0,
    )  # fmt: skip
    arrays, attrs = read_responses(out)
    assert np.all(np.isfinite(arrays["profiles"]))  # no realisation refused (max rate 0)
    assert any("lu" in str(m) for m in arrays["method"])
    row = angle_table_row(point, read_ensemble(store), arrays, attrs, seed=3)
    assert np.isfinite(row["phi_headline_deg"]) and row["phi_headline_estimator"]
    assert 25.0 < row["phi_headline_deg"] < 65.0  # a cone near the bonds' 45 degrees
