"""Analysis worker processes that the server owns: killed at the deadline or when the client leaves.

Each worker is a process with a duplex pipe. A task is a module-level function and its arguments
(pickled by reference), run as ``fn(library, *args)`` where ``library`` is the worker's own
read-only :class:`~homewind.api.storage.Library` on the server's data dir, so parsed flights are
cached per worker. Why processes and not threads: a thread cannot be stopped, so a request past its
deadline (or abandoned by its client) kept a core and its memory busy for as long as it ran, and the
GIL capped the throughput of the Python parts of an analysis at one core.

Life of one call (:meth:`WorkerPool.call`):

* wait for an idle worker (the one that served this flight last, when idle: its cache is warm),
  starting one if fewer than ``size`` are alive; the wait counts against the deadline;
* send the task and wait for the reply, polling ``gone()`` (the client disconnected) every
  ``POLL_S``;
* deadline passed: raise :class:`PastDeadline` at once; the worker, whose simulator checks the same
  deadline, normally stops by itself within a chunk; if it has not answered ``GRACE_S`` later it is
  killed (parsing, fitting and rendering do not check the deadline);
* client gone, or the awaiting task cancelled: the worker is killed now;
* worker died (a crash, the OOM killer): :class:`WorkerDied` naming the exit code or signal;
* a worker whose resident memory is above ``max_rss_bytes`` after a call is retired: the memory an
  analysis peaked at goes back to the system, which a long-lived process would keep.

A killed or retired worker is replaced on demand (the next call starts one). Workers come from a
``forkserver`` (where the platform has it) that imported and warmed the engine once
(:mod:`homewind.api.workerboot`), so a replacement is ready in milliseconds, not seconds.
"""

from __future__ import annotations

import asyncio
import atexit
import logging
import multiprocessing as mp
import os
import signal
import threading
import time
import traceback
import weakref
from collections import OrderedDict
from collections.abc import Awaitable, Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

log = logging.getLogger("homewind.api")

POLL_S = 0.25  # [s] how often a waiting call asks whether its client is still there
GRACE_S = 0.5  # [s] past the deadline, time a worker gets to stop by itself before it is killed
RECENT_FLIGHTS = 32  # flight ids a worker remembers having served (the affinity hint)
_PRELOAD = ["homewind.api.workerboot"]
_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def _context() -> mp.context.BaseContext:
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(_PRELOAD)
        return ctx
    return mp.get_context("spawn")


class PastDeadline(Exception):
    """The call's deadline passed before its worker answered."""


class ClientGone(Exception):
    """The client disconnected; its worker was killed."""


class WorkerDied(Exception):
    """The worker process ended while computing (``reason`` says how)."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


@dataclass(frozen=True)
class LibrarySpec:
    """How a worker opens its read-only library: the server's data dir, database and cache size."""

    data_dir: Path
    db_path: Path
    cache_size: int


def _rss_bytes() -> int:
    """Resident memory of this process [bytes] now (not the peak), 0 where /proc is absent."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * _PAGE
    except OSError:
        return 0


def _worker_main(conn, spec: LibrarySpec) -> None:
    """The worker's loop: ``(fn, args, seconds, max_element_steps, threads)`` in, ``(status, value, rss)`` out."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the process group: the server stops us
    import numba

    from homewind.api.storage import Library
    from homewind.core import budget

    library = Library(spec.data_dir, spec.db_path, cache_size=spec.cache_size)  # reads only: never open()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        fn, args, seconds, max_steps, threads = message
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
        try:
            with budget.limits(seconds=seconds, max_element_steps=max_steps):
                reply = ("ok", fn(library, *args))
        except Exception as exc:  # every failure goes back to the server, which maps it to a status
            reply = ("error", exc, traceback.format_exc())
        try:
            conn.send((*reply, _rss_bytes()))
        except Exception as exc:  # an unpicklable result or error: say so rather than hang
            conn.send(("error", RuntimeError(f"the worker could not send its reply back: {exc!r}"),
                       traceback.format_exc(), _rss_bytes()))


