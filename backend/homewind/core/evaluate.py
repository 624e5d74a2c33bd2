"""Batch evaluation over flights: per-flight results and pooled figures per method (DESIGN §7, §6.1).

Each flight is rescued with the same scenario preset and overrides (resolved per flight:
a flight without GNSS or airflow adapts as in ``core.scenario``) and the same seed, so
draw d is comparable across methods. ``lasso`` with ``train="library"`` is trained on
every other flight with airflow: leave-one-flight-out, never the evaluated flight; the
model comes from the flights' summed sufficient statistics (``core.lasso``), in flight order.

One loss instant (``loss_sweep`` None): pooled figures put the draws of every flight
together (each flight weighs by its number of draws, the same for all), and add the median
and p90 of e/D over those draws. A loss sweep (``loss_sweep`` = N instants per flight,
``core.losssweep``): each flight's entry holds its per-method summary over instants and its
instants; the pooled figures are over all flights × instants of the per-instant median
landing error (``landing_error_m``, ``success_rate``, ``share_within_20m``) and median e/D
(``e_over_d_median``, ``e_over_d_p90``). Units: metres.

A flight that cannot be rescued (a ``HomewindError``: e.g. a loss time that leaves no
forward phase on a 2-row log, or a log that never leaves home for a loss sweep) does not
stop the batch: its entry is ``{"flight", "error": {"code", "message"}, "results": []}``, it
is left out of the pooled figures and of every other flight's LASSO library, and only when
no flight can be evaluated is the batch an error (``RequestError`` naming each flight).

The work is cut in three pure pieces so that a fleet runner (``service.fleet``, Dask) can
run them one flight per task and give the same numbers: :func:`screen_flight` (can it be
flown, its LASSO statistics), :func:`evaluate_flight` (one flight's entry and what it adds
to the pool) and :func:`pool` (the pooled figures).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from homewind.core import budget, losssweep
from homewind.core.lasso import LassoModel, fit_from_stats, flight_stats
from homewind.core.methods import STRAIGHT_LINE
from homewind.core.metrics import P90, error_summary, finite_percentile, success_rates
from homewind.core.plan import MethodParams, MethodRun, Prepared, prepare, run_methods
from homewind.core.scenario import resolve_scenario
from homewind.core.simulator import horizon
from homewind.errors import HomewindError, RequestError
from homewind.flight import Flight

# [element-steps] what preparing one loss moment costs (its forward record, calibrations, wind estimate and
# context), in element-steps of the kernel at ~20 ns each (budget.DEFAULT_MAX_ELEMENT_STEPS): ~1.3 ms per moment
# measured on the CMU Matrice 100 flights (124 flights × 500 moments × 2 draws took 79 s, nearly all of it this)
PREP_ELEMENT_STEPS = 65_000


@dataclass(frozen=True)
class Settings:
    """What every flight of a batch is evaluated with (picklable: it travels to fleet workers)."""

    methods: tuple[str, ...]
    params: MethodParams
    preset: str
    overrides: dict | None
    draws: int
    seed: int
    loss_time_s: float | None = None
    loss_sweep: int | None = None


@dataclass
class Contribution:
    """What one flight adds to the pooled figures: per method, arrays of errors, e/D and finished."""

    errors: dict
    e_over_d: dict
    finished: dict


def _default_summary(run: MethodRun) -> dict:
    return {"method": run.method,
            "median_error_m": float(np.median(run.metrics.error_m)) if run.metrics else float("nan")}


def screen_flight(flight: Flight, s: Settings) -> tuple[HomewindError | None, np.ndarray | None, int]:
    """(why the flight cannot be evaluated or None, its LASSO statistics when it has airflow, its work
    estimate [element-steps], :func:`work_estimate`; 0 when it cannot be evaluated)."""

    def at_loss():  # one moment: the evaluated one; a sweep: the farthest point, its longest straight return
        return prepare(flight, s.preset, s.overrides, loss_time_s=s.loss_time_s, wind_window_s=s.params.wind_window_s)

    try:
        times = None if s.loss_sweep is None else losssweep.loss_instants(flight, s.loss_sweep)
        prep = at_loss() if times is None else None
    except HomewindError as exc:
        return exc, None, 0
    if prep is None:
        try:
            prep = at_loss()
        except HomewindError:  # each moment of the sweep will say why it cannot be flown
            prep = None
    return None, flight_stats(flight) if flight.has_airflow else None, work_estimate(s, prep, times)


def work_estimate(s: Settings, prep: Prepared | None, times: np.ndarray | None) -> int:
    """An estimate [element-steps] of evaluating a flight under ``s``, made before anything is flown: every
    draw of every method at every moment (``times`` [s] of a sweep, else the one of ``prep``) for its horizon
    (a straight-line method's at ``prep``, the farthest point, the longest return; a retrace method's the
    forward phase of each moment) plus :data:`PREP_ELEMENT_STEPS` per moment."""
    moments = 1 if times is None else int(times.size)
    if prep is None:
        return moments * PREP_ELEMENT_STEPS
    straight = sum(1 for m in s.methods if m in STRAIGHT_LINE)
    retrace = len(s.methods) - straight
    if times is None:
        forward_steps = float(horizon(prep.ctx, retrace=True))
    else:  # each moment's own forward phase, from takeoff
        forward_steps = float(np.sum(np.maximum((times - float(prep.rec.t[0])) / prep.rec.dt, 1.0)))
    return int(s.draws * (straight * moments * horizon(prep.ctx, retrace=False) + retrace * forward_steps)
               + moments * PREP_ELEMENT_STEPS)


EVALUATE_TOO_BIG = "ask for fewer flights, loss moments (loss_sweep), draws or methods, or a longer dt_s"


def library_models(stats: Sequence[np.ndarray | None], s: Settings) -> list[LassoModel | None]:
    """Each flight's leave-one-flight-out LASSO: the library's summed statistics minus its own, O(F).

    None for every flight when ``s`` trains LASSO on each flight itself (``lasso_train="self"``),
    and for a flight no other flight has statistics for. (The subtraction differs from summing the
    others afresh in the last digits only: the sums are of at most a few million terms.)
    """
    if s.params.lasso_train != "library":
        return [None] * len(stats)
    usable = [st for st in stats if st is not None]
    if not usable:
        return [None] * len(stats)
    total = np.sum(usable, axis=0)
    models = []
    for st in stats:
        others = len(usable) - (st is not None)
        models.append(fit_from_stats(total - st if st is not None else total, s.params.lasso_lambda)
                      if others else None)
    return models


def evaluate_flight(name: str, flight: Flight, s: Settings, lasso_model: LassoModel | None,
                    summary: Callable[[MethodRun], dict] | None = None) -> tuple[dict, Contribution]:
    """One flight's entry and its contribution to the pool; raises ``HomewindError`` when it cannot be flown."""
    summary = summary or _default_summary
    library = s.params.lasso_train == "library"
    contrib = Contribution({}, {}, {})
    budget.check()
    if s.loss_sweep is None:
        prep = prepare(flight, s.preset, s.overrides, loss_time_s=s.loss_time_s, wind_window_s=s.params.wind_window_s)
        # a library LASSO without a model finds no training flight in the empty library: it says so
        runs = run_methods(prep, s.methods, s.params, draws=s.draws, seed=s.seed,
                           lasso_model=lasso_model if library else None)
        entry = {"flight": name, "distance_m": prep.rec.distance_m, "loss_time_s": round(prep.rec.time_s, losssweep.TIME_DECIMALS),
                 "notes": list(prep.notes), "results": [summary(r) for r in runs]}
        for run in runs:
            if run.metrics is not None:
                contrib.errors[run.method] = run.metrics.error_m
                contrib.e_over_d[run.method] = run.metrics.e_over_d
                contrib.finished[run.method] = run.metrics.finished.astype(float)
        return entry, contrib
    insts = losssweep.sweep_instants(flight, s.methods, s.params, preset=s.preset, overrides=s.overrides,
                                     draws=s.draws, seed=s.seed, instants=s.loss_sweep,
                                     lasso_model=lasso_model if library else None)
    entries = [losssweep.instant_entry(i) for i in insts]
    notes = losssweep.sweep_notes([i.prep for i in insts if i.prep is not None])
    entry = {"flight": name, "notes": notes, "results": losssweep.summary(entries, s.methods), "instants": entries}
    for method in s.methods:
        rows = [r for e in entries for r in e["results"] if r["method"] == method]
        if rows:
            contrib.errors[method] = np.array([r["median_error_m"] for r in rows], dtype=float)
            contrib.e_over_d[method] = np.array([r["e_over_d_median"] for r in rows], dtype=float)
            contrib.finished[method] = np.array([r["finished_rate"] for r in rows], dtype=float)
    return entry, contrib


