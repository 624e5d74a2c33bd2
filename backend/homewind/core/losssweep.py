"""Loss anywhere (DESIGN §6.1): fly every method from many GNSS-loss instants, on the same draws.

The instants are spread evenly in time over the part of the flight farther than
:data:`MIN_DISTANCE_M` from home (by GNSS where the log has it, else by dead reckoning):
the mid-points of N equal slices of that time. Each instant is prepared as a rescue of
its own (``core.plan``: its own forward phase, calibration, wind estimate, LASSO model when
trained on the flight itself), then every (instant, method) pair is one job of a single
simulator batch, so draw d sees the same random numbers at every instant and in every
method (CRN). Per instant and method: the median landing error e and e/D over the draws;
over instants, per method: the median and 90th percentile of those e/D and the share of
instants whose median e is below :data:`SUCCESS_M`. Units: SI.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from homewind.core import budget
from homewind.core.facts import flight_facts
from homewind.core.lasso import fit_lasso
from homewind.core.metrics import P90, finite_median
from homewind.core.noise import Noise
from homewind.core.plan import (
    NO_TRAINING_NOTE,
    MethodParams,
    MethodRun,
    Prepared,
    finish_runs,
    method_jobs,
    prepare_uncached,
)
from homewind.core.scenario import resolve_scenario
from homewind.core.simulator import MAX_ELEMENTS, simulate_jobs, work
from homewind.errors import HomewindError, RequestError
from homewind.flight import Flight

DEFAULT_INSTANTS = 60  # DESIGN §6.1
MAX_INSTANTS = 500
MIN_DISTANCE_M = 20.0  # [m] DESIGN §6.1: instants only where the drone is farther than this from home
SUCCESS_M = 20.0  # [m] DESIGN §6.1: "share of instants with e < 20 m"
TIME_DECIMALS = 9  # [s] loss times in results (here and the rescue's): round off the grid's float noise


@dataclass
class Instant:
    """One loss instant: its preparation and its method runs (None entries: could not be prepared)."""

    time_s: float
    prep: Prepared | None
    runs: list[MethodRun] = field(default_factory=list)
    error: HomewindError | None = None


def loss_instants(flight: Flight, n: int = DEFAULT_INSTANTS, min_distance_m: float = MIN_DISTANCE_M) -> np.ndarray:
    """N loss times [s], evenly over the time the drone is farther than ``min_distance_m`` [m] from home.

    Raises ``RequestError(field="loss_sweep")`` when the flight never gets that far.
    """
    if not 1 <= n <= MAX_INSTANTS:
        raise RequestError(f"{n} instants; give 1 to {MAX_INSTANTS}", field="loss_sweep")
    facts = flight_facts(flight)
    t = flight.t
    if facts.gnss is not None:
        gn, ge = facts.gnss
        ok = np.isfinite(gn) & np.isfinite(ge)
        dist = np.hypot(np.interp(t, t[ok], gn[ok]), np.interp(t, t[ok], ge[ok]))
    else:
        dist = np.hypot(facts.dr_north, facts.dr_east)
    far = dist > min_distance_m
    seg = np.diff(t) * far[:-1]  # each interval [t_i, t_i+1) counts when its start is far
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    total = float(cum[-1])
    if total <= 0.0:
        raise RequestError(f"the drone is never farther than {min_distance_m:g} m from home in this log: "
                           "no moment to lose GNSS at", field="loss_sweep")
    targets = (np.arange(n) + 0.5) / n * total
    idx = np.clip(np.searchsorted(cum, targets, side="right") - 1, 0, t.size - 2)
    return t[idx] + (targets - cum[idx])


def sweep_instants(flight: Flight, methods: Sequence[str], params: MethodParams, *, preset: str,
                   overrides: dict | None, draws: int, seed: int, instants: int = DEFAULT_INSTANTS,
                   library: Sequence[Flight] = (), noise: Noise | None = None, lasso_model=None) -> list[Instant]:
    """Prepare and fly every method at every loss instant of ``flight`` (one batch, split if large).

    ``lasso_model`` is the library-trained model when the caller has it (evaluate), else it is
    fitted on ``library`` (one model for every instant).
    """
    resolved = resolve_scenario(preset, overrides, flight)
    times = loss_instants(flight, instants)
    if lasso_model is None and "lasso" in methods and params.lasso_train == "library":
        lasso_model = fit_lasso([f for f in library if f is not flight and f.has_airflow], params.lasso_lambda)
    out: list[Instant] = []
    for t0 in times:
        budget.check()
        try:
            prep = prepare_uncached(flight, preset, overrides, loss_time_s=float(t0),
                                    wind_window_s=params.wind_window_s, resolved=resolved)
        except budget.StepLimit:  # the request's step is wrong, not this moment: say it, not "no moment"
            raise
        except HomewindError as exc:
            out.append(Instant(float(t0), None, error=exc))
            continue
        inst = Instant(float(t0), prep)
        inst.runs = method_jobs(prep, methods, params, library, route=False, lasso_model=lasso_model)
        if lasso_model is None and params.lasso_train == "library":
            for run in inst.runs:  # no other flight to train on: the same note at every instant
                if run.method == "lasso":
                    run.policy.note = NO_TRAINING_NOTE
        out.append(inst)
    if not any(i.prep is not None for i in out):
        raise RequestError("no loss instant could be prepared: " + "; ".join(str(i.error) for i in out[:3]),
                           field="loss_sweep")
    noise = noise if noise is not None else Noise(seed, draws)
    per_instant = max(1, len(methods) * draws)
    group = max(1, MAX_ELEMENTS // per_instant)
    ready = [i for i in out if i.prep is not None]
    # the whole sweep is charged before its first group flies: refused at once, not after minutes
    budget.charge(work([r.job for i in ready for r in i.runs if r.job is not None], draws))
    for g0 in range(0, len(ready), group):
        chunk = ready[g0:g0 + group]
        jobs = [r.job for i in chunk for r in i.runs if r.job is not None]
        sims = iter(simulate_jobs(jobs, draws=draws, seed=seed, noise=noise, charged=True))
        for inst in chunk:
            n_jobs = sum(r.job is not None for r in inst.runs)
            finish_runs(inst.prep, inst.runs, [next(sims) for _ in range(n_jobs)], draws)
    return out


def sweep_notes(preps: Sequence[Prepared]) -> list[str]:
    """The distinct notes of a loss sweep's prepared instants, their return-wind fallbacks said once.

    An instant with too little log after it flies the mirrored forward wind instead of the recorded
    one: when some instants do and others do not, one line counts them (each instant's own
    "return wind:" note is dropped, the scenario's ``wind_source_reason`` says the rest).
    """
    notes = [n for p in preps for n in p.notes if not n.startswith("return wind:")]
    mirrored = sum(p.scenario.wind_source == "mirror" for p in preps)
    if mirrored and any(p.scenario.wind_source == "recorded" for p in preps):
        notes.append(f"return wind: {mirrored} of {len(preps)} moments have too little log after them "
                     "for the recorded wind and use the mirrored forward wind")
    return list(dict.fromkeys(notes))


def instant_entry(inst: Instant) -> dict:
    """{"time_s", "distance_m", "wind_source", "recorded_fraction", "calibration_k", "results": [...]}."""
    if inst.prep is None:
        return {"time_s": round(inst.time_s, TIME_DECIMALS),
                "error": {"code": inst.error.code, "message": str(inst.error)},
                "results": []}
    prep = inst.prep
    results = []
    shares = []
    for run in inst.runs:
        m = run.metrics
        entry = {"method": run.method, "feasible": bool(run.policy.feasible and m is not None)}
        if m is None:
            entry.update({"median_error_m": float("nan"), "e_over_d_median": float("nan"),
                          "finished_rate": float("nan")})
        else:
            entry.update({"median_error_m": finite_median(m.error_m), "e_over_d_median": finite_median(m.e_over_d),
                          "finished_rate": float(np.mean(m.finished))})
            if m.recorded_share is not None:
                shares.append(m.recorded_share)
        results.append(entry)
    return {"time_s": round(prep.rec.time_s, TIME_DECIMALS), "distance_m": prep.rec.distance_m,
            "wind_source": prep.scenario.wind_source,
            "recorded_fraction": float(np.mean(np.concatenate(shares))) if shares else None,
            "calibration_k": prep.scenario.calibration_k, "results": results}


def summary(entries: Sequence[dict], methods: Sequence[str]) -> list[dict]:
    """Per method over instants: median and p90 of e/D, share of instants with median e < SUCCESS_M."""
    out = []
    for method in methods:
        e_d, err = [], []
        for ent in entries:
            for r in ent["results"]:
                if r["method"] == method:
                    e_d.append(r["e_over_d_median"])
                    err.append(r["median_error_m"])
        e_d, err = np.asarray(e_d, dtype=float), np.asarray(err, dtype=float)
        ok = np.isfinite(e_d)
        out.append({
            "method": method,
            "e_over_d_median": float(np.median(e_d[ok])) if ok.any() else float("nan"),
            "e_over_d_p90": float(np.percentile(e_d[ok], P90)) if ok.any() else float("nan"),
            "median_error_m": finite_median(err),
            "share_within_20m": float(np.mean(err[np.isfinite(err)] < SUCCESS_M)) if np.isfinite(err).any()
            else float("nan"),
            "instants": int(ok.sum()),
        })
    return out
