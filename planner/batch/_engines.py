"""The engines a batch runs on: the local process pool and a ``dask.distributed`` cluster.

:func:`local_pool` is the default: ``workers`` processes started by ``spawn`` (a forked child
would inherit numba's and BLAS's threads in whatever state the parent left them).
:func:`dask_client` connects to a running Dask scheduler (the optional extra
``pip install 'wireplan[cluster]'``); its workers need the same wireplan version installed
(a worker with another refuses its pieces).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from typing import TYPE_CHECKING, Any, Protocol

from planner.errors import InputError, WireplanError
from planner.validate import integer

if TYPE_CHECKING:
    from distributed import Client

#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT_S = 10.0


class BatchError(WireplanError):
    """A batch that could not run (an unreachable scheduler), or whose pieces did not all plan."""


class Engine(Protocol):
    """What a batch needs of an executor: ``submit(fn, *args)`` returning a future with
    ``result()``, ``cancel()`` and ``add_done_callback(fn)`` (``concurrent.futures``,
    ``dask.distributed``)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Any: ...


def default_workers() -> int:
    """The cores this process may run on."""
    affinity = getattr(os, "sched_getaffinity", None)
    return len(affinity(0)) if affinity is not None else os.cpu_count() or 1


def local_pool(workers: int | None = None) -> ProcessPoolExecutor:
    """The batch's own engine: ``workers`` (default: :func:`default_workers`) processes started
    by ``spawn``."""
    count = default_workers() if workers is None else integer("workers", workers, low=1)
    return ProcessPoolExecutor(max_workers=count, mp_context=multiprocessing.get_context("spawn"))


def dask_client(address: str) -> Client:
    """A ``dask.distributed`` client of the scheduler at ``address`` (e.g. ``tcp://10.0.0.5:8786``).

    Raises :class:`~planner.errors.InputError` when ``dask.distributed`` is not installed and
    :class:`BatchError` when the scheduler does not answer within :data:`CONNECT_TIMEOUT_S`.
    """
    try:
        from distributed import Client
    except ImportError as exc:
        raise InputError(
            "a Dask scheduler needs dask.distributed, which is not installed: pip install 'wireplan[cluster]'"
        ) from exc
    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise BatchError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from exc