class _Worker:
    def __init__(self, ctx: mp.context.BaseContext, spec: LibrarySpec):
        parent, child = ctx.Pipe(duplex=True)
        # not a daemon: a daemonic process may not start processes, and an evaluation on a local
        # Dask cluster (HOMEWIND_DASK_SCHEDULER=local:N) does; WorkerPool.shutdown stops every worker
        self.process = ctx.Process(target=_worker_main, args=(child, spec),
                                   name="homewind-analysis", daemon=False)
        self.process.start()
        child.close()
        self.conn = parent
        self.recent: OrderedDict[str, None] = OrderedDict()
        self._kill_lock = threading.Lock()
        self._killed = False

    def exchange(self, message: tuple):
        """Send one task and block until its reply (EOFError when the process died). Runs on a thread."""
        self.conn.send(message)
        return self.conn.recv()

    def remember(self, key: str | None) -> None:
        if key is not None:
            self.recent[key] = None
            self.recent.move_to_end(key)
            while len(self.recent) > RECENT_FLIGHTS:
                self.recent.popitem(last=False)

    def death(self) -> str:
        """How the process ended, in words (after it has)."""
        self.process.join(timeout=1.0)
        code = self.process.exitcode
        if code is None:
            return "it stopped answering"
        if code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:
                name = f"signal {-code}"
            hint = " (the system may have run out of memory)" if -code == signal.SIGKILL else ""
            return f"it was killed by {name}{hint}"
        return f"it exited with code {code}"

    def kill(self) -> None:
        """Kill the process and close its pipe, once: a shutdown and a failed call may both get here."""
        with self._kill_lock:
            if self._killed:
                return
            self._killed = True
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=5.0)
        try:
            self.conn.close()
        except OSError:  # the reading thread's end already gone
            pass

    def retire(self) -> None:
        """Ask an idle worker to exit; kill it if it does not."""
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.process.join(timeout=2.0)
        self.kill()


