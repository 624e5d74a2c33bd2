"""The flight library over HTTP: upload, list, get, delete, downsampled series."""

from __future__ import annotations

import copy

import numpy as np
from fastapi import APIRouter, Depends, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from homewind.api.cache import ResultCache
from homewind.api.downsample import track_indices
from homewind.api.jsonable import NumericJSONResponse, RenderedJSON, dumps
from homewind.api.localtime import place_and_time
from homewind.api.models import FlightList, FlightWithSummary, Series
from homewind.api.openapi import bearer
from homewind.api.runner import disconnected
from homewind.api.schemas import ERROR_RESPONSES
from homewind.api.state import State
from homewind.api.storage import Library, input_shas
from homewind.api.uploads import UploadForm, load_upload, read_upload
from homewind.core import checks
from homewind.core.forward import gnss_track, reconstruct
from homewind.flight import Flight
from homewind.service.defaults import AIRFLOW_CHOICES, UTC_OFFSET_MAX_H
from homewind.service.flights import analyze_summary, strip_location

router = APIRouter(tags=["flights"])
WRITE = [Depends(bearer)]

SERIES_DECIMALS = 3  # series values are rounded to 1e-3 (m, s, m/s, deg)

LOCATION_HEADER = {"description": "/api/flights/{id} of the flight", "schema": {"type": "string"}}

# The multipart body FastAPI cannot infer (we parse the form ourselves, within the limits).
UPLOAD_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "required": ["log"],
                    "properties": {
                        "log": {"type": "string", "format": "binary", "description": "DJI CSV or mapped CSV"},
                        "anemometer": {"type": "string", "format": "binary", "description": "TriSonica log"},
                        "name": {"type": "string", "maxLength": 200},
                        "mapping": {"type": "string", "description": "preset name or JSON column mapping"},
                        "clock_offset_s": {"type": "number", "description": "[s] added to the anemometer clock"},
                        "orientuv": {"type": "string", "enum": ["std", "ati", "otsm"]},
                        "airflow": {"type": "string", "enum": list(AIRFLOW_CHOICES),
                                    "description": "auto = the anemometer where one flew, else the wind from the "
                                                   "attitude; attitude = the wind from the attitude even then; "
                                                   "none = no airflow"},
                        "utc_offset_h": {"type": "number", "minimum": -UTC_OFFSET_MAX_H, "maximum": UTC_OFFSET_MAX_H,
                                         "description": "[h] zone of the log's local wall clock (FlightReader, "
                                                        "TXTlogToCSV): its UTC start is then known"},
                        "strip_location": {"type": "boolean", "description": "keep only local north/east"},
                        "anemometer_order": {"type": "string", "description": "untagged field order, e.g. S,D,U,V,W,T"},
                        "anemometer_rate_hz": {"type": "number", "description": "[Hz] rate of lines without a clock"},
                        "anemometer_start_utc": {"type": "string",
                                                 "description": "ISO-8601 time of the first line without a clock"},
                    },
                },
                # the bundled sample's files are the example (samples/steady/flight.csv + anemometer.txt)
                "encoding": {"log": {"contentType": "text/csv"}, "anemometer": {"contentType": "text/plain"}},
            }
        },
    }
}
# /api/analyze takes the same form plus the rescue request as JSON text
ANALYZE_BODY = copy.deepcopy(UPLOAD_BODY)
ANALYZE_BODY["requestBody"]["content"]["multipart/form-data"]["schema"]["properties"]["request"] = {
    "type": "string", "description": 'the rescue request as JSON text, e.g. {"preset": "paper", "draws": 1}'}


def ingest(lib: Library, form: UploadForm) -> tuple[Flight, dict, dict]:
    """Parse an upload, summarise it, strip the location when asked, and find its home point and time
    zone (the zone finder lives in the workers, loaded once by their forkserver): the task a worker runs."""
    flight = load_upload(form)
    # summarised before stripping: the figures are the same, and the checks may want lat/lon
    summary = analyze_summary(flight)
    if form.strip_location:
        flight = strip_location(flight)
    return flight, summary, place_and_time(flight)


