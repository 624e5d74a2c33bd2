"""Where CPU-bound work of a request runs: worker processes (default) or threads, with a deadline (504).

A task is a module-level function called as ``fn(library, *args)``: in ``process`` isolation
(``HOMEWIND_ANALYSIS_ISOLATION``, the default) on a worker process of :mod:`homewind.api.workers`
with that worker's own read-only library, killed when the deadline passes or the client leaves;
in ``thread`` isolation on a bounded thread pool with the app's library (for embedding, or a
platform without processes; a thread cannot be killed, so only the simulator's own deadline
check stops it). Either way the call runs inside :func:`homewind.core.budget.limits` with the
same deadline and the ceiling of simulated element-steps, and the timeout counts from submission,
queueing included, because that is what the client waits for.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
from collections.abc import Awaitable, Callable
from concurrent.futures import ThreadPoolExecutor

from homewind.api.errors import AnalysisTimeout, ClientDisconnected, WorkerFailed
from homewind.api.storage import Library
from homewind.api.workers import ClientGone, LibrarySpec, PastDeadline, WorkerDied, WorkerPool
from homewind.core import budget

log = logging.getLogger("homewind.api")
MIB = 1024 * 1024
ANALYSIS_HINT = "ask for fewer draws, fewer methods or a coarser grid"


def disconnected(request, cache=None, key: str | None = None) -> Callable[[], Awaitable[bool]]:
    """``gone`` for :meth:`AnalysisRunner.run`: true once the client of ``request`` (a Starlette
    Request) left, and no identical request shares the computation of ``key`` in ``cache``."""

    async def gone() -> bool:
        return await request.is_disconnected() and (cache is None or cache.sharers(key) == 0)

    return gone


class AnalysisRunner:
    """``workers`` processes (or threads) for the CPU-bound calls of one app; see the module docstring.

    ``max_rss_mb`` [MiB]: a worker process above this resident memory after a call is replaced.
    """

    def __init__(self, library: Library, workers: int, timeout_s: float, max_element_steps: int | None = None,
                 isolation: str = "process", max_rss_mb: int = 0):
        self.library = library
        self.workers = workers
        self.timeout_s = timeout_s
        self.max_element_steps = max_element_steps
        self.isolation = isolation
        self.max_rss_mb = max_rss_mb
        self._threads: ThreadPoolExecutor | None = None
        self._processes: WorkerPool | None = None
        self._lock = threading.Lock()

    # created on first use and again after shutdown(): an app's lifespan may run more than once
    def _thread_pool(self) -> ThreadPoolExecutor:
        with self._lock:
            if self._threads is None:
                self._threads = ThreadPoolExecutor(max_workers=self.workers, thread_name_prefix="homewind-analysis")
            return self._threads

    def process_pool(self) -> WorkerPool:
        """The worker processes (created on first use)."""
        with self._lock:
            if self._processes is None:
                spec = LibrarySpec(self.library.data_dir, self.library.db_path, self.library.cache_size)
                self._processes = WorkerPool(self.workers, spec, self.max_rss_mb * MIB)
            return self._processes

    def warm(self) -> None:
        """Start the first worker process now (blocking; the lifespan calls it on a thread)."""
        if self.isolation != "process":
            return
        try:
            self.process_pool().warm()
        except Exception:  # the first call will start one again, and say what fails
            log.exception("starting the first analysis worker failed")

    async def run(self, fn: Callable, /, *args, what: str = "the analysis", hint: str = ANALYSIS_HINT,
                  key: str | None = None, gone: Callable[[], Awaitable[bool]] | None = None, heavy: bool = False):
        """``fn(library, *args)``; AnalysisTimeout (504) after ``timeout_s`` [s].

        ``key``: the flight id the task reads (a worker that served it recently is preferred);
        ``gone``: an async callable, true once the client has disconnected (the work is then stopped);
        ``heavy``: keep it off the worker kept for light requests (:mod:`homewind.api.weight`).
        """
        deadline = time.monotonic() + self.timeout_s  # from submission: queueing counts
        message = f"{what} took longer than the limit of {self.timeout_s:g} s (HOMEWIND_ANALYSIS_TIMEOUT_S); {hint}"
        try:
            if self.isolation == "process":
                return await self.process_pool().call(fn, args, deadline=deadline, key=key, gone=gone,
                                                      max_element_steps=self.max_element_steps, heavy=heavy)
            return await self._run_thread(fn, args, deadline)
        except (TimeoutError, PastDeadline, budget.AnalysisCancelled):  # our clock, or the simulator's
            raise AnalysisTimeout(message) from None
        except ClientGone:
            raise ClientDisconnected(f"the client disconnected; {what} was stopped") from None
        except WorkerDied as exc:
            raise WorkerFailed(f"the worker process computing {what} died: {exc.reason}; it has been replaced, "
                               "and the request can be sent again") from None

    async def _run_thread(self, fn: Callable, args: tuple, deadline: float):
        def budgeted():
            with budget.limits(seconds=max(deadline - time.monotonic(), 0.0),
                               max_element_steps=self.max_element_steps):
                return fn(self.library, *args)

        future = asyncio.get_running_loop().run_in_executor(self._thread_pool(), budgeted)
        return await asyncio.wait_for(future, max(deadline - time.monotonic(), 0.0))

    def shutdown(self) -> None:
        """Stop accepting work: idle workers exit, queued calls are cancelled; running ones end on their own."""
        with self._lock:
            threads, self._threads = self._threads, None
            processes, self._processes = self._processes, None
        if threads is not None:
            threads.shutdown(wait=False, cancel_futures=True)
        if processes is not None:
            processes.shutdown()
