"""Rescue requests that arrive as text (a form field, a query parameter): parsed and validated as JSON bodies are.

``POST /api/analyze`` takes the request as a form field and ``GET .../export``/``.../report``
as a query parameter (``request=<JSON>``, URL-encoded), so a link can carry everything the
screen used. Both go through :class:`~homewind.api.schemas.RescueRequest`, so they refuse
exactly what a JSON body would, with the field named ``request.<key>``.
"""

from __future__ import annotations

import json

from pydantic import ValidationError

from homewind.api.schemas import RescueRequest
from homewind.errors import RequestError


def validated(obj: object, field: str = "request") -> dict:
    """A rescue request (dict) checked by :class:`RescueRequest`; the keys the client set."""
    if not isinstance(obj, dict):
        raise RequestError("expected a JSON object (the rescue request)", field=field)
    try:
        return RescueRequest.model_validate(obj).as_request()
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join([field, *(str(p) for p in err["loc"])])
        raise RequestError(err["msg"], field=where) from None  # RequestError prefixes the field itself


def parse_text(raw: str, field: str = "request") -> dict:
    """A rescue request given as JSON text; malformed JSON names the line and column."""
    try:
        obj = json.loads(raw)
    except json.JSONDecodeError as exc:
        raise RequestError(f"{field} is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}",
                           field=field) from None
    return validated(obj, field)
