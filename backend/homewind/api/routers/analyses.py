"""Analyses over HTTP: presets (and the defaults table), rescue, α/β sweep, loss sweep, evaluate, analyze.

Every result carries a ``bundle`` (:mod:`homewind.service.bundle`): what is needed to
reproduce it exactly (the sha256 of the inputs and how they were loaded, the request as
sent and as run, the resolved scenario, the seed and the Homewind version). The service
functions are deterministic given those; ``POST /api/replay`` checks it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated

from fastapi import APIRouter, Body, Depends, Request
from starlette.concurrency import run_in_threadpool

from homewind.api.cache import ResultCache
from homewind.api.jsonable import RenderedJSON, dumps
from homewind.api.models import (
    AnalyzeResponse,
    EvaluateResult,
    LossSweepResult,
    Presets,
    RescueResult,
    SweepResult,
)
from homewind.api.openapi import bearer
from homewind.api.requests import validated
from homewind.api.routers.flights import ANALYZE_BODY
from homewind.api.runner import disconnected
from homewind.api.schemas import (
    ERROR_RESPONSES,
    LOSS_SWEEP_EXAMPLES,
    METHODS,
    RESCUE_EXAMPLES,
    SWEEP_EXAMPLES,
    EvaluateRequest,
    LossSweepRequest,
    RescueRequest,
    SweepRequest,
)
from homewind.api.state import AppState, State
from homewind.api.storage import Library
from homewind.api.uploads import UploadForm, load_upload, read_upload
from homewind.api.weight import is_heavy
from homewind.core.scenario import PRESETS, field_list, preset_defaults
from homewind.service import bundle as bundles
from homewind.service import rescue as rescue_service
from homewind.service.flights import analyze_summary

router = APIRouter(tags=["analyses"])
WRITE = [Depends(bearer)]


def input_record(library: Library, flight_id: str, row: dict | None = None) -> dict:
    """How one stored flight entered the analysis: id, name, sha256 of its inputs, load options.

    ``row``: the flight's library row when the caller has it already (one query fewer)."""
    row = library.get_row(flight_id) if row is None else row
    return bundles.input_record(row["name"], row["sha256"], library.get_load_params(flight_id), flight_id=flight_id,
                                location_stripped=row["location_stripped"], parser_version=row["parser_version"])


def training_library(library: Library, request: dict, exclude: str | None):
    """The other flights with airflow and their input records when lasso trains on the library, else ()."""
    wants = request.get("lasso_train") == "library" and "lasso" in (request.get("methods") or METHODS)
    if not wants:
        return (), None
    ids = library.airflow_flight_ids(exclude=exclude)
    return [library.load_flight(i) for i in ids], [input_record(library, i) for i in ids]


@router.get("/api/presets", operation_id="get_presets", response_model=Presets)
async def presets() -> dict:
    """Scenario defaults per preset, the field list (name, kind, unit, bounds/choices, doc), the method
    ids, and the defaults table every door uses (draws, seed, methods, the loss-time rule)."""
    return {
        "presets": {name: preset_defaults(name) for name in PRESETS},
        "fields": field_list(),
        "methods": list(METHODS),
        "defaults": rescue_service.defaults_table(),
    }


RUNS: dict[str, tuple[Callable[..., dict], bool]] = {  # kind -> (service function, trains lasso on the library)
    "rescue": (rescue_service.run_rescue, True),
    "sweep": (rescue_service.run_sweep, False),
    "loss-sweep": (rescue_service.run_loss_sweep, True),
}


def cache_key(kind: str, flight_id: str, req: dict) -> str | None:
    """The result cache's key of one flight's ``kind`` analysis, or None when it is not cached: a LASSO
    trained on the library depends on the other flights too. The exports and the report look the rescue
    up by the same key."""
    if req.get("lasso_train") == "library" and RUNS[kind][1]:
        return None
    return ResultCache.key(kind, flight_id, req)


def flight_result(lib: Library, kind: str, flight_id: str, req: dict) -> dict:
    """The ``kind`` analysis of one stored flight, with its bundle. CPU-bound."""
    run, trains = RUNS[kind]
    flight = lib.load_flight(flight_id)
    training, training_inputs = training_library(lib, req, exclude=flight_id) if trains else ((), None)
    result = run(flight, req, library=training) if trains else run(flight, req)
    result["bundle"] = bundles.make_bundle(kind, req, result, [input_record(lib, flight_id)], training_inputs)
    return result


def flight_task(lib: Library, kind: str, flight_id: str, req: dict) -> bytes:
    """:func:`flight_result` rendered as JSON: the task a worker runs."""
    return dumps(flight_result(lib, kind, flight_id, req))


async def _flight_analysis(state: AppState, request: Request, kind: str, flight_id: str, req: dict) -> RenderedJSON:
    """One stored flight through ``kind`` on a worker, with its bundle, or from the result cache.

    The flight's existence is checked first, so a deleted flight is a 404 even when its
    results are still cached. ``X-Homewind-Cache: hit|shared|miss|off`` says what happened.
    """
    await run_in_threadpool(state.library.get_row, flight_id)
    key = cache_key(kind, flight_id, req)
    cache = None if key is None else state.results

    async def make() -> bytes:
        return await state.runner.run(flight_task, kind, flight_id, req, what=f"the {kind}", key=flight_id,
                                      gone=disconnected(request, cache, key), heavy=is_heavy(kind, req))

    if cache is None:  # library training depends on the other flights
        return RenderedJSON(await make(), headers={"X-Homewind-Cache": "off"})
    body, how = await cache.fetch(key, make)
    return RenderedJSON(body, headers={"X-Homewind-Cache": how})


