"""One structured log line per request (logger ``homewind.access``): JSON with route, status and time.

A pure ASGI middleware, outermost, so the time covers everything (guards, compression) and
refused requests (401, 413) are logged too. ``route`` is the route template
(``/api/flights/{flight_id}/rescue``), which groups requests in a log search where the path
would not; ``ms`` is wall time to the last body byte [ms]. The level comes from
``HOMEWIND_LOG_LEVEL`` (:func:`configure`); uvicorn's own access line is switched off by
``homewind serve`` in favour of this one.
"""

from __future__ import annotations

import json
import logging
import sys
import time

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from homewind.api.echo import PATH_ECHO_CHARS, echo

log = logging.getLogger("homewind.access")
LEVELS = ("critical", "error", "warning", "info", "debug")


class AccessLog:
    """Log ``{"event": "request", "method", "path", "route", "status", "ms", "bytes", "cache"?}`` per request."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or not log.isEnabledFor(logging.INFO):
            await self.app(scope, receive, send)
            return
        start = time.perf_counter()
        seen = {"status": 500, "bytes": 0, "cache": None}

        async def watch(message: Message) -> None:
            if message["type"] == "http.response.start":
                seen["status"] = message["status"]
                for name, value in message.get("headers", []):
                    if name.lower() == b"x-homewind-cache":
                        seen["cache"] = value.decode("latin-1")
            elif message["type"] == "http.response.body":
                seen["bytes"] += len(message.get("body", b""))
            await send(message)

        try:
            await self.app(scope, receive, watch)
        finally:
            route = scope.get("route")
            path = scope["path"]  # an absurd path is cut as in error messages (api.errors.echo)
            line = {"event": "request", "method": scope["method"],
                    "path": path if len(path) <= PATH_ECHO_CHARS else echo(path, PATH_ECHO_CHARS, quote=False),
                    "route": getattr(route, "path", None), "status": seen["status"],
                    "ms": round((time.perf_counter() - start) * 1e3, 1), "bytes": seen["bytes"]}
            if seen["cache"]:
                line["cache"] = seen["cache"]
            log.info(json.dumps(line, separators=(",", ":")))


def configure(level: str) -> None:
    """Send the ``homewind`` loggers to stderr at ``level`` (one of :data:`LEVELS`), one message per line."""
    logger = logging.getLogger("homewind")
    logger.setLevel(level.upper())
    if not any(getattr(h, "homewind", False) for h in logger.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))
        handler.homewind = True  # ours: configure() twice adds no second handler
        logger.addHandler(handler)
    logger.propagate = False
