"""Exports of one rescue run: CSV, GeoJSON (RFC 7946), KML; built by :mod:`homewind.service.exports`.

The request is the one ``/rescue`` takes, so α/β, λ, the overrides and the draws travel:

* ``GET /api/flights/{id}/export?format=geojson|csv|kml&request=<JSON>`` for links (the
  dashboard's buttons put the request on screen there, URL-encoded); the older query keys
  ``preset``, ``methods``, ``loss_time_s``, ``seed``, ``draws`` still work and, when given,
  override the same keys of ``request``;
* ``POST /api/flights/{id}/export/{geojson|csv|kml}`` with the request as the JSON body, for
  scripts (one typed operation per format: a generated client gets a FeatureCollection,
  or the text of the file).

Missing keys come from the defaults table, as for ``/rescue``; the rescue itself is the one
``/rescue`` would return (same function, same rounding), so a file holds the numbers the
screen showed. A flight without absolute position (stripped, or no GNSS) has no GeoJSON or
KML: 409 pointing to CSV, which carries local north/east [m].
"""

from __future__ import annotations

import json
from typing import Annotated, Literal

from fastapi import APIRouter, Body, Depends, Query, Request
from fastapi.responses import JSONResponse, Response
from starlette.concurrency import run_in_threadpool

from homewind.api.errors import Conflict
from homewind.api.jsonable import dumps, jsonable
from homewind.api.models import GeoJSONFeatureCollection
from homewind.api.models.base import Preset
from homewind.api.openapi import bearer
from homewind.api.requests import parse_text
from homewind.api.routers.analyses import cache_key, input_record
from homewind.api.runner import disconnected
from homewind.api.schemas import ERROR_RESPONSES, METHODS, RESCUE_EXAMPLES, RescueRequest
from homewind.api.state import AppState, State
from homewind.api.storage import Library
from homewind.api.weight import is_heavy
from homewind.errors import RequestError
from homewind.flight import Flight
from homewind.service import bundle as bundles
from homewind.service import exports as files
from homewind.service.rescue import run_rescue

router = APIRouter(tags=["exports"])
Format = Literal["geojson", "csv", "kml"]
MEDIA = {"geojson": "application/geo+json", "csv": "text/csv; charset=utf-8",
         "kml": "application/vnd.google-earth.kml+xml"}


def query_request(
    request: str | None = Query(None, description="the rescue request as JSON text (URL-encoded), as POST /rescue"),
    preset: Preset | None = Query(None, description="overrides request.preset"),
    methods: str | None = Query(None, description="comma-separated method ids; overrides request.methods"),
    loss_time_s: float | None = Query(None, description="[s]; overrides request.loss_time_s"),
    seed: int | None = Query(None, ge=0, description="overrides request.seed"),
    draws: int | None = Query(None, ge=1, le=2000, description="overrides request.draws"),
) -> dict:
    """The rescue request behind a GET export or report: ``request`` JSON plus the single keys."""
    req = parse_text(request) if request else {}
    for key, value in (("preset", preset), ("loss_time_s", loss_time_s), ("seed", seed), ("draws", draws)):
        if value is not None:
            req[key] = value
    if methods:
        chosen = [m.strip() for m in methods.split(",") if m.strip()]
        bad = [m for m in chosen if m not in METHODS]
        if bad:
            raise RequestError(f"unknown method(s) {', '.join(bad)}; expected {', '.join(METHODS)}", field="methods")
        req["methods"] = chosen
    return req


QueryRequest = Annotated[dict, Depends(query_request)]
BodyRequest = Annotated[RescueRequest, Body(openapi_examples=RESCUE_EXAMPLES)]


def rescue_for(flight: Flight, req: dict, cached: bytes | None = None) -> dict:
    """The rescue an export or a report shows: exactly ``/rescue``'s result. CPU-bound.

    ``cached``: that result as ``/rescue`` rendered it, when the server had it (:func:`cached_rescue`),
    read instead of flying it again: the same numbers, since the service returns JSON-ready values,
    which a JSON round trip keeps exactly.
    """
    if cached is None:
        return run_rescue(flight, req)
    result = json.loads(cached)
    result.pop("bundle", None)  # the rescue route's addition, not part of the service's result
    return result


def require_origin(flight: Flight, flight_id: str) -> tuple[float, float]:
    """(lat, lon) [deg] of home, or Conflict (409) for flights without absolute position."""
    home = files.origin(flight)
    if home is None:
        why = "its location was stripped at upload" if flight.gnss_north is not None else "the log has no GNSS fix"
        raise Conflict(
            f"flight {flight_id} has no absolute position ({why}); GeoJSON and KML need lat/lon: "
            "use format=csv for local north/east metres"
        )
    return home


def cached_rescue(state: AppState, flight_id: str, req: dict) -> bytes | None:
    """The body ``POST /rescue`` cached for this flight and request (the dashboard exports what it shows), or
    None. The request arrives here as the rescue route's does (a validated :class:`RescueRequest`, the GET's
    ``request=`` text through the same model), so the same JSON finds the same key."""
    key = cache_key("rescue", flight_id, req)
    return None if key is None else state.results.peek(key)


