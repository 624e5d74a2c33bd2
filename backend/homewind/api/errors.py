"""The ONE place where errors become HTTP responses.

Every error, ours or FastAPI's, gets the body ``{"error": {"code", "message", "file"?,
"line"?, "column"?, ...}}``:

=============================  ======  =====================
exception                      status  code
=============================  ======  =====================
ParseError / RawFlightRecord   400     parse_error / raw_flight_record (422 when it names a
                                       request field: a bad ``mapping`` or ``request`` JSON)
RequestError                   422     invalid_request
LimitExceeded                  413     limit_exceeded
NotFound                       404     not_found
Conflict (API only)            409     conflict
Unauthorized (API only)        401     unauthorized
AnalysisTimeout (API only)     504     analysis_timeout
WorkerFailed (API only)        500     worker_died (the worker process computing it died)
ClusterUnavailable             503     cluster_unavailable (HOMEWIND_DASK_SCHEDULER does not answer)
ClientDisconnected (API only)  499     client_disconnected (nobody reads it: for the access log)
FastAPI validation             422     invalid_request (with ``field``)
Starlette HTTPException        as is   not_found / method_not_allowed / http_<status>
anything else                  500     internal_error, no stack trace in the body
=============================  ======  =====================
"""

from __future__ import annotations

import logging
import re

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from homewind.api.echo import MAX_MESSAGE_CHARS, PATH_ECHO_CHARS, echo
from homewind.errors import (
    ClusterUnavailable,
    HomewindError,
    LimitExceeded,
    NotFound,
    ParseError,
    RequestError,
)

log = logging.getLogger("homewind.api")

# Form/JSON fields whose content is parsed as a request (not a file): a ParseError naming one
# of these is the client's request being malformed, i.e. 422 rather than 400.
REQUEST_FIELDS = frozenset({"request", "mapping", "anemometer_order"})
def _capped(message: str) -> str:
    return message if len(message) <= MAX_MESSAGE_CHARS else message[:MAX_MESSAGE_CHARS] + "…"


class Conflict(HomewindError):
    """The resource exists but cannot give what was asked (e.g. GeoJSON of a stripped flight)."""

    code = "conflict"


class Unauthorized(HomewindError):
    """A write without the right bearer token while ``HOMEWIND_API_TOKEN`` is set."""

    code = "unauthorized"


class AnalysisTimeout(HomewindError):
    """An analysis ran longer than ``HOMEWIND_ANALYSIS_TIMEOUT_S``."""

    code = "analysis_timeout"


class WorkerFailed(HomewindError):
    """The worker process computing the request died (a crash, the OOM killer); it was replaced."""

    code = "worker_died"


class ClientDisconnected(HomewindError):
    """The client went away while its analysis ran; the work was stopped."""

    code = "client_disconnected"


_STATUS: tuple[tuple[type[HomewindError], int], ...] = (
    (ParseError, 400),
    (RequestError, 422),
    (LimitExceeded, 413),
    (NotFound, 404),
    (Conflict, 409),
    (Unauthorized, 401),
    (AnalysisTimeout, 504),
    (WorkerFailed, 500),
    (ClusterUnavailable, 503),
    (ClientDisconnected, 499),  # nginx's "client closed request": no client reads it
)


def status_for(exc: HomewindError) -> int:
    """HTTP status of one of our errors."""
    if isinstance(exc, ParseError) and exc.file in REQUEST_FIELDS:
        return 422
    for cls, status in _STATUS:
        if isinstance(exc, cls):
            return status
    return 400  # a HomewindError nobody mapped yet is still the client's input, never a 500


def error_body(code: str, message: str, **extra) -> dict:
    """``{"error": {...}}`` with ``None`` extras left out."""
    err = {"code": code, "message": _capped(message)}
    err.update({k: v for k, v in extra.items() if v is not None})
    return {"error": err}


def error_response(exc: HomewindError) -> JSONResponse:
    """The JSON response for one of our errors."""
    headers = {"WWW-Authenticate": "Bearer"} if isinstance(exc, Unauthorized) else None
    body = exc.to_dict()
    body["message"] = _capped(str(body.get("message", "")))
    return JSONResponse({"error": body}, status_code=status_for(exc), headers=headers)