@router.post(
    "/api/flights",
    status_code=201,
    operation_id="upload_flight",
    response_model=FlightWithSummary,
    responses={201: {"description": "stored: the new flight and its summary, `duplicate: false`",
                     "headers": {"Location": LOCATION_HEADER}},
               200: {"model": FlightWithSummary,
                     "description": "already in the library: the stored flight, `duplicate: true`, nothing added",
                     "headers": {"Location": LOCATION_HEADER}},
               **ERROR_RESPONSES},
    openapi_extra=UPLOAD_BODY,
    dependencies=WRITE,
)
async def upload_flight(request: Request, state: State) -> NumericJSONResponse:
    """Upload a flight log (+ optional anemometer log); stored atomically. 201 ``{"flight", "summary"}``
    with ``Location: /api/flights/{id}``.

    **Duplicates**: when the library already holds a flight made from the same files (same sha256 of
    the log and of the anemometer log, or neither) read with the same options (mapping, anemometer
    clock offset, axes, rate, field order, start, ``strip_location``; the name does not count),
    nothing is stored: **200** with that flight, its summary and ``"duplicate": true``, and
    ``Location`` pointing at it. A re-read of the same file with another mapping is a new flight.

    ``strip_location=true`` keeps only the local north/east GNSS track: lat/lon, the absolute
    start time and the original files are not stored (their sha256 are).
    """
    form = await read_upload(request, max_rows=state.settings.max_rows)
    shas = await run_in_threadpool(input_shas, form.inputs())  # hashed once: the lock, the check, the insert
    # from the duplicate check to the insert, one upload of these files read this way at a time: the same
    # file sent twice at once is one flight (the second waits, then finds the first), never two
    async with state.uploads.hold(Library.upload_key(shas, form.load_params(), form.strip_location)):
        existing = await run_in_threadpool(state.library.find_duplicate, shas, form.load_params(),
                                           form.strip_location)
        if existing is not None:
            # already in the library (same sha256, read the same way): the stored flight, not a copy
            summary = await run_in_threadpool(state.library.get_summary, existing["id"])
            return NumericJSONResponse({"flight": existing, "summary": summary, "duplicate": True}, status_code=200,
                                       headers={"Location": f"/api/flights/{existing['id']}"})
        flight, summary, place = await state.runner.run(ingest, form, what="parsing the upload",
                                                        gone=disconnected(request), hint="send a smaller file")
        row = await run_in_threadpool(
            state.library.add_flight,
            flight,
            name=form.name or form.log_name,
            inputs=form.inputs(),
            summary=summary,
            load_params=form.load_params(),
            keep_originals=not form.strip_location,
            location_stripped=form.strip_location,
            place=place,
            shas=shas,
        )
    return NumericJSONResponse({"flight": row, "summary": summary, "duplicate": False}, status_code=201,
                               headers={"Location": f"/api/flights/{row['id']}"})


@router.get("/api/flights", operation_id="list_flights", response_model=FlightList)
async def list_flights(state: State) -> NumericJSONResponse:
    """Every flight row, oldest first: ``{"flights": [row, ...]}``."""
    return NumericJSONResponse({"flights": await run_in_threadpool(state.library.list_rows)})


@router.get("/api/flights/{flight_id}", operation_id="get_flight", response_model=FlightWithSummary,
            responses=ERROR_RESPONSES)
async def get_flight(flight_id: str, state: State) -> NumericJSONResponse:
    """One flight: ``{"flight": row, "summary": analyze_summary}`` (as returned by the upload)."""

    def fetch():
        return {"flight": state.library.get_row(flight_id), "summary": state.library.get_summary(flight_id),
                "duplicate": False}  # the model's field, as the upload's answers carry it

    return NumericJSONResponse(await run_in_threadpool(fetch))


@router.delete("/api/flights/{flight_id}", status_code=204, operation_id="delete_flight", responses=ERROR_RESPONSES,
               dependencies=WRITE)
