"""One asyncio lock per key, made on demand and dropped when nobody holds or waits for it.

The upload route holds the lock of "these files, read this way" from its duplicate check to the
insert, so two identical uploads sent at once are one flight: the second waits, then finds the
first (200 ``duplicate: true``); different files never wait on each other. Event-loop only.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager


class KeyLocks:
    """``async with locks.hold(key):`` one holder per key at a time."""

    def __init__(self) -> None:
        self._locks: dict[str, tuple[asyncio.Lock, int]] = {}  # key -> (lock, holders + waiters)

    @asynccontextmanager
    async def hold(self, key: str) -> AsyncIterator[None]:
        lock, users = self._locks.get(key, (None, 0))
        if lock is None:
            lock = asyncio.Lock()
        self._locks[key] = (lock, users + 1)
        try:
            async with lock:
                yield
        finally:
            lock, users = self._locks[key]
            if users == 1:
                del self._locks[key]
            else:
                self._locks[key] = (lock, users - 1)

    def __len__(self) -> int:
        """Keys held or waited for now (0 when idle: nothing is kept)."""
        return len(self._locks)
