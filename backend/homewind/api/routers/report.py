"""``GET|POST /api/flights/{id}/report``: one self-contained HTML page (plotly.js inlined, opens offline).

Contents: the flight facts and forward-phase drift, the request as run (every setting, α/β,
λ and the overrides included), the routes (forward dead-reckoned, GNSS, every return
method's draw 0), landing errors per method, the ground velocity and airflow time series,
and the reproducibility bundle. The request: as for the export (``GET ?request=<JSON>`` or
the POST body); the numbers are ``/rescue``'s for it. The plots use the dashboard's Plotly
configuration (:data:`PLOTLY_CONFIG`): no Plotly logo linking out, no cloud button.
"""

from __future__ import annotations

import html
import json

import numpy as np
import plotly.graph_objects as go
from fastapi import APIRouter, Depends, Request
from fastapi.responses import HTMLResponse
from starlette.concurrency import run_in_threadpool

from homewind import __version__
from homewind.api.downsample import track_indices
from homewind.api.jsonable import jsonable
from homewind.api.openapi import bearer
from homewind.api.routers.analyses import input_record
from homewind.api.routers.exports import BodyRequest, QueryRequest, cached_rescue, rescue_for
from homewind.api.runner import disconnected
from homewind.api.schemas import ERROR_RESPONSES
from homewind.api.state import AppState, State
from homewind.api.storage import Library
from homewind.api.weight import is_heavy
from homewind.core.forward import gnss_track
from homewind.flight import Flight
from homewind.service import bundle as bundles

router = APIRouter(tags=["exports"])

REPORT_POINTS = 4000  # samples per plotted series: keeps the page small, LTTB keeps the shape
# frontend/js/plots/common.js CONFIG, plus the cloud button off (its default is off in plotly.js 4, said here so
# an older plotly.js cannot bring it back): nothing on the page links to a third party
PLOTLY_CONFIG = {
    "responsive": True,
    "displaylogo": False,
    "showSendToCloud": False,
    "modeBarButtonsToRemove": ["select2d", "lasso2d", "toggleSpikelines", "sendDataToCloud"],
    "toImageButtonOptions": {"format": "png", "scale": 2},
}

_CSS = """
body{font-family:system-ui,sans-serif;margin:2rem auto;max-width:1100px;color:#1b1f24;padding:0 1rem}
h1{margin-bottom:.2rem} .muted{color:#57606a} table{border-collapse:collapse;margin:1rem 0}
td,th{border:1px solid #d0d7de;padding:.25rem .6rem;text-align:right} th{background:#f6f8fa}
td.text,th.text{text-align:left} pre{background:#f6f8fa;padding:1rem;overflow:auto;font-size:.8rem}
"""


def _routes_figure(flight: Flight, result: dict) -> go.Figure:
    fig = go.Figure()
    fwd = result["forward"]
    fig.add_scatter(x=fwd["east"], y=fwd["north"], mode="lines", name="forward (dead-reckoned)")
    track = gnss_track(flight)
    if track is not None:
        idx = track_indices(np.nan_to_num(track[0]), np.nan_to_num(track[1]), REPORT_POINTS)
        fig.add_scatter(x=track[1][idx], y=track[0][idx], mode="lines", name="GNSS", line={"dash": "dot"})
    for r in result["results"]:
        if r.get("route"):
            fig.add_scatter(x=r["route"]["east"], y=r["route"]["north"], mode="lines", name=f"return: {r['method']}")
    loss = result["loss"]
    fig.add_scatter(x=[0], y=[0], mode="markers", name="home", marker={"size": 12, "symbol": "star"})
    fig.add_scatter(
        x=[loss["true_east"]], y=[loss["true_north"]], mode="markers", name="GNSS lost", marker={"size": 10, "symbol": "x"}
    )
    fig.update_layout(title="Routes (local frame, metres)", xaxis_title="east [m]", yaxis_title="north [m]", height=600)
    fig.update_yaxes(scaleanchor="x", scaleratio=1)
    return fig


def _errors_figure(result: dict) -> go.Figure:
    fig = go.Figure()
    for r in result["results"]:
        errs = [e for e in r["landings"]["error_m"] if e is not None and np.isfinite(e)]
        fig.add_box(y=errs, name=r["method"], boxpoints="all" if len(errs) <= 50 else "outliers")
    fig.update_layout(title="Landing error per method over the draws", yaxis_title="landing error [m]", height=450)
    return fig


def _series_figure(flight: Flight) -> go.Figure:
    idx = np.unique(np.linspace(0, flight.samples - 1, min(flight.samples, REPORT_POINTS)).astype(int))
    t = flight.t[idx]
    fig = go.Figure()
    fig.add_scatter(x=t, y=flight.v_north[idx], name="v north [m/s]")
    fig.add_scatter(x=t, y=flight.v_east[idx], name="v east [m/s]")
    if flight.airflow_north is not None:
        fig.add_scatter(x=t, y=flight.airflow_north[idx], name="airflow north [m/s]", line={"dash": "dot"})
        fig.add_scatter(x=t, y=flight.airflow_east[idx], name="airflow east [m/s]", line={"dash": "dot"})
    fig.update_layout(title="Ground velocity and airflow", xaxis_title="t [s]", yaxis_title="m/s", height=400)
    return fig


def _fmt(x, digits: int = 2) -> str:
    return "—" if x is None else (f"{x:.{digits}f}" if isinstance(x, float) else html.escape(str(x)))


