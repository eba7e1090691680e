"""A ``dask.scheduler`` address that is not a Dask scheduler fails within a timeout with "not a
Dask scheduler" (issue 28.11: an HTTP server made ``distributed`` allocate 2.82 EiB, a silent one
hung past 100 s). Servers on 127.0.0.1 only, one connection each, bounded in time."""

from __future__ import annotations

import time

import pytest


def _serve_once(handler) -> tuple[str, object]:
    """A one-connection TCP server on 127.0.0.1 running ``handler(conn)`` in a thread."""
    import socket
    import threading

    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(10.0)

    def run() -> None:
        try:
            conn, _ = server.accept()
        except OSError:
            return
        with conn:
            handler(conn)
        server.close()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return f"tcp://127.0.0.1:{server.getsockname()[1]}", thread


def _silent(conn) -> None:
    conn.settimeout(5.0)
    try:
        conn.recv(1024)  # reads the client's bytes, answers nothing
        time.sleep(3.0)
    except OSError:
        pass


def _http(conn) -> None:
    conn.sendall(b"HTTP/1.0 400 Bad Request\r\nContent-Length: 0\r\n\r\n")


@pytest.mark.parametrize(
    ("handler", "what"),
    [(_silent, "no Dask handshake within 1 s"), (_http, "it answered b'HTTP/1.0'")],
)
def test_an_address_that_is_not_a_dask_scheduler_fails_fast(handler, what):
    from isostatic.workflow.tasks import NotASchedulerError, check_scheduler

    address, thread = _serve_once(handler)
    start = time.perf_counter()
    with pytest.raises(NotASchedulerError) as info:
        check_scheduler(address, timeout=1.0)
    assert time.perf_counter() - start < 5.0
    assert f"dask.scheduler = {address!r}: not a Dask scheduler ({what}" in str(info.value)
    assert isinstance(info.value, ValueError)
    thread.join(timeout=10.0)


def test_a_closed_port_is_not_a_scheduler():
    import socket

    from isostatic.workflow.tasks import NotASchedulerError, check_scheduler

    with socket.create_server(("127.0.0.1", 0)) as s:
        port = s.getsockname()[1]
    with pytest.raises(NotASchedulerError, match="not a Dask scheduler \\(cannot connect"):
        check_scheduler(f"tcp://127.0.0.1:{port}", timeout=1.0)


def test_a_real_scheduler_passes_the_check():
    from distributed import LocalCluster

    from isostatic.workflow.tasks import check_scheduler

    with LocalCluster(
        n_workers=0, processes=False, host="127.0.0.1", dashboard_address=":0",
        scheduler_kwargs={"protocol": "tcp"},
    ) as local:  # fmt: skip
        check_scheduler(local.scheduler_address, timeout=5.0)
