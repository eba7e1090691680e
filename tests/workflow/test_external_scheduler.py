"""An external Dask cluster, exercised for real (issue 16): a `dask scheduler` and two
`dask worker` processes on loopback, started as separate processes; a build job sent to them
gives a store equal (array for array) to a local serial run, also when one worker is killed
mid-job; a worker running another isostatic version is refused with a clear message."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from isostatic.workflow.config import point_by_id, validate_config
from isostatic.workflow.jobs.build import run_build_job
from isostatic.workflow.stores import read_ensemble, read_scalars

pytestmark = pytest.mark.slow

CONFIG = {
    "seed": 7,
    "sweep": {"isotropic": {"alpha": [1.4], "n_beads": [48]}},
    "ensemble": {"packs": {"isotropic": 8}},
}


def _wait_for(path: Path, timeout: float = 60.0) -> None:
    start = time.monotonic()
    while not path.exists() or not path.read_text().strip():
        if time.monotonic() - start > timeout:
            raise TimeoutError(f"{path} did not appear in {timeout} s")
        time.sleep(0.2)


class Cluster:
    """A scheduler and workers as separate processes, on 127.0.0.1 only."""

    def __init__(self, tmp: Path, n_workers: int = 2):
        self.file = tmp / "scheduler.json"
        env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
        scheduler = [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1"]
        scheduler += ["--port", "0", "--no-dashboard", "--scheduler-file", str(self.file)]
        self.scheduler = subprocess.Popen(scheduler, **quiet, start_new_session=True)
        _wait_for(self.file)
        self.address = json.loads(self.file.read_text())["address"]
        worker = [sys.executable, "-m", "dask", "worker", self.address, "--nthreads", "1"]
        worker += ["--no-nanny", "--no-dashboard", "--host", "127.0.0.1"]
        self.workers = [
            subprocess.Popen(worker, **quiet, start_new_session=True) for _ in range(n_workers)
        ]
        from distributed import Client

        with Client(self.address, timeout=60) as client:
            client.wait_for_workers(n_workers, timeout=60)

    def close(self) -> None:
        for p in [*self.workers, self.scheduler]:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in [*self.workers, self.scheduler]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(tmp_path)
    yield c
    c.close()


def _build(out: Path, scheduler: str | None, threads: int = 1) -> Path:
    config = validate_config(CONFIG)
    point = point_by_id(config, "isotropic/alpha1.4_N48")
    return run_build_job(
        point, out, n_packs=8, seed=7, max_failure_rate=0.5, threads=threads,
        scheduler=scheduler,
    )  # fmt: skip


def _same_packs(a: Path, b: Path) -> None:
    left, right = read_ensemble(a), read_ensemble(b)
    assert len(left) == len(right) == 8
    for x, y in zip(left, right, strict=True):
        assert x.positions.tobytes() == y.positions.tobytes()
        assert x.contacts.tobytes() == y.contacts.tobytes()
        assert x.radii.tobytes() == y.radii.tobytes()
    sa, sb = read_scalars(a), read_scalars(b)
    for name in sa:
        if not any(t in name for t in ("time", "seconds")):
            np.testing.assert_array_equal(sa[name], sb[name], err_msg=name)


def test_external_cluster_gives_the_local_bytes(tmp_path, cluster):
    local = _build(tmp_path / "local.zarr", None)
    remote = _build(tmp_path / "remote.zarr", cluster.address)
    _same_packs(local, remote)


def test_a_worker_killed_mid_job_loses_nothing(tmp_path, cluster):
    local = _build(tmp_path / "local.zarr", None)
    # The job runs in its own process; one worker is killed while packs are being built.
    here, remote = str(Path(__file__).parent), str(tmp_path / "remote.zarr")
    code = (
        f"import sys; sys.path.insert(0, {here!r})\n"
        "from test_external_scheduler import _build\n"
        "from pathlib import Path\n"
        f"_build(Path({remote!r}), {cluster.address!r})\n"
    )
    job = subprocess.Popen([sys.executable, "-c", code])
    time.sleep(4.0)
    os.killpg(cluster.workers[0].pid, signal.SIGKILL)
    cluster.workers[0].wait()
    assert job.wait(timeout=600) == 0
    _same_packs(local, tmp_path / "remote.zarr")


def test_a_worker_with_another_version_is_refused(tmp_path, cluster, monkeypatch):
    import isostatic
    from isostatic.workflow.tasks import WorkerVersionError, dask_client

    monkeypatch.setattr(isostatic, "__version__", "0.0.0-not-this")
    with pytest.raises(WorkerVersionError, match=r"0\.0\.0-not-this"):
        with dask_client(1, cluster.address):
            pass