async def delete_flight(flight_id: str, state: State) -> Response:
    """Delete a flight, its cached arrays and originals no other flight shares. 204."""
    await run_in_threadpool(state.library.delete_flight, flight_id)
    return Response(status_code=204)


def build_series(flight: Flight, summary: dict, max_points: int) -> dict:
    """Series of docs/architecture.md on LTTB indices of the dead-reckoned track. SI units.

    ``wind_*`` [m/s] is w = v + k·a with the flight's calibration k (DESIGN §1, §3.3).
    ``indices`` are the kept sample numbers, ``total_samples`` the flight's length.
    """
    fwd = reconstruct(flight)
    idx = track_indices(fwd.north, fwd.east, max_points)
    track = gnss_track(flight)
    out: dict = {
        "t": flight.t[idx],
        "north": fwd.north[idx],
        "east": fwd.east[idx],
        "up": fwd.up[idx],
        "gnss_north": track[0][idx] if track is not None else None,
        "gnss_east": track[1][idx] if track is not None else None,
        "v_north": flight.v_north[idx],
        "v_east": flight.v_east[idx],
        "v_up": flight.v_up[idx],
        "airflow_north": None,
        "airflow_east": None,
        "wind_north": None,
        "wind_east": None,
        "height": flight.height[idx],
        "yaw": flight.yaw[idx],
    }
    if flight.airflow_north is not None:
        k = (summary.get("airflow") or {}).get("calibration_k") or checks.K_DEFAULT
        wn, we = checks.wind_estimate(flight, float(k))
        valid = flight.airflow_valid[idx]
        out["airflow_north"] = np.where(valid, flight.airflow_north[idx], np.nan)
        out["airflow_east"] = np.where(valid, flight.airflow_east[idx], np.nan)
        out["wind_north"] = np.asarray(wn)[idx]
        out["wind_east"] = np.asarray(we)[idx]
        out["calibration_k"] = float(k)
        out["airflow_source"] = flight.airflow_meta.kind if flight.airflow_meta is not None else "anemometer"
    if flight.dji_wind_north is not None:  # DJI's own estimate: a comparison line, never the truth
        out["dji_wind_north"] = flight.dji_wind_north[idx]
        out["dji_wind_east"] = flight.dji_wind_east[idx]
    if flight.pitch is not None:
        out["pitch"] = flight.pitch[idx]
        out["roll"] = flight.roll[idx]
    for key, value in out.items():
        if isinstance(value, np.ndarray):
            # mm / ms / mm/s are below what the logs resolve; halves the JSON
            out[key] = np.round(value, SERIES_DECIMALS)
    out["loss_time_default_s"] = float(fwd.default_loss_time_s)
    out["indices"] = idx
    out["total_samples"] = flight.samples
    return out


def series_task(lib: Library, flight_id: str, max_points: int) -> bytes:
    """:func:`build_series` of one stored flight as JSON: the task a worker runs."""
    return dumps(build_series(lib.load_flight(flight_id), lib.get_summary(flight_id), max_points))


@router.get("/api/flights/{flight_id}/series", operation_id="get_series", response_model=Series,
            responses=ERROR_RESPONSES)
async def get_series(
    flight_id: str,
    state: State,
    max_points: int = Query(3000, ge=10, le=200_000, description="at most this many samples (LTTB)"),
) -> RenderedJSON:
    """Time series downsampled server-side (LTTB on the track, the same indices for every series)."""

    await run_in_threadpool(state.library.get_row, flight_id)  # 404 first, cached or not
    key = ResultCache.key("series", flight_id, {"max_points": max_points})

    async def make() -> bytes:
        return await state.runner.run(series_task, flight_id, max_points, what="the series", key=flight_id)

    # a pure function of the stored (immutable) flight; own cache, so odd max_points never evict analyses
    body, how = await state.series_cache.fetch(key, make)
    return RenderedJSON(body, headers={"X-Homewind-Cache": how})
