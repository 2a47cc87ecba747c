"""The Dask path: the points as tasks on a cluster (`--scheduler tcp://HOST:PORT`). The FMUs are shipped (scattered
to every worker once, written on each host by their hash: no shared file system), and each worker thread keeps
one runner for them (orchestrator.studies.sweep.local.Runner)."""
from __future__ import annotations

import os
import socket
import threading
import time

from orchestrator.errors import UserError
from orchestrator.studies.sweep.fmus import write_fmus
from orchestrator.studies.sweep.local import Runner
from orchestrator.studies.sweep.worker import one_line

MAX_CONNECT_TIMEOUT = 3600.0  # s: the socket's time-out must fit the platform's time_t (1e308 overflowed)

# Runners of this Dask worker process: {(thread, FMU folder): Runner}
_DASK_RUNNERS: dict = {}
_DASK_LOCK = threading.Lock()


def dask_point(request: dict, blobs: dict[str, bytes], timeout: float) -> dict:
    """A Dask task: one point on this worker's runner for the FMUs `blobs` (written here once)."""
    with _DASK_LOCK:
        folder = write_fmus(blobs)
        key = (threading.get_ident(), str(folder))
        if key not in _DASK_RUNNERS:
            _DASK_RUNNERS[key] = Runner(folder)
        runner = _DASK_RUNNERS[key]
    return runner.run(request, timeout)


def scheduler_address(address: str) -> tuple[str, int]:
    """(host, port) of a --scheduler address tcp://HOST:PORT; a one-line UserError for anything else."""
    scheme, separator, rest = address.partition("://")
    host, colon, port = rest.rpartition(":")
    host = host.removeprefix("[").removesuffix("]")
    if scheme != "tcp" or not separator or not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UserError(f"--scheduler {address!r}: must be tcp://HOST:PORT, a Dask scheduler's address "
                        "(e.g. tcp://10.0.0.5:8786)")
    return host, int(port)


def probe_scheduler(address: str, timeout: float):
    """A UserError (one line) unless a Dask scheduler answers at `address` within `timeout` s.

    A Dask endpoint sends its handshake (msgpack, naming its pickle protocol) as soon as a connection is
    accepted: a refused port fails at once, a port that accepts and stays silent (an HTTP server, ...)
    at the time-out, where distributed's own connect waits for ever."""
    host, port = scheduler_address(address)
    data = b""
    try:
        with socket.create_connection((host, port), timeout=timeout) as connection:
            deadline = time.monotonic() + timeout
            while b"pickle-protocol" not in data and time.monotonic() < deadline:
                connection.settimeout(max(deadline - time.monotonic(), 1e-3))
                chunk = connection.recv(4096)
                if not chunk:
                    break
                data += chunk
    except socket.timeout:
        pass
    except OSError as error:
        raise UserError(f"--scheduler {address}: cannot connect ({error.strerror or error})") from None
    if b"pickle-protocol" not in data:
        raise UserError(f"--scheduler {address}: no Dask scheduler answered within {timeout:g} s "
                        "(--connect-timeout)")


def dask_client(address: str, timeout: float):
    """A distributed.Client of the scheduler at `address`, connected within about `timeout` s."""
    try:
        from distributed import Client
    except ImportError:
        raise UserError("--scheduler needs dask.distributed: pip install -e '.[cluster]'") from None
    probe_scheduler(address, timeout)
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as error:
        raise UserError(f"--scheduler {address}: cannot connect ({error})") from None


def run_dask(points, blobs: dict[str, bytes], client, timeout: float, on_row) -> tuple[int, str]:
    """Runs `points` on the Dask cluster of `client`; on_row(point, row) as they finish.

    A point the cluster failed (its scheduler or worker lost, ...) is no result of the point: it is left
    unrecorded, so that a rerun runs it. Returns how many such points there were and the first reason.
    """
    from distributed import as_completed

    not_run, reason = 0, ""
    shipped = client.scatter(blobs, broadcast=True)
    by_future = {client.submit(dask_point, point.request(), shipped, timeout, pure=False,
                               key=f"twolink-point-{point.key}-{os.getpid()}-{time.time_ns()}"): point
                 for point in points}
    try:
        for future in as_completed(by_future):
            try:
                row = future.result()
            except Exception as error:  # dask_point returns every failure of the point itself
                not_run, reason = not_run + 1, reason or one_line(f"{type(error).__name__}: {error}")
                continue
            on_row(by_future[future], row)
    finally:
        try:
            client.cancel(list(by_future))
        except Exception:  # the scheduler is gone: nothing to cancel
            pass
    return not_run, reason