def pool(s: Settings, contributions: Sequence[Contribution]) -> list[dict]:
    """The pooled figures per method over the flights' contributions (module docstring)."""
    pooled = []
    for method in s.methods:
        parts = [c for c in contributions if method in c.errors]
        err = np.concatenate([c.errors[method] for c in parts]) if parts else np.zeros(0)
        e_d = np.concatenate([c.e_over_d[method] for c in parts]) if parts else np.zeros(0)
        fin = np.concatenate([c.finished[method] for c in parts]) if parts else np.zeros(0)
        ok = err[np.isfinite(err)]
        entry = {"method": method, "landing_error_m": error_summary(ok), "success_rate": success_rates(ok),
                 "finished_rate": float(np.nanmean(fin)) if np.isfinite(fin).any() else float("nan"),
                 "e_over_d_median": finite_percentile(e_d, 50.0), "e_over_d_p90": finite_percentile(e_d, P90),
                 "flights": len(parts),
                 "leave_one_flight_out": method == "lasso" and s.params.lasso_train == "library"}
        if s.loss_sweep is not None:
            entry["share_within_20m"] = float(np.mean(ok < losssweep.SUCCESS_M)) if ok.size else float("nan")
            entry["instants"] = int(err.size)
        pooled.append(entry)
    return pooled