@router.post("/api/flights/{flight_id}/rescue", operation_id="rescue_flight", response_model=RescueResult,
             responses=ERROR_RESPONSES, dependencies=WRITE)
async def rescue(flight_id: str, body: Annotated[RescueRequest, Body(openapi_examples=RESCUE_EXAMPLES)],
                 state: State, request: Request) -> RenderedJSON:
    """Fly every requested return method home from the GNSS loss: figures per method, routes, every
    draw's landing, the resolved scenario and the reproducibility ``bundle``."""
    return await _flight_analysis(state, request, "rescue", flight_id, body.as_request())


@router.post("/api/flights/{flight_id}/sweep", operation_id="sweep_flight", response_model=SweepResult,
             responses=ERROR_RESPONSES, dependencies=WRITE)
async def sweep(flight_id: str, body: Annotated[SweepRequest, Body(openapi_examples=SWEEP_EXAMPLES)],
                state: State, request: Request) -> RenderedJSON:
    """The wpm α/β sweep: median landing error [m] per (α, β) cell, the paper's four settings, the
    α + β = 1 line, and the ``bundle``."""
    return await _flight_analysis(state, request, "sweep", flight_id, body.as_request())


@router.post("/api/flights/{flight_id}/loss-sweep", operation_id="loss_sweep_flight", response_model=LossSweepResult,
             responses=ERROR_RESPONSES, dependencies=WRITE)
async def loss_sweep(flight_id: str, body: Annotated[LossSweepRequest, Body(openapi_examples=LOSS_SWEEP_EXAMPLES)],
                     state: State, request: Request) -> RenderedJSON:
    """Every requested method from many GNSS-loss moments (DESIGN §6.1): per moment and over the
    moments (e/D median and p90, share within 20 m), and the ``bundle``."""
    return await _flight_analysis(state, request, "loss-sweep", flight_id, body.as_request())


def evaluate_task(lib: Library, ids: list[str], req: dict, scheduler: str | None = None,
                  connect_timeout_s: float | None = None) -> bytes:
    """The evaluation of stored flights ``ids``, with its bundle, as JSON: the task a worker runs.

    ``scheduler`` (``HOMEWIND_DASK_SCHEDULER``): one Dask task per flight on that cluster, whose
    workers read the stored arrays from this data dir (service.fleet); the same numbers.
    ``connect_timeout_s`` (``HOMEWIND_DASK_CONNECT_TIMEOUT_S``): how long that scheduler may take to answer
    (None: service.fleet.CONNECT_TIMEOUT_S)."""
    # the flights as they are now: what a DELETE during the work removes is still this evaluation's input
    rows = [lib.get_row(i) for i in ids]
    names = [r["name"] for r in rows]
    records = [input_record(lib, i, r) for i, r in zip(ids, rows, strict=True)]
    if scheduler:
        from homewind.service.fleet import StoredFlightSpec, evaluate_paths

        specs = [StoredFlightSpec(n, str(lib.data_dir), str(lib.db_path), i) for n, i in zip(names, ids, strict=True)]
        result = evaluate_paths(specs, req, scheduler=scheduler, connect_timeout_s=connect_timeout_s)
    else:
        result = rescue_service.run_evaluate([(n, lib.load_flight(i)) for n, i in zip(names, ids, strict=True)], req)
    for entry, flight_id in zip(result.get("flights", []), ids, strict=False):
        entry.setdefault("flight_id", flight_id)
    result["bundle"] = bundles.make_bundle("evaluate", req, result, records)
    return dumps(result)


@router.post("/api/evaluate", operation_id="evaluate_flights", response_model=EvaluateResult,
             responses=ERROR_RESPONSES, dependencies=WRITE)
async def evaluate(body: EvaluateRequest, state: State, request: Request) -> RenderedJSON:
    """A batch over stored flights, per flight and pooled; lasso trains leave-one-flight-out on the
    other flights (``lasso_train`` defaults to "library" here). ``loss_sweep`` = N flies each flight
    from N loss moments."""
    ids = list(dict.fromkeys(body.flight_ids))  # a flight named twice is evaluated once
    return RenderedJSON(await state.runner.run(evaluate_task, ids, body.as_request(), state.settings.dask_scheduler,
                                               state.settings.dask_connect_timeout_s,
                                               what="the evaluation", gone=disconnected(request), heavy=True))


def analyze_task(lib: Library, form: UploadForm, req: dict | None) -> bytes:
    """Parse an upload, summarise it and (with ``req``) rescue it, nothing stored: the task a worker runs."""
    flight = load_upload(form)
    out = {"summary": analyze_summary(flight), "rescue": None}
    if req is not None:
        training, training_inputs = training_library(lib, req, exclude=None)
        result = rescue_service.run_rescue(flight, req, library=training)
        inputs = [bundles.input_record(form.log_name, form.inputs(), form.load_params())]
        result["bundle"] = bundles.make_bundle("rescue", req, result, inputs, training_inputs)
        out["rescue"] = result
    return dumps(out)


@router.post("/api/analyze", operation_id="analyze_upload", response_model=AnalyzeResponse,
             responses=ERROR_RESPONSES, openapi_extra=ANALYZE_BODY, dependencies=WRITE)
async def analyze(request: Request, state: State) -> RenderedJSON:
    """Upload + optional ``request`` form field (the rescue request as JSON text); nothing is stored.
    ``{"summary", "rescue": result | null}``."""
    form = await read_upload(request, max_rows=state.settings.max_rows)
    req = validated(form.request) if form.request is not None else None
    return RenderedJSON(await state.runner.run(analyze_task, form, req, what="the analysis",
                                               gone=disconnected(request)))
