"""Engines that run sweep tasks: a local process pool (default) and a Dask distributed cluster.

Both take a picklable top-level function and a list of argument tuples, and yield
``(task_index, result)`` as tasks finish (any order). ``cancel()`` drops what has not started.
The Dask engine needs the ``cluster`` extra (``pip install impctl[cluster]``) and impctl installed
on every worker.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from ..exceptions import ImpctlError


def _worker_init() -> None:
    # Ctrl-C is the parent's to handle (it cancels and keeps what finished); one BLAS thread per
    # worker process (small matrices; threads only thrash when the pool already fills the cores)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # a forked worker inherits the CLI's SIGTERM/SIGHUP → KeyboardInterrupt handler; the pool's
    # cancel() terminates idle workers, which must then end quietly (no traceback on the console)
    for sig in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if sig is not None:
            signal.signal(sig, signal.SIG_DFL)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import impctl.experiment  # noqa: F401  (pay the import once per worker, not per variant)


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover (not Linux)
        return max(1, os.cpu_count() or 1)


class SerialEngine:
    """Every task in this process, one after the other (the baseline of the throughput benchmark)."""

    name = "serial"
    workers = 1

    def run(self, fn: Callable, tasks: list[tuple]) -> Iterator[tuple[int, object]]:
        for i, args in enumerate(tasks):
            yield i, fn(*args)

    def cancel(self) -> None:
        pass


class LocalEngine:
    """A process pool of ``workers`` processes (default: the cores this process may use)."""

    name = "local"

    def __init__(self, workers: int | None = None):
        self.workers = default_workers() if workers is None else int(workers)
        if self.workers < 1:
            raise ImpctlError(f"--workers must be >= 1, got {workers}")
        self._pool: ProcessPoolExecutor | None = None

    def run(self, fn: Callable, tasks: list[tuple]) -> Iterator[tuple[int, object]]:
        self._pool = ProcessPoolExecutor(self.workers, initializer=_worker_init)
        try:
            futures = {self._pool.submit(fn, *args): i for i, args in enumerate(tasks)}
            pending = set(futures)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield futures[fut], fut.result()
        finally:
            self.cancel()

    def cancel(self) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        procs = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:  # running variants are not finished: they re-run on resume
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=5)


class DaskEngine:
    """Tasks on a Dask distributed scheduler at ``scheduler`` (``tcp://host:8786``), or on a given
    ``distributed.Client`` (tests pass one of a ``LocalCluster``)."""

    name = "dask"

    def __init__(self, scheduler: str | None = None, client=None):
        try:
            import distributed
        except ImportError:
            raise ImpctlError("--engine dask needs dask and distributed: pip install 'impctl[cluster]'") from None
        self._distributed = distributed
        if client is None:
            if not scheduler:
                raise ImpctlError("--engine dask needs --scheduler ADDR (e.g. tcp://10.0.0.5:8786)")
            try:
                client = distributed.Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise ImpctlError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
            self._own_client = True
        else:
            self._own_client = False
        self.client = client
        self._futures: list = []

    @property
    def workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {}))

    def run(self, fn: Callable, tasks: list[tuple]) -> Iterator[tuple[int, object]]:
        futures = [self.client.submit(fn, *args, pure=False, key=f"impctl-variant-{i}-{os.getpid()}-{id(self)}")
                   for i, args in enumerate(tasks)]
        self._futures = futures
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in self._distributed.as_completed(futures):
                yield index[fut.key], fut.result()
        finally:
            self.cancel()

    def cancel(self) -> None:
        if self._futures:
            self.client.cancel(self._futures)
            self._futures = []

    def close(self) -> None:
        if self._own_client:
            self.client.close()