def export_task(lib: Library, flight_id: str, fmt: str, req: dict, cached: bytes | None = None) -> bytes | str:
    """The body of the ``fmt`` export of one stored flight and request: the task a worker runs
    (``cached``: the rescue's rendered body, see :func:`rescue_for`)."""
    flight = lib.load_flight(flight_id)
    home = require_origin(flight, flight_id) if fmt != "csv" else None  # before the rescue: refuse fast
    result = rescue_for(flight, req, cached)
    if fmt == "csv":  # local metres only: no metadata block
        return files.to_csv(flight, result)
    row = lib.get_row(flight_id)
    meta = {"flight_id": flight_id, "name": row["name"], "request": req,
            "bundle": bundles.make_bundle("rescue", req, result, [input_record(lib, flight_id, row)])}
    return (files.to_kml(flight, result, home, jsonable(meta)) if fmt == "kml"
            else dumps(files.to_geojson(flight, result, home, meta)))  # already JSON-ready: the fast path


async def export(state: AppState, request: Request, flight_id: str, fmt: str, req: dict) -> Response:
    """The export file of ``fmt`` for one stored flight and request (on an analysis worker)."""
    await run_in_threadpool(state.library.get_row, flight_id)  # 404 before any work
    cached = cached_rescue(state, flight_id, req)
    body = await state.runner.run(export_task, flight_id, fmt, req, cached, what="the export", key=flight_id,
                                  gone=disconnected(request), heavy=cached is None and is_heavy("rescue", req))
    headers = {"Content-Disposition": f'attachment; filename="homewind-{flight_id}.{fmt}"',
               "X-Homewind-Cache": "miss" if cached is None else "hit"}  # "hit": the rescue /rescue had answered
    return Response(body, media_type=MEDIA[fmt], headers=headers)


class GeoJSONResponse(JSONResponse):
    # a JSON response class: FastAPI then documents the model's schema under this media type
    media_type = "application/geo+json"


class CSVResponse(Response):
    media_type = "text/csv"


class KMLResponse(Response):
    # a generated client that does not know this type can map it to application/octet-stream
    # (openapi-python-client: content_type_overrides), as tests/api/test_generated_client.py does
    media_type = "application/vnd.google-earth.kml+xml"


TEXT = {"schema": {"type": "string"}}


@router.get("/api/flights/{flight_id}/export", operation_id="export_flight", response_class=GeoJSONResponse,
            response_model=GeoJSONFeatureCollection,
            responses={200: {"description": "the file (Content-Disposition: attachment): GeoJSON, CSV or KML",
                             "content": {"text/csv": TEXT, KMLResponse.media_type: TEXT}}, **ERROR_RESPONSES})
async def export_get(flight_id: str, req: QueryRequest, state: State, request: Request,
                     format: Annotated[Format, Query(description="geojson (WGS-84), csv (local metres + lat/lon) "
                                                                 "or kml (Google Earth)")] = "geojson") -> Response:
    """The forward, GNSS and return routes as a file, for the request in the query (``request=<JSON>``)."""
    return await export(state, request, flight_id, format, req)


@router.post("/api/flights/{flight_id}/export/geojson", operation_id="export_geojson", response_class=GeoJSONResponse,
             response_model=GeoJSONFeatureCollection, responses=ERROR_RESPONSES, dependencies=[Depends(bearer)])
async def export_geojson(flight_id: str, body: BodyRequest, state: State, request: Request) -> Response:
    """GeoJSON (RFC 7946: [lon, lat], heights above takeoff in the properties) of the rescue for the
    request in the body (the ``/rescue`` request)."""
    return await export(state, request, flight_id, "geojson", body.as_request())


@router.post("/api/flights/{flight_id}/export/csv", operation_id="export_csv", response_class=CSVResponse,
             responses={200: {"description": "long-format CSV: route, method, t_s, north_m, east_m, up_m, lat_deg, "
                                             "lon_deg", "content": {"text/csv": TEXT}}, **ERROR_RESPONSES},
             dependencies=[Depends(bearer)])
async def export_csv(flight_id: str, body: BodyRequest, state: State, request: Request) -> Response:
    """CSV of the rescue for the request in the body."""
    return await export(state, request, flight_id, "csv", body.as_request())


@router.post("/api/flights/{flight_id}/export/kml", operation_id="export_kml", response_class=KMLResponse,
             responses={200: {"description": "KML 2.2 (heights drawn relative to the ground under each point)",
                              "content": {KMLResponse.media_type: TEXT}}, **ERROR_RESPONSES},
             dependencies=[Depends(bearer)])
async def export_kml(flight_id: str, body: BodyRequest, state: State, request: Request) -> Response:
    """KML of the rescue for the request in the body."""
    return await export(state, request, flight_id, "kml", body.as_request())