class WorkerPool:
    """Up to ``size`` worker processes; :meth:`call` runs one task on one of them.

    ``max_rss_bytes``: a worker above this resident memory after a call is replaced (0 = never).
    Each call's numba kernels use the cores divided by the calls running when it starts: every core
    for a call alone, a share when the pool is busy.
    """

    def __init__(self, size: int, spec: LibrarySpec, max_rss_bytes: int = 0):
        self.size = size
        self.spec = spec
        self.max_rss_bytes = max_rss_bytes
        self.cores = os.cpu_count() or 1
        self._busy = 0  # calls between acquire and reply
        self._ctx = _context()
        self._lock = threading.Lock()
        self._idle: list[_Worker] = []
        self._every: set[_Worker] = set()  # alive workers, idle or busy (shutdown stops them all)
        self._alive = 0
        self._waiters: list[asyncio.Future] = []
        self._io = ThreadPoolExecutor(max_workers=size, thread_name_prefix="homewind-worker-io")
        self._closed = False
        self.replaced = 0  # workers killed or retired so far (health and tests read it)
        self._heavy: tuple[asyncio.AbstractEventLoop, asyncio.Semaphore] | None = None
        # an app whose lifespan never shut down (a script, a test collecting an in-process app) would
        # otherwise hang at exit: multiprocessing joins its non-daemon workers, which wait on their pipes.
        # Registered after multiprocessing's own exit hook, so it runs first (atexit is LIFO).
        atexit.register(_shutdown_at_exit, weakref.ref(self))

    # -- the pool ---------------------------------------------------------------------
    def _start_worker(self) -> _Worker:
        worker = _Worker(self._ctx, self.spec)
        with self._lock:
            self._every.add(worker)
        return worker

    def _start_counted(self) -> _Worker:
        """Start a worker whose slot the caller has counted in ``_alive``; uncount it if the start fails."""
        try:
            return self._start_worker()
        except BaseException:
            with self._lock:
                self._alive -= 1
            raise

    def warm(self) -> None:
        """Start one worker now (blocking): the first request then finds it ready."""
        with self._lock:
            if self._closed or self._alive:
                return
            self._alive += 1
        self._release(self._start_counted())

    async def _acquire(self, deadline: float, key: str | None) -> _Worker:
        while True:
            worker = self._take_idle(key)
            if worker is None:
                break
            if worker.process.is_alive():
                return worker
            # died while idle (killed from outside, the OOM killer): replace it, not fail a request on it
            log.warning("analysis worker %d had died while idle (%s)", worker.process.pid, worker.death())
            await asyncio.get_running_loop().run_in_executor(None, self._discard, worker)
        start_one = False
        with self._lock:
            if self._closed:
                raise RuntimeError("the analysis pool is shut down")
            if self._alive < self.size:
                self._alive += 1
                start_one = True
            else:
                waiter = asyncio.get_running_loop().create_future()
                self._waiters.append(waiter)
        if start_one:
            return await asyncio.get_running_loop().run_in_executor(None, self._start_counted)
        try:
            return await asyncio.wait_for(asyncio.shield(waiter), max(deadline - time.monotonic(), 0.0))
        except (TimeoutError, asyncio.CancelledError) as exc:
            with self._lock:
                if waiter in self._waiters:
                    self._waiters.remove(waiter)
            # cancelled here, a hand-over still on its way gives the worker back (_hand_over);
            # already handed one as we gave up: pass it on
            if not waiter.cancel() and not waiter.cancelled() and waiter.exception() is None:
                self._release(waiter.result())
            if isinstance(exc, asyncio.CancelledError):
                raise
            raise PastDeadline() from None

    def _take_idle(self, key: str | None) -> _Worker | None:
        """An idle worker, preferring one that served ``key`` recently (its flight cache is warm)."""
        with self._lock:
            if self._closed:
                raise RuntimeError("the analysis pool is shut down")
            if not self._idle:
                return None
            pick = next((i for i, w in enumerate(self._idle) if key is not None and key in w.recent),
                        len(self._idle) - 1)
            return self._idle.pop(pick)

    def _release(self, worker: _Worker) -> None:
        """Give an idle worker to the first waiter, else keep it idle (thread-safe)."""
        with self._lock:
            if self._closed:
                self._every.discard(worker)
                self._alive -= 1
                worker.retire()
                return
            while self._waiters:
                waiter = self._waiters.pop(0)
                if not waiter.done():
                    waiter.get_loop().call_soon_threadsafe(_hand_over, waiter, worker, self)
                    return
            self._idle.append(worker)

    def _discard(self, worker: _Worker, retire: bool = False) -> None:
        """Kill (or retire) a worker; the next call that needs one starts a replacement."""
        worker.retire() if retire else worker.kill()
        with self._lock:
            self._every.discard(worker)
            self._alive -= 1
            self.replaced += 1
            wake = self._waiters.pop(0) if self._waiters and self._alive < self.size else None
            if wake is not None:
                self._alive += 1
        if wake is not None:  # someone waits: start its worker rather than let it wait for nothing
            fresh = self._start_counted()
            wake.get_loop().call_soon_threadsafe(_hand_over, wake, fresh, self)

    # -- one call ---------------------------------------------------------------------
    def _heavy_lane(self) -> asyncio.Semaphore:
        loop = asyncio.get_running_loop()
        if self._heavy is None or self._heavy[0] is not loop:  # asyncio primitives belong to one loop
            self._heavy = (loop, asyncio.Semaphore(max(1, self.size - 1)))
        return self._heavy[1]

    async def call(self, fn: Callable, args: tuple, *, deadline: float, max_element_steps: int | None,
                   key: str | None = None, gone: Callable[[], Awaitable[bool]] | None = None,
                   heavy: bool = False):
        """``fn(library, *args)`` in a worker before ``deadline`` (time.monotonic() [s]).

        ``heavy`` calls (:mod:`homewind.api.weight`) run on at most ``size - 1`` workers at once, so
        one worker stays for light ones (with one worker, they simply share it).
        Raises the task's own exception, :class:`PastDeadline`, :class:`ClientGone` or :class:`WorkerDied`.
        """
        if not heavy or self.size < 2:
            return await self._call(fn, args, deadline, max_element_steps, key, gone)
        lane = self._heavy_lane()
        try:
            await asyncio.wait_for(lane.acquire(), max(deadline - time.monotonic(), 0.0))
        except TimeoutError:
            raise PastDeadline() from None
        try:
            return await self._call(fn, args, deadline, max_element_steps, key, gone)
        finally:
            lane.release()

    async def _call(self, fn: Callable, args: tuple, deadline: float, max_element_steps: int | None,
                    key: str | None, gone: Callable[[], Awaitable[bool]] | None):
        worker = await self._acquire(deadline, key)
        seconds = max(deadline - time.monotonic(), 0.0)
        with self._lock:
            self._busy += 1
            # the cores shared among the calls running now: alone, a call's kernel uses every core;
            # with others it takes its share (one joining later oversubscribes only until one ends)
            threads = max(1, self.cores // self._busy)
        try:
            return await self._exchange(worker, fn, args, deadline, seconds, max_element_steps, threads, key, gone)
        finally:
            with self._lock:
                self._busy -= 1

    async def _exchange(self, worker: _Worker, fn: Callable, args: tuple, deadline: float, seconds: float,
                        max_element_steps: int | None, threads: int, key: str | None,
                        gone: Callable[[], Awaitable[bool]] | None):
        loop = asyncio.get_running_loop()
        exchange = self._io.submit(worker.exchange, (fn, args, seconds, max_element_steps, threads))
        reply = asyncio.wrap_future(exchange)
        try:
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise PastDeadline()
                done, _ = await asyncio.wait({reply}, timeout=min(remaining, POLL_S))
                if done:
                    break
                if gone is not None and await gone():
                    raise ClientGone()
        except PastDeadline:  # on a thread of its own: it must not depend on this loop living on
            reply.add_done_callback(_retrieved)
            threading.Thread(target=self._stop_late, args=(worker, exchange), name="homewind-worker-stop",
                             daemon=True).start()
            raise
        except BaseException:  # client gone, or the request task cancelled: nobody wants the answer
            reply.add_done_callback(_retrieved)
            threading.Thread(target=self._discard, args=(worker,), name="homewind-worker-stop", daemon=True).start()
            raise
        try:
            status, value, *rest = reply.result()
        except (EOFError, OSError):
            reason = await loop.run_in_executor(None, worker.death)
            await loop.run_in_executor(None, self._discard, worker)
            raise WorkerDied(reason) from None
        except BaseException:  # the reply arrived but could not be unpickled here: the worker is fine
            self._release(worker)
            raise
        worker.remember(key)
        rss = rest[-1]
        if self.max_rss_bytes and rss > self.max_rss_bytes:
            log.info("retiring analysis worker %d: %.0f MB resident after a call", worker.process.pid, rss / 1e6)
            await loop.run_in_executor(None, self._discard, worker, True)
        else:
            self._release(worker)
        if status == "error":
            exc, trace = value, rest[0]
            exc.__worker_traceback__ = trace  # the API logs it for unexpected errors
            raise exc
        return value

    def _stop_late(self, worker: _Worker, exchange: Future) -> None:
        """After a missed deadline: keep the worker if it stops by itself within GRACE_S, else kill it."""
        try:
            exchange.result(timeout=GRACE_S)
        except Exception:  # still running (TimeoutError), or it died: either way it goes
            self._discard(worker)
        else:
            self._release(worker)

    def shutdown(self) -> None:
        """Stop every worker: idle ones exit, busy ones are killed (the server is going away)."""
        with self._lock:
            self._closed = True
            idle, self._idle = self._idle, []
            busy = self._every.difference(idle)
            self._every = set()
            self._alive -= len(idle)
            waiters, self._waiters = self._waiters, []
        for w in idle:
            w.retire()
        for w in busy:
            w.kill()
        for waiter in waiters:
            waiter.get_loop().call_soon_threadsafe(_fail, waiter)
        self._io.shutdown(wait=False, cancel_futures=True)


def _shutdown_at_exit(ref: weakref.ref) -> None:
    pool = ref()
    if pool is not None and not pool._closed:
        pool.shutdown()


def _retrieved(future: asyncio.Future) -> None:
    """Mark a reply nobody awaits as seen (its EOFError after a kill is expected, not worth a warning)."""
    if not future.cancelled():
        future.exception()


def _hand_over(waiter: asyncio.Future, worker: _Worker, pool: WorkerPool) -> None:
    if waiter.done():  # the waiter gave up between the pop and now: the worker goes back
        pool._release(worker)
    else:
        waiter.set_result(worker)


def _fail(waiter: asyncio.Future) -> None:
    if not waiter.done():
        waiter.set_exception(RuntimeError("the analysis pool is shut down"))
