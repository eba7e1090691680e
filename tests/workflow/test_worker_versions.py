"""The worker version check of an external Dask cluster, against a fake client (no cluster).

The slow test ``test_a_worker_killed_mid_job_loses_nothing`` failed on 2026-12-24 under heavy
load: the worker was killed while the job was still asking the workers for their version, and
the broadcast's ``CommClosedError`` aborted the whole job. A worker lost during the check is now
asked again; one that never answers, or cannot import the package, is refused with the reason.
"""

from __future__ import annotations

import pytest

import isostatic
from isostatic.workflow.tasks import WorkerVersionError, check_worker_versions


class FakeClient:
    """``client.run`` returning one scripted answer per call (a dict worker -> value)."""

    def __init__(self, *answers):
        self.answers = list(answers)
        self.calls = 0

    def run(self, function, on_error="raise"):
        assert on_error == "return"  # a failure on one worker must not abort the check
        self.calls += 1
        return self.answers.pop(0)


V = isostatic.__version__


def test_matching_workers_pass_in_one_call():
    client = FakeClient({"tcp://a": V, "tcp://b": V})
    check_worker_versions(client, pause=0.0)
    assert client.calls == 1


def test_a_worker_lost_during_the_check_is_asked_again():
    lost = OSError("Stream is closed")
    client = FakeClient({"tcp://a": V, "tcp://b": lost}, {"tcp://a": V})
    check_worker_versions(client, pause=0.0)
    assert client.calls == 2


def test_a_worker_that_never_answers_is_refused_with_the_reason():
    lost = OSError("Stream is closed")
    client = FakeClient(*[{"tcp://a": V, "tcp://b": lost}] * 3)
    with pytest.raises(WorkerVersionError, match=r"tcp://b.*3 attempts.*Stream is closed"):
        check_worker_versions(client, attempts=3, pause=0.0)
    assert client.calls == 3


def test_a_worker_without_the_package_or_with_another_version_is_refused():
    missing = ModuleNotFoundError("No module named 'isostatic'")
    with pytest.raises(WorkerVersionError, match=r"cannot import isostatic.*tcp://b"):
        check_worker_versions(FakeClient({"tcp://a": V, "tcp://b": missing}), pause=0.0)
    with pytest.raises(WorkerVersionError, match=r"0\.0\.0-other"):
        check_worker_versions(FakeClient({"tcp://a": V, "tcp://b": "0.0.0-other"}), pause=0.0)
