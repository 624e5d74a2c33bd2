"""A small LRU of rendered analysis responses, keyed by (kind, flight id, canonical request).

Analyses are deterministic given the stored flight (immutable once stored, ids never
reused) and the request (which carries the seed), so a repeated request - the dashboard
toggling back to a setting it showed a moment ago - can be answered from memory. Callers
check that the flight still exists before looking here, and requests that depend on the
rest of the library (lasso ``train="library"``) are never cached.

Identical requests that arrive while the first is still computing wait for that one
computation (:meth:`ResultCache.fetch`) instead of each taking a worker: sixteen
dashboards asking for the same thing cost one analysis.
"""

from __future__ import annotations

import asyncio
import json
import threading
from collections import OrderedDict
from collections.abc import Awaitable, Callable


class ResultCache:
    """Up to ``size`` rendered JSON bodies (bytes); ``size`` 0 disables the cache."""

    def __init__(self, size: int):
        self.size = size
        self._items: OrderedDict[str, bytes] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0
        self._inflight: dict[str, asyncio.Future] = {}  # touched on the event loop only
        self._sharers: dict[str, int] = {}  # requests waiting on another's computation, per key

    @staticmethod
    def key(kind: str, flight_id: str, request: dict) -> str:
        """Canonical key: the same request written in another key order is the same entry."""
        return f"{kind}:{flight_id}:{json.dumps(request, sort_keys=True, separators=(',', ':'))}"

    def get(self, key: str) -> bytes | None:
        """The cached body, or None."""
        with self._lock:
            body = self._items.get(key)
            if body is None:
                self.misses += 1
                return None
            self._items.move_to_end(key)
            self.hits += 1
            return body

    def peek(self, key: str) -> bytes | None:
        """The cached body or None, without counting a hit or a miss (a reader that may compute anyway)."""
        with self._lock:
            return self._items.get(key)

    def put(self, key: str, body: bytes) -> None:
        """Remember ``body``; evicts the least recently used entries beyond ``size``."""
        if self.size <= 0:
            return
        with self._lock:
            self._items[key] = body
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                self._items.popitem(last=False)

    def sharers(self, key: str | None) -> int:
        """How many requests wait on the computation of ``key`` that another request started."""
        return self._sharers.get(key, 0) if key is not None else 0

    async def fetch(self, key: str, make: Callable[[], Awaitable[bytes]]) -> tuple[bytes, str]:
        """(body, "hit" | "shared" | "miss"): from the cache, from an identical request in flight, or ``make()``."""
        body = self.get(key)
        if body is not None:
            return body, "hit"
        running = self._inflight.get(key)
        if running is not None:
            self._sharers[key] = self._sharers.get(key, 0) + 1
            try:
                return await asyncio.shield(running), "shared"
            finally:
                self._sharers[key] -= 1
                if not self._sharers[key]:
                    del self._sharers[key]
        future = asyncio.get_running_loop().create_future()
        self._inflight[key] = future
        try:
            body = await make()
        except asyncio.CancelledError:
            future.cancel()
            raise
        except BaseException as exc:
            future.set_exception(exc)  # the waiting requests get the same error (404, 422, 504, ...)
            future.exception()  # retrieved: no "exception was never retrieved" warning without waiters
            raise
        finally:
            self._inflight.pop(key, None)
        future.set_result(body)
        self.put(key, body)
        return body, "miss"
