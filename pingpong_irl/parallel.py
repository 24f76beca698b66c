"""Where the package's parallel work runs: local processes, or a Dask distributed cluster.

Every part that fans out work (the simulator's rallies, bootstrap replicates, per-player
fits, the horizon and skill studies, clustering chains) builds its runner with
:func:`runner`, a :class:`joblib.Parallel`. Inside :func:`on_cluster` (the commands'
``--scheduler ADDRESS`` or ``$PINGPONG_IRL_SCHEDULER``) those runners send their tasks to
the cluster's workers through joblib's Dask backend instead, ``n_jobs`` then meaning the
whole cluster. Each task carries its own seed and results come back in task order, so the
output is the same wherever the tasks ran.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

from joblib import Parallel, parallel_config

from .errors import ParameterError

SCHEDULER_ENV = "PINGPONG_IRL_SCHEDULER"
"""Environment variable naming the Dask scheduler the commands use when ``--scheduler`` is not given."""
CONNECT_TIMEOUT = "10s"
"""How long connecting to a scheduler may take before the command fails."""

_CLUSTER: ContextVar[str | None] = ContextVar("pingpong_irl_cluster", default=None)


def scheduler_address(given: str | None = None) -> str | None:
    """Give the scheduler to use: ``given``, else ``$PINGPONG_IRL_SCHEDULER``, else None (local processes)."""
    address = given if given else os.environ.get(SCHEDULER_ENV, "")
    return address.strip() or None


def active_cluster() -> str | None:
    """Give the scheduler address the runners currently send their tasks to (None: local processes)."""
    return _CLUSTER.get()


@contextmanager
def on_cluster(address: str | None, what: str = "--scheduler") -> Iterator[str | None]:
    """Run the runners built inside on the Dask cluster at ``address`` (None: locally, nothing changes).

    ``what`` names the setting in error messages (a CLI flag or a parameter).
    """
    if address is None:
        yield None
        return
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise ParameterError(f"{what}: a Dask scheduler needs the optional 'dask' extra "
                             f"(pip install 'pingpong-irl[dask]'); it is not installed.") from exc
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ParameterError(f"{what}: no Dask scheduler answered at {address!r} ({exc}); expected the address "
                             f"of a running scheduler, e.g. tcp://127.0.0.1:8786.") from exc
    token = _CLUSTER.set(address)
    try:
        with client.as_current(), parallel_config(backend="dask"):
            yield address
    finally:
        _CLUSTER.reset(token)
        client.close()


def one_thread(user_api: str):
    """Give a context in which the native ``user_api`` pools ("openmp", "blas") run one thread.

    Small models fit and predict faster on one thread; the loaded libraries are scanned once
    (a fresh ``threadpool_limits`` rescans them, some ms each time, which a fit paid dozens of times).
    """
    global _CONTROLLER
    if _CONTROLLER is None:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api=user_api)


_CONTROLLER = None


def runner(n_jobs: int | None = None, **kwargs) -> Parallel:
    """Give a joblib runner: ``n_jobs`` local processes, or every worker of the active cluster."""
    if _CLUSTER.get() is not None:  # the backend comes from on_cluster's configuration (named here, joblib 1.6
        return Parallel(n_jobs=-1, **kwargs)  # passes an argument the Dask backend hands on to the tasks)
    return Parallel(n_jobs=n_jobs, **kwargs)