async def _homewind_handler(request: Request, exc: HomewindError) -> JSONResponse:
    return error_response(exc)


async def _http_handler(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    codes = {400: "bad_request", 404: "not_found", 405: "method_not_allowed", 413: "limit_exceeded"}
    code = codes.get(exc.status_code, f"http_{exc.status_code}")
    message = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
    if exc.status_code == 404 and message == "Not Found":
        message = f"no route {request.method} {echo(request.url.path, PATH_ECHO_CHARS, quote=False)}"
    headers = exc.headers
    if exc.status_code == 405:
        allowed = _allowed_methods(request)
        if allowed:  # every route of this path, not only the first one the router tried (GET and POST /api/flights)
            headers = {**(headers or {}), "Allow": allowed}
    return JSONResponse(error_body(code, message), status_code=exc.status_code, headers=headers)


HTTP_METHODS = {"GET", "POST", "PUT", "PATCH", "DELETE"}


def _allowed_methods(request: Request) -> str:
    """The methods the API documents for the request's path (its OpenAPI paths), for the ``Allow`` of a 405."""
    try:
        paths = request.app.openapi().get("paths", {})
    except Exception:  # never let the header break the error answer
        return ""
    for template, item in paths.items():
        pattern = "".join("[^/]+" if part.startswith("{") else re.escape(part)
                          for part in re.split(r"(\{[^/{}]+\})", template))
        if re.fullmatch(pattern, request.url.path):
            return ", ".join(sorted(m.upper() for m in item if m.upper() in HTTP_METHODS))
    return ""


def _loc_field(loc) -> str:
    # ("body", "draws") -> "draws"; ("query", "max_points") -> "max_points"
    parts = [str(p) for p in loc if p not in ("body", "query", "path", "header")]
    return ".".join(parts) or ".".join(str(p) for p in loc)


def _body_message(err: dict) -> str | None:
    """A sentence for an error about the JSON body as a whole (FastAPI's own texts name no field)."""
    loc = tuple(err.get("loc", ()))
    if err.get("type") == "json_invalid":
        where = f" (at character {loc[1]})" if len(loc) > 1 else ""
        return f"the request body is not valid JSON: {(err.get('ctx') or {}).get('error', 'decode error')}{where}"
    if loc == ("body",) and err.get("type") == "missing":
        return "the request body is missing: send a JSON object ({} takes every default)"
    if loc == ("body",):
        return "the request body must be a JSON object"
    return None


async def _validation_handler(request: Request, exc: RequestValidationError) -> JSONResponse:
    errors = exc.errors()
    first = errors[0] if errors else {"loc": (), "msg": "invalid request"}
    whole = _body_message(first)
    if whole is not None:
        return JSONResponse(error_body("invalid_request", whole, field="body"), status_code=422)
    field = _loc_field(first.get("loc", ()))
    message = f"{field}: {first.get('msg', 'invalid value')}" if field else str(first.get("msg"))
    if len(errors) > 1:
        message += f" (and {len(errors) - 1} more)"
    details = [{"field": _loc_field(e.get("loc", ())), "message": str(e.get("msg"))} for e in errors]
    return JSONResponse(error_body("invalid_request", message, field=field, details=details), status_code=422)


async def _unexpected_handler(request: Request, exc: Exception) -> JSONResponse:
    # Logged server-side with the traceback; the client only learns that it was our fault.
    log.exception("unexpected error on %s %s", request.method, request.url.path)
    trace = getattr(exc, "__worker_traceback__", None)
    if trace:  # raised in a worker process: its traceback is the one that says where
        log.error("the worker's traceback:\n%s", trace)
    return JSONResponse(
        error_body("internal_error", "internal server error; the server log has the details"), status_code=500
    )


def install(app: FastAPI) -> None:
    """Register every handler on ``app``."""
    app.add_exception_handler(HomewindError, _homewind_handler)
    app.add_exception_handler(StarletteHTTPException, _http_handler)
    app.add_exception_handler(RequestValidationError, _validation_handler)
    app.add_exception_handler(Exception, _unexpected_handler)
