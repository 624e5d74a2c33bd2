"""Rescue, sweep, loss-sweep and evaluate runs for the CLI and the API: request dict in, JSON-ready dict out.

Request and result shapes are the contract of docs/architecture.md. Decisions recorded
here: :data:`DEFAULTS` is the one defaults table (draws 100, seed 0, every method, the loss
at the farthest point, preset ``physical``): the CLI, the API, the exports and the dashboard
(which reads it from ``GET /api/presets``) all fill a missing key from it, so a request
gives the same numbers at every door; route and forward ``t`` are flight
time [s] (the return clock plus t0), so the return continues the forward plot's time
axis; routes (draw 0, true path) and the forward phase are downsampled to at most
2000 points; positions are rounded to the millimetre; NaN becomes None. Unknown
request keys or bad values raise ``RequestError(field=...)``. A loss sweep is bounded
to ``instants × draws`` ≤ :data:`MAX_INSTANT_DRAWS` (every method flies that many runs).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from datetime import date, datetime
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from homewind.core import losssweep
from homewind.core.evaluate import Settings as EvaluateSettings
from homewind.core.evaluate import evaluate_settings
from homewind.core.methods import METHODS
from homewind.core.plan import MethodParams, MethodRun, Prepared, prepare, run_methods
from homewind.core.scenario import PRESETS, resolve_scenario
from homewind.core.sweep import ALPHA_GRID, BETA_GRID, parse_grid, sweep_wpm
from homewind.errors import RequestError
from homewind.flight import Flight
from homewind.service.defaults import (  # noqa: F401  (re-exported: the public names of the service)
    DEFAULTS,
    EVALUATE_DEFAULTS,
    LOSS_TIME_RULE,
    MAX_DRAWS,
    MAX_INSTANT_DRAWS,
)

MAX_POINTS = 2000
# name -> (kind, default, lo, hi) for the scalar request keys (kind: float, int, choice, list, dict)
REQUEST_KEYS: dict[str, tuple] = {
    "preset": ("choice", DEFAULTS["preset"], PRESETS),
    "methods": ("list", DEFAULTS["methods"], METHODS),
    "loss_time_s": ("float?", DEFAULTS["loss_time_s"], 0.0, 1e7),
    "draws": ("int", DEFAULTS["draws"], 1, MAX_DRAWS),
    "seed": ("int", DEFAULTS["seed"], 0, 2**63 - 1),
    "alpha": ("float", DEFAULTS["alpha"], -10.0, 10.0),
    "beta": ("float", DEFAULTS["beta"], -10.0, 10.0),
    "sign": ("choice", DEFAULTS["sign"], ("plus", "minus")),
    "epsilon": ("float", DEFAULTS["epsilon"], 0.0, 100.0),
    "ratio_clip": ("float?", DEFAULTS["ratio_clip"], 1e-6, 1e6),
    "lasso_lambda": ("float", DEFAULTS["lasso_lambda"], 1e-9, 100.0),
    "lasso_train": ("choice", DEFAULTS["lasso_train"], ("self", "library")),
    "wind_window_s": ("float", DEFAULTS["wind_window_s"], 0.1, 3600.0),
    "overrides": ("dict", None),
}
SWEEP_KEYS = ("alphas", "betas")
LOSS_SWEEP_KEY = "instants"  # POST /loss-sweep; the CLI's --loss-sweep N
EVALUATE_LOSS_SWEEP_KEY = "loss_sweep"  # evaluate: null (one loss instant) or the number of instants


def defaults_table() -> dict:
    """The defaults table as published by ``GET /api/presets`` (``defaults``): JSON-ready.

    ``request``: every rescue-request key's default; ``loss_time_rule``: what a null
    ``loss_time_s`` means; ``evaluate``: the keys whose default differs for a batch;
    ``loss_sweep_instants``: moments of a loss sweep when ``instants`` is not given;
    ``limits``: the bounds a client should respect.
    """
    return {
        "request": clean(DEFAULTS),
        "loss_time_rule": LOSS_TIME_RULE,
        "evaluate": dict(EVALUATE_DEFAULTS),
        "loss_sweep_instants": losssweep.DEFAULT_INSTANTS,
        "limits": {"draws": [1, MAX_DRAWS], "instants": [1, losssweep.MAX_INSTANTS],
                   "instants_times_draws": MAX_INSTANT_DRAWS},
    }


def resolved_request(kind: str, request: dict | None) -> dict:
    """``request`` with every default filled in, as it was run (kept in the reproducibility bundle).

    A bundle that stores this replays the same numbers even if a later version changes a
    default. ``kind``: "rescue", "sweep", "loss-sweep" or "evaluate".
    """
    extra = {"sweep": SWEEP_KEYS, "loss-sweep": (LOSS_SWEEP_KEY,), "evaluate": (EVALUATE_LOSS_SWEEP_KEY,)}
    request = dict(request or {})
    if kind == "evaluate":
        request = {**EVALUATE_DEFAULTS, **request}
    req = parse_request(request, extra=extra.get(kind, ()))
    if kind == "loss-sweep" and req.get(LOSS_SWEEP_KEY) is None:
        req[LOSS_SWEEP_KEY] = losssweep.DEFAULT_INSTANTS
    return clean(req)


def parse_request(request: dict | None, extra: Sequence[str] = ()) -> dict:
    """Validate a rescue request and fill in defaults; raises ``RequestError(field=...)``."""
    request = {} if request is None else request
    if not isinstance(request, dict):
        raise RequestError("the request must be a JSON object")
    out: dict = {}
    for key in request:
        if key not in REQUEST_KEYS and key not in extra:
            raise RequestError(f"unknown request key {key!r}", field=key)
    for key, spec in REQUEST_KEYS.items():
        kind, default = spec[0], spec[1]
        value = request.get(key, default)
        if value is None and (kind.endswith("?") or kind == "dict"):
            out[key] = None if kind.endswith("?") else {}
            continue
        out[key] = _check(key, kind.rstrip("?"), value, spec)
    if not out["methods"]:
        raise RequestError("give at least one method", field="methods")
    for key in extra:
        out[key] = request.get(key)
    return out


def _check(key: str, kind: str, value, spec: tuple):
    if kind == "choice":
        if value not in spec[2]:
            raise RequestError(f"must be one of {', '.join(spec[2])}, got {value!r}", field=key)
        return value
    if kind == "list":
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list | tuple) or any(v not in spec[2] for v in value):
            raise RequestError(f"must be a list of {', '.join(spec[2])}, got {value!r}", field=key)
        return list(dict.fromkeys(value))
    if kind == "dict":
        if not isinstance(value, dict):
            raise RequestError("must be an object of Scenario fields", field=key)
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise RequestError(f"must be a number, got {value!r}", field=key)
    if kind == "int" and not float(value).is_integer():
        raise RequestError(f"must be an integer, got {value!r}", field=key)
    lo, hi = spec[2], spec[3]
    if not (math.isfinite(value) and lo <= value <= hi):
        raise RequestError(f"{value} is out of range [{lo:g}, {hi:g}]", field=key)
    return int(value) if kind == "int" else float(value)


def method_params(req: dict) -> MethodParams:
    """The :class:`MethodParams` of a parsed request."""
    return MethodParams(req["alpha"], req["beta"], req["sign"], req["epsilon"], req["ratio_clip"],
                        req["lasso_lambda"], req["lasso_train"], req["wind_window_s"])


def clean(x: Any) -> Any:
    """JSON-ready copy of ``x``: numpy -> Python, NaN/inf -> None, recursively.

    Dict keys become ``str`` (what JSON does with them anyway), tuples become lists,
    ``datetime``/``date`` become ISO-8601 text; anything else is returned as is. The one
    implementation for the service and the API (``homewind.api.jsonable`` reuses it).
    """
    if isinstance(x, dict):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [clean(v) for v in x]
    if isinstance(x, np.ndarray):
        if x.dtype.kind == "f":  # fast path: tolist() gives Python floats already
            return [v if math.isfinite(v) else None for v in x.tolist()]
        return clean(x.tolist())
    if isinstance(x, bool | np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, datetime | date):
        return x.isoformat()
    return x


def floats(x: ArrayLike, digits: int = 3) -> list[float | None]:
    """``x`` rounded to ``digits`` as a JSON-ready list of floats, NaN/inf -> None.

    The same numbers as ``clean(np.round(x, digits).tolist())``, but the finiteness test is one
    array pass and the per-element Python work happens only where a value is not finite.
    """
    arr = np.round(np.asarray(x, dtype=float), digits)
    out = arr.tolist()
    bad = ~np.isfinite(arr)
    if bad.any():
        for i in np.flatnonzero(bad).tolist():
            out[i] = None
    return out


def _downsample(arrays: dict, limit: int = MAX_POINTS, digits: int = 3) -> dict:
    """Every array at the same at most ``limit`` evenly spread indices, as JSON-ready lists."""
    n = len(next(iter(arrays.values()))) if arrays else 0
    idx = np.unique(np.linspace(0, n - 1, limit).round().astype(int)) if n > limit else None
    return {k: floats(np.asarray(v, dtype=float) if idx is None else np.asarray(v, dtype=float)[idx], digits)
            for k, v in arrays.items()}


def _loss_block(prep: Prepared, runs: Sequence[MethodRun] = ()) -> dict:
    """Where GNSS was lost; ``recorded_fraction`` = share of every simulated return step (all methods,
    all draws) whose wind came from the log (None unless the wind source is ``recorded``)."""
    rec = prep.rec
    fraction = None
    if prep.scenario.wind_source == "recorded":
        shares = [r.metrics.recorded_share for r in runs if r.metrics is not None and r.metrics.recorded_share is not None]
        times = [r.metrics.return_time_s for r in runs if r.metrics is not None and r.metrics.recorded_share is not None]
        if shares:
            t = np.concatenate(times)
            fraction = float(np.sum(np.concatenate(shares) * t) / np.sum(t)) if np.sum(t) > 0 else 1.0
    # t0 = takeoff + n·Δt carries float noise (1166.6000000000001): a nanosecond is below any clock
    return {"time_s": round(rec.time_s, losssweep.TIME_DECIMALS), "index": rec.index, "distance_m": rec.distance_m,
            "believed_north": rec.believed[0], "believed_east": rec.believed[1],
            "true_north": rec.true_start[0], "true_east": rec.true_start[1],
            "forward_drift_m": rec.forward_drift_m, "recorded_fraction": fraction,
            # the drone's own frozen wind estimate ŵ at the loss [m/s] (towards), with its k before its error
            "wind_estimate_north": float(prep.ctx.w_hat[0]), "wind_estimate_east": float(prep.ctx.w_hat[1])}


def scenario_block(prep: Prepared, req: dict) -> dict:
    """Every resolved Scenario field plus preset, draws, seed, the resolution notes, which return
    wind was used and why (``wind_source_reason``) and where u_max came from (``u_max_source``)."""
    return {**prep.scenario.to_dict(), "preset": prep.preset, "draws": req["draws"], "seed": req["seed"],
            "notes": list(prep.notes), "wind_source_reason": prep.wind_reason, "u_max_source": prep.u_max_source,
            "vertical_rates_source": prep.vertical_source}


def method_summary(run: MethodRun) -> dict:
    """The scalar part of a result entry (no route, no landings)."""
    from homewind.core.metrics import summarise

    note = "; ".join(n for n in [run.policy.note, *run.notes] if n) or None
    entry = {"method": run.method, "params": run.policy.params, "feasible": bool(run.policy.feasible),
             "note": note}
    if run.metrics is None:
        nan = float("nan")
        entry.update({"landing_error_m": {"median": nan, "mean": nan, "p95": nan, "max": nan},
                      "success_rate": {"5m": nan, "10m": nan, "20m": nan}, "finished_rate": nan,
                      "e_over_d_median": nan, "return_time_s_median": nan, "path_length_m_median": nan,
                      "recorded_fraction": None})
        entry["feasible"] = False
    else:
        entry.update(summarise(run.metrics))
    return entry


def _result_entry(run: MethodRun, t0: float) -> dict:
    """One JSON-ready result entry: the summary through :func:`clean` (small), the arrays through
    :func:`floats` (vectorised), so the big lists are not walked element by element."""
    entry = clean(method_summary(run))
    if run.sim is None:
        entry["route"] = {"t": [], "north": [], "east": [], "up": []}
        entry["landings"] = {"north": [], "east": [], "error_m": [], "finished": []}
        return entry
    route = dict(run.sim.route)
    route["t"] = route["t"] + t0
    entry["route"] = _downsample(route)
    m = run.metrics
    entry["landings"] = {"north": floats(m.landing_north), "east": floats(m.landing_east),
                         "error_m": floats(m.error_m), "finished": [bool(a) for a in m.finished.tolist()]}
    return entry


def _prepare(flight: Flight, req: dict) -> Prepared:
    return prepare(flight, req["preset"], req["overrides"], loss_time_s=req["loss_time_s"],
                   wind_window_s=req["wind_window_s"])


def run_rescue(flight: Flight, request: dict, library: Sequence[Flight] = ()) -> dict:
    """Fly the requested methods on ``flight``; ``library`` = other flights for ``lasso_train="library"``."""
    req = parse_request(request)
    prep = _prepare(flight, req)
    runs = run_methods(prep, req["methods"], method_params(req), draws=req["draws"], seed=req["seed"],
                       library=[f for f in library if f is not flight])
    rec = prep.rec
    forward = _downsample({"t": rec.t, "north": rec.north, "east": rec.east, "up": rec.up})
    # the entries and the forward lists are JSON-ready already: only the small blocks go through clean()
    return {"loss": clean(_loss_block(prep, runs)), "scenario": clean(scenario_block(prep, req)),
            "results": [_result_entry(r, rec.time_s) for r in runs], "forward": forward}


def run_sweep(flight: Flight, request: dict) -> dict:
    """The ``wpm`` α/β sweep (DESIGN §8); ``alphas``/``betas`` as in :func:`~homewind.core.sweep.parse_grid`."""
    req = parse_request(request, extra=SWEEP_KEYS)
    alphas = parse_grid(req["alphas"], "alphas", ALPHA_GRID)
    betas = parse_grid(req["betas"], "betas", BETA_GRID)
    prep = _prepare(flight, req)
    out = sweep_wpm(prep, method_params(req), alphas, betas, draws=req["draws"], seed=req["seed"])
    out["scenario"] = scenario_block(prep, req)
    out["loss"] = _loss_block(prep)
    return clean(out)


def run_loss_sweep(flight: Flight, request: dict, library: Sequence[Flight] = ()) -> dict:
    """Every method from many GNSS-loss instants (DESIGN §6.1): ``{"scenario", "loss_sweep"}``.

    ``request`` is a rescue request plus ``instants`` (default 60); ``loss_time_s`` is kept
    in the scenario (the dashboard marks it) but every instant is flown.
    """
    req = parse_request(request, extra=(LOSS_SWEEP_KEY,))
    n = _instants(req.get(LOSS_SWEEP_KEY), LOSS_SWEEP_KEY, req["draws"])
    params = method_params(req)
    insts = losssweep.sweep_instants(flight, req["methods"], params, preset=req["preset"],
                                     overrides=req["overrides"], draws=req["draws"], seed=req["seed"],
                                     instants=n, library=[f for f in library if f is not flight])
    entries = [losssweep.instant_entry(i) for i in insts]
    return clean({"scenario": sweep_scenario(flight, req, insts), "loss_sweep": {
        "instants": entries, "summary": losssweep.summary(entries, req["methods"]),
        "instants_requested": n, "min_distance_m": losssweep.MIN_DISTANCE_M}})


def _instants(value, field: str, draws: int) -> int:
    """The number of loss instants of a request (None = the default), bounded with the draws."""
    n = losssweep.DEFAULT_INSTANTS if value is None else value
    if isinstance(n, bool) or not isinstance(n, int | float) or not float(n).is_integer():
        raise RequestError(f"must be an integer number of loss instants, got {value!r}", field=field)
    n = int(n)
    if not 1 <= n <= losssweep.MAX_INSTANTS:
        raise RequestError(f"{n} is out of range [1, {losssweep.MAX_INSTANTS}]", field=field)
    if n * draws > MAX_INSTANT_DRAWS:
        raise RequestError(f"{n} instants × {draws} draws = {n * draws} runs per method; at most "
                           f"{MAX_INSTANT_DRAWS}", field=field)
    return n


def sweep_scenario(flight: Flight, req: dict, insts: Sequence[losssweep.Instant]) -> dict:
    """The scenario of a loss sweep: the preset and overrides resolved for the flight, and per-instant facts.

    ``wind_source`` is the source most instants used, ``wind_sources`` counts them and
    ``wind_source_reason`` says both (an instant with too little log after it falls back to
    ``mirror``). ``calibration_k`` and ``t_max_s`` vary per instant: they are null here, their
    ranges are ``calibration_k_range``/``t_max_s_range`` and each instant carries its k.
    """
    notes = resolve_scenario(req["preset"], req["overrides"], flight)[1]
    preps = [i.prep for i in insts if i.prep is not None]
    counts: dict[str, int] = {}
    for p in preps:
        counts[p.scenario.wind_source] = counts.get(p.scenario.wind_source, 0) + 1
    main = max(counts, key=counts.get)
    first = next(p for p in preps if p.scenario.wind_source == main)
    reason = first.wind_reason
    fallback = [p for p in preps if p.scenario.wind_source != main]
    if fallback:
        reason = (f"{main} at {counts[main]} of {len(preps)} moments ({first.wind_reason}); at the other "
                  f"{len(fallback)}: {fallback[0].wind_reason}")
    block = {**first.scenario.to_dict(), "preset": req["preset"], "draws": req["draws"], "seed": req["seed"],
             "notes": losssweep.sweep_notes(preps) or list(notes),
             "wind_source": main, "wind_sources": counts, "wind_source_reason": reason,
             "u_max_source": first.u_max_source, "vertical_rates_source": first.vertical_source,
             "loss_time_s": req["loss_time_s"]}
    for key in ("calibration_k", "t_max_s"):
        values = [p.scenario.to_dict()[key] for p in preps]
        block[key] = None
        block[f"{key}_range"] = {"min": min(values), "max": max(values)}
    return block


def run_evaluate(flights: Sequence[tuple[str, Flight]], request: dict,
                 flown: Callable[[], None] | None = None) -> dict:
    """Every method on every flight, per flight and pooled; ``lasso`` with ``train="library"`` is leave-one-out.

    ``lasso_train`` defaults to "library" here (:data:`EVALUATE_DEFAULTS`): a batch is what
    makes leave-one-flight-out possible.

    ``loss_sweep`` (a number of instants) flies every flight from that many loss instants
    instead of one; the pooled entries then add ``e_over_d_median``/``e_over_d_p90`` over all
    flights × instants. ``flown()`` is called after each flight has been flown (the CLI's
    progress bar), never for a flight that cannot be.
    """
    s = evaluate_request(request)
    if not flights:
        raise RequestError("give at least one flight", field="flights")
    out = evaluate_settings(flights, s, summary=method_summary, flown=flown)
    out["scenario"] = evaluate_scenario(out["scenario"], s)
    return clean(out)


def evaluate_request(request: dict | None) -> EvaluateSettings:
    """An evaluate request checked, with the batch defaults (:data:`EVALUATE_DEFAULTS`), as the settings
    every flight is flown with: the one reading of it, in process and on a Dask cluster (service.fleet)."""
    req = parse_request({**EVALUATE_DEFAULTS, **(request or {})}, extra=(EVALUATE_LOSS_SWEEP_KEY,))
    n = req.get(EVALUATE_LOSS_SWEEP_KEY)
    if n is not None:
        n = _instants(n, EVALUATE_LOSS_SWEEP_KEY, req["draws"])
    return EvaluateSettings(tuple(req["methods"]), method_params(req), req["preset"], req["overrides"],
                            req["draws"], req["seed"], req["loss_time_s"], n)


def evaluate_scenario(scenario: dict, s: EvaluateSettings) -> dict:
    """The ``scenario`` entry of an evaluate result: the batch scenario and the request's own keys."""
    return {**scenario, "preset": s.preset, "draws": s.draws, "seed": s.seed, "loss_sweep": s.loss_sweep}