def _percent(share: float | None) -> str:
    """A share of draws (0–1) as the dashboard writes it: "40 %", "—" when there is none."""
    return "—" if share is None else f"{100 * share:.0f} %"


def _setting(v) -> str:
    return ", ".join(map(str, v)) if isinstance(v, list) else ("null" if v is None else str(v))


def _table(headers: list[str], rows: list[list]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def render_report(flight: Flight, row: dict, summary: dict, result: dict, bundle: dict) -> str:
    """The report page as one HTML string (plotly.js inlined once)."""
    result = jsonable(result)
    figs = [_routes_figure(flight, result), _errors_figure(result), _series_figure(flight)]
    divs = [fig.to_html(full_html=False, include_plotlyjs=(i == 0), config=PLOTLY_CONFIG) for i, fig in enumerate(figs)]
    fwd = summary.get("forward", {})
    facts = _table(
        ["dialect", "samples", "duration [s]", "path [m]", "max distance [m]", "drift max [m]", "drift final [m]"],
        [[row["dialect"], row["samples"], row["duration_s"], fwd.get("path_length_m"), fwd.get("max_distance_m"),
          fwd.get("drift_max_m"), fwd.get("drift_final_m")]],
    )
    methods = _table(
        ["method", "median [m]", "p95 [m]", "max [m]", "≤ 5 m", "≤ 10 m", "≤ 20 m", "finished", "feasible"],
        [[r["method"], r["landing_error_m"]["median"], r["landing_error_m"]["p95"], r["landing_error_m"]["max"],
          *(_percent(r["success_rate"][k]) for k in ("5m", "10m", "20m")), _percent(r["finished_rate"]),
          "yes" if r["feasible"] else "no"] for r in result["results"]],
    )
    ran = bundle["request_resolved"]  # every key after the defaults (service.bundle.make_bundle)
    settings = _table(["setting", "value"], [[k, _setting(v)] for k, v in ran.items() if k != "overrides"]
                      + [[f"override {k}", _setting(v)] for k, v in sorted(ran["overrides"].items())])
    loss = result["loss"]
    warnings = "".join(f"<li>{html.escape(w)}</li>" for w in summary.get("flight", {}).get("warnings", []))
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Homewind report: {html.escape(row['name'])}</title>
<style>{_CSS}</style></head><body>
<h1>Homewind report: {html.escape(row['name'])}</h1>
<p class="muted">Homewind {__version__}, preset {html.escape(str(result['scenario'].get('preset')))},
{result['scenario'].get('draws')} draw(s), seed {result['scenario'].get('seed')}.
GNSS lost at t = {_fmt(loss['time_s'], 1)} s, {_fmt(loss['distance_m'], 1)} m from home
(forward drift {_fmt(loss['forward_drift_m'], 2)} m).</p>
<h2>Flight</h2>{facts}{f'<ul>{warnings}</ul>' if warnings else ''}
<h2>Request</h2><p class="muted">Every setting this report was computed with (the same request on
<code>/rescue</code> gives the same numbers).</p>{settings}
<h2>Return methods</h2>{methods}
{divs[0]}{divs[1]}{divs[2]}
<h2>Reproduce</h2><pre>{html.escape(json.dumps(jsonable(bundle), indent=2))}</pre>
</body></html>"""


def report_task(lib: Library, flight_id: str, req: dict, cached: bytes | None = None) -> str:
    """The report page of one stored flight and request: the task a worker runs (``cached``: see
    ``exports.rescue_for``)."""
    flight = lib.load_flight(flight_id)
    result = rescue_for(flight, req, cached)
    row = lib.get_row(flight_id)
    bundle = bundles.make_bundle("rescue", req, result, [input_record(lib, flight_id, row)])
    return render_report(flight, row, lib.get_summary(flight_id), result, bundle)


async def report(state: AppState, request: Request, flight_id: str, req: dict) -> HTMLResponse:
    """The report page of one stored flight and request (on an analysis worker)."""
    await run_in_threadpool(state.library.get_row, flight_id)  # 404 before any work
    cached = cached_rescue(state, flight_id, req)
    page = await state.runner.run(report_task, flight_id, req, cached, what="the report", key=flight_id,
                                  gone=disconnected(request), heavy=cached is None and is_heavy("rescue", req))
    return HTMLResponse(page, headers={"Content-Disposition": f'inline; filename="homewind-{flight_id}.html"',
                                       "X-Homewind-Cache": "miss" if cached is None else "hit"})


REPORT_RESPONSES = {200: {"description": "a self-contained HTML page", "content": {"text/html": {
    "schema": {"type": "string"}}}}, **ERROR_RESPONSES}


@router.get("/api/flights/{flight_id}/report", operation_id="report_flight", response_class=HTMLResponse,
            responses=REPORT_RESPONSES)
async def report_get(flight_id: str, req: QueryRequest, state: State, request: Request) -> HTMLResponse:
    """A self-contained HTML report of one rescue run, for the request in the query (``request=<JSON>``)."""
    return await report(state, request, flight_id, req)


@router.post("/api/flights/{flight_id}/report", operation_id="report_flight_post", response_class=HTMLResponse,
             responses=REPORT_RESPONSES, dependencies=[Depends(bearer)])
async def report_post(flight_id: str, body: BodyRequest, state: State, request: Request) -> HTMLResponse:
    """The same report for the request in the body (the ``/rescue`` request)."""
    return await report(state, request, flight_id, body.as_request())