def error_entry(name: str, exc: HomewindError) -> dict:
    return {"flight": name, "error": {"code": exc.code, "message": str(exc)}, "results": []}


def no_flight_error(failures: Sequence[tuple[str, HomewindError]]) -> RequestError:
    fields = {getattr(exc, "field", None) for _, exc in failures}
    return RequestError("no flight could be evaluated: " + "; ".join(f"{name}: {exc}" for name, exc in failures),
                        field=fields.pop() if len(fields) == 1 and None not in fields else "flights")


def evaluate_flights(flights: Sequence[tuple[str, Flight]], methods: Sequence[str], params: MethodParams, *,
                     preset: str, overrides: dict | None, draws: int, seed: int,
                     loss_time_s: float | None = None,
                     summary: Callable[[MethodRun], dict] | None = None,
                     loss_sweep: int | None = None) -> dict:
    """{"flights": [{"flight", "results"} | {"flight", "error", "results": []}], "pooled": [...], "scenario": {...}}.

    Raises ``RequestError`` naming each flight when none of them can be evaluated.

    ``summary`` turns a :class:`MethodRun` into the per-method dict (the service passes
    its JSON summary); the default keeps the median landing error only.
    """
    s = Settings(tuple(methods), params, preset, overrides, draws, seed, loss_time_s, loss_sweep)
    return evaluate_settings(flights, s, summary)


def batch_scenario(s: Settings) -> dict:
    """The preset with the overrides, before each flight adapts it (k, T_max... are per flight)."""
    return resolve_scenario(s.preset, s.overrides, None)[0].to_dict()


def evaluate_settings(flights: Sequence[tuple[str, Flight]], s: Settings,
                      summary: Callable[[MethodRun], dict] | None = None,
                      flown: Callable[[], None] | None = None) -> dict:
    """:func:`evaluate_flights` with its settings already gathered (the service and the fleet runner build them once).

    ``flown()`` is called after each flight that could be flown (a progress bar's step)."""
    scenario = batch_scenario(s)
    # first what can fail per flight, so a flight that cannot be rescued is also kept out of the libraries
    screened = [screen_flight(f, s) for _, f in flights]
    # the whole batch against the work ceiling before any flight is flown (a 422, not a subset of the flights)
    budget.check_estimate(sum(work for _, _, work in screened), EVALUATE_TOO_BIG)
    models = library_models([st for _, st, _ in screened], s)
    per_flight, failures, contributions = [], [], []
    for i, ((name, flight), (problem, _, _)) in enumerate(zip(flights, screened, strict=True)):
        if problem is None:
            try:
                entry, contrib = evaluate_flight(name, flight, s, models[i], summary)
                per_flight.append(entry)
                contributions.append(contrib)
                if flown is not None:
                    flown()
                continue
            except budget.WorkLimit:  # past the ceiling as it flies: the request, not this flight, is too big
                raise
            except HomewindError as exc:
                problem = exc
        failures.append((name, problem))
        per_flight.append(error_entry(name, problem))
    if flights and len(failures) == len(flights):
        raise no_flight_error(failures)
    return {"flights": per_flight, "pooled": pool(s, contributions), "scenario": scenario}
