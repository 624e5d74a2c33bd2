"""One rescue run put together: scenario + GNSS loss + policies + simulator + metrics.

:func:`prepare` resolves the scenario for a flight and a loss instant (DESIGN §6.1): the
belief's calibration k (fitted on the forward phase [0, t0] when not given) and the
truth's k_true (the whole log under ``physical``, the same k under ``paper``/``stress``),
the maximum air speed (``core.facts``), the return wind (``recorded`` needs airflow and at
least :data:`RECORDED_MIN_AFTER_S` of log after t0, else ``mirror`` with turn 1's γ/θ unless
the user set them), T_max and fitted gusts made explicit; it builds the forward record and
the :class:`~homewind.core.context.ReturnContext`. :func:`run_methods` flies the requested
methods on the same draws in one batch. The service layer turns the outcome into JSON;
``core.evaluate``, ``core.sweep`` and ``core.losssweep`` use it too. Units: SI.
"""

from __future__ import annotations

import dataclasses
import json
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from homewind.core import checks
from homewind.core.context import ReturnContext, make_context
from homewind.core.facts import flight_facts
from homewind.core.lasso import LassoPolicy, fit_lasso
from homewind.core.loss import ForwardRecord, forward_record, forward_slice
from homewind.core.methods import (
    METHODS,
    Bearing,
    Flow,
    Policy,
    Replay,
    Triangle,
    TriangleRetrace,
    WeightedProportion,
)
from homewind.core.metrics import DrawMetrics, draw_metrics
from homewind.core.noise import Noise
from homewind.core.scenario import MIRROR_FALLBACK, Scenario, resolve_scenario
from homewind.core.simulator import Job, SimOutput, fit_gusts, simulate_jobs
from homewind.errors import RequestError
from homewind.flight import Flight

RECORDED_MIN_AFTER_S = 20.0  # [s] DESIGN §6.1: ``recorded`` needs at least this much log after t0
MAX_DISTANCE_M = 200_000.0  # [m] farther from home than this at the loss is no multirotor flight: refused
FLOW_SENSOR_RANGE_M = 30.0  # [m] DESIGN §6.1: DJI downward vision measures ground velocity below about 30 m

# lasso_train="library" with nothing to learn from: the training flights are the library's others for a rescue,
# the request's others for an evaluation (leave-one-flight-out), so the note names both
NO_TRAINING_NOTE = ("no other flight with airflow to train on (train=library: the library's other flights for a "
                    "rescue, the evaluation's other flights for an evaluation)")


@dataclass(frozen=True)
class MethodParams:
    """Method parameters of a rescue request (DESIGN §5); λ is the LASSO regularisation."""

    alpha: float = 0.9
    beta: float = 0.1
    sign: str = "plus"
    epsilon: float = 0.0
    ratio_clip: float | None = None
    lasso_lambda: float = 0.01
    lasso_train: str = "self"
    wind_window_s: float = 30.0


@dataclass(frozen=True)
class Prepared:
    """A flight ready to be rescued at one instant: resolved scenario, forward record, context.

    ``wind_reason`` says which return wind is used and why; ``u_max_source`` where the
    maximum air speed comes from, ``vertical_source`` the climb and descent rates.
    """

    flight: Flight
    preset: str
    scenario: Scenario
    notes: tuple[str, ...]
    rec: ForwardRecord
    ctx: ReturnContext
    wind_reason: str = ""
    u_max_source: str = ""
    vertical_source: str = ""
    # per-flight results derived from the above, computed once (the self-trained LASSO model)
    memo: dict = field(default_factory=dict, compare=False, repr=False)


@dataclass
class MethodRun:
    """One method's outcome; ``sim``/``metrics`` are None when the method could not run."""

    method: str
    policy: Policy
    sim: SimOutput | None = None
    metrics: DrawMetrics | None = None
    notes: list[str] = field(default_factory=list)
    job: Job | None = None


PREPARED_CACHE_SIZE = 16  # flights x settings kept; a Prepared holds the forward record (~N x 15 floats)
_prepared: OrderedDict[tuple, Prepared] = OrderedDict()
_prepared_lock = threading.Lock()


def prepare(flight: Flight, preset: str = "physical", overrides: dict | None = None, *,
            loss_time_s: float | None = None, wind_window_s: float = 30.0) -> Prepared:
    """Resolve the scenario and cut GNSS at ``loss_time_s`` [s] (None = greatest distance).

    The result depends only on the flight and these arguments, and a Flight is immutable, so
    it is cached (LRU of :data:`PREPARED_CACHE_SIZE`) keyed on the flight object's identity
    and the arguments; the entry holds the flight, so an identity cannot be reused while cached.
    """
    try:
        key = (id(flight), preset, json.dumps(overrides, sort_keys=True), loss_time_s, wind_window_s)
    except (TypeError, ValueError):  # overrides that are not JSON: resolve_scenario will say why
        key = None
    if key is not None:
        with _prepared_lock:
            hit = _prepared.get(key)
            if hit is not None and hit.flight is flight:
                _prepared.move_to_end(key)
                return hit
    prep = prepare_uncached(flight, preset, overrides, loss_time_s=loss_time_s, wind_window_s=wind_window_s)
    if key is not None:
        with _prepared_lock:
            _prepared[key] = prep
            while len(_prepared) > PREPARED_CACHE_SIZE:
                _prepared.popitem(last=False)
    return prep


def prepare_uncached(flight: Flight, preset: str, overrides: dict | None, *, loss_time_s: float | None,
                     wind_window_s: float = 30.0, resolved: tuple[Scenario, list[str]] | None = None) -> Prepared:
    """:func:`prepare` without the cache (the loss sweep prepares many instants once each).

    ``resolved`` = the (Scenario, notes) of ``resolve_scenario(preset, overrides, flight)``
    when the caller has it already.
    """
    sc, notes = resolved if resolved is not None else resolve_scenario(preset, overrides, flight)
    notes = list(notes)
    overrides = overrides or {}
    facts = flight_facts(flight)
    t0 = facts.default_loss_time_s if loss_time_s is None else float(loss_time_s)
    attitude = flight.airflow_from_attitude
    k_b = sc.calibration_k
    if k_b is None:  # 1 without airflow and for the attitude's virtual sensor (checks.calibration_k)
        k_b = checks.calibration_k(forward_slice(flight, t0)) if flight.has_airflow else checks.K_DEFAULT
    if sc.k_true is not None:
        k_t = sc.k_true
    elif preset == "physical" and flight.has_airflow and not attitude:
        k_t = facts.k_whole
    else:
        k_t = k_b
    if attitude and sc.reading == "sensor" and "sigma_a" not in overrides:
        # the virtual sensor is only as good as the tilt law: its residual, never below the anemometer's
        rms = float((flight.airflow_meta.fit or {}).get("rms_m_s", sc.sigma_a))
        if rms > sc.sigma_a:
            sc = sc.replace(sigma_a=rms)
            notes.append(f"airflow from the attitude: the simulated sensor's noise is the tilt law's residual, "
                         f"σ_a {rms:.2f} m/s")
    set_by = "your override" if "u_max" in overrides else f"the {preset} preset"
    if sc.u_max is not None:
        u_max, u_source = sc.u_max, f"{sc.u_max:g} m/s set by {set_by}"
    else:
        u_max, u_source = facts.u_max, facts.u_max_source
    if sc.climb_rate is None or sc.descent_rate is None:
        sc = sc.replace(climb_rate=facts.climb_rate if sc.climb_rate is None else sc.climb_rate,
                        descent_rate=facts.descent_rate if sc.descent_rate is None else sc.descent_rate)
        vertical_source = facts.vertical_source
    else:
        by = "your override" if {"climb_rate", "descent_rate"} & set(overrides) else f"the {preset} preset"
        vertical_source = f"climb {sc.climb_rate:g} m/s, descent {sc.descent_rate:g} m/s set by {by}"
    rec = forward_record(flight, loss_time_s=t0, dt_s=sc.dt_s, k=k_t, truth=sc.truth,
                         tracks=(facts.dr_north, facts.dr_east, facts.gnss), by_default=loss_time_s is None)
    changes: dict = {"calibration_k": float(k_b), "k_true": float(k_t), "u_max": float(u_max)}
    if sc.flow_height_m is None:  # a route with obstacles: the flow method flies at the rescue altitude
        changes["flow_height_m"] = float(rec.up.max()) + sc.rescue_margin_m
    if changes.get("flow_height_m", sc.flow_height_m) > FLOW_SENSOR_RANGE_M:
        notes.append(f"flow at {changes.get('flow_height_m', sc.flow_height_m):.0f} m: DJI's downward vision "
                     f"positioning works below about {FLOW_SENSOR_RANGE_M:g} m, so this assumes an optical-flow "
                     "sensor that works that high")
    recorded = None
    reason = _wind_reason(sc)
    if sc.wind_source == "recorded":
        after = float(flight.t[-1]) - rec.time_s
        if not rec.has_airflow or after < RECORDED_MIN_AFTER_S:
            why = ("the log has no airflow" if not rec.has_airflow else
                   f"only {after:.1f} s of log after the loss (recorded needs {RECORDED_MIN_AFTER_S:g} s)")
            changes["wind_source"] = "mirror"
            changed = []
            for key, value in MIRROR_FALLBACK.items():
                if key not in overrides:
                    changes[key] = value
                    changed.append(key)
            reason = (f"mirror: {why}, so the mirrored forward wind"
                      + (" with turn 1's γ ~ U[0.8, 1.2] per run and σ_θ 10°" if changed else ""))
            notes.append(f"return wind: {reason}")
        else:
            horizon = _horizon_guess(rec, sc, u_max)
            recorded = facts.recorded_wind(rec.time_s, rec.dt, horizon, k_t)
    sc = sc.replace(**changes)
    if not rec.distance_m <= MAX_DISTANCE_M or not rec.believed_distance_m <= MAX_DISTANCE_M:
        raise RequestError(f"GNSS lost {rec.distance_m / 1000:.3g} km from home (believed {rec.believed_distance_m / 1000:.3g}"
                           f" km): beyond the {MAX_DISTANCE_M / 1000:g} km any multirotor return is simulated for; "
                           "check the log's speed and position columns", field="loss_time_s")
    fix = rec.gnss_start if rec.gnss_start is not None else rec.believed
    ctx = make_context(rec, sc, u_max=u_max, window_s=wind_window_s, k_belief=k_b, k_true=k_t, fix=fix,
                       recorded=recorded)
    if recorded is not None:
        if recorded[1] < ctx.steps_straight and recorded[1] < rec.steps:
            reason = (f"recorded: the log's own wind after the loss ({recorded[1] * rec.dt:.0f} s of it, "
                      f"k_true {k_t:.3f}), then the mean of its last 30 s held")
        else:
            reason = f"recorded: the log's own wind after the loss (k_true {k_t:.3f})"
    final = {"t_max_s": ctx.t_max}
    if sc.gust_sigma is None or sc.gust_tau_s is None:
        gs, gt = fit_gusts(rec)
        final["gust_sigma"] = gs if sc.gust_sigma is None else sc.gust_sigma
        final["gust_tau_s"] = gt if sc.gust_tau_s is None else sc.gust_tau_s
    sc = sc.replace(**final)
    ctx = dataclasses.replace(ctx, scenario=sc)
    return Prepared(flight, preset, sc, tuple(notes), rec, ctx, wind_reason=reason, u_max_source=u_source,
                    vertical_source=vertical_source)


def _wind_reason(sc: Scenario) -> str:
    return {
        "recorded": "recorded: the log's own wind after the loss",
        "mirror": "mirror: the forward wind read backwards (the wind at the mirrored point)",
        "frozen": "frozen: the drone's own wind estimate at the loss, held",
        "constant": f"constant: ({sc.wind_north:g}, {sc.wind_east:g}) m/s",
    }[sc.wind_source]


def _horizon_guess(rec: ForwardRecord, sc: Scenario, u_max: float) -> int:
    """Steps of recorded wind worth reading: the longest run any method can fly (retrace or straight)."""
    from homewind.core.context import cruise_speed, straight_horizon
    from homewind.core.kernel import G_MIN_MS

    cruise = 0.9 * u_max if sc.cruise_rule == "airframe" else cruise_speed(rec, u_max)
    # the airframe rule's T_max uses the expected ground speed, at least G_MIN_MS (core.context)
    slowest = min(cruise, G_MIN_MS) if sc.cruise_rule == "airframe" else cruise
    t_max = sc.t_max_s if sc.t_max_s is not None else 3.0 * rec.believed_distance_m / slowest + 60.0
    return max(rec.steps, straight_horizon(t_max, float(rec.up.max()) + sc.rescue_margin_m, sc))


def build_policy(method: str, prep: Prepared, params: MethodParams,
                 library: Sequence[Flight] = (), lasso_model=None) -> Policy:
    """The policy of ``method`` (one of :data:`~homewind.core.methods.METHODS`).

    ``lasso_model`` (a trained model or None) skips the LASSO fit, e.g. when the caller
    trained it on a library once for many instants.
    """
    if method == "replay":
        return Replay()
    if method == "wpm":
        return WeightedProportion(params.alpha, params.beta, params.sign, params.epsilon, params.ratio_clip)
    if method == "bearing":
        return Bearing()
    if method == "triangle":
        return Triangle()
    if method == "triangle_retrace":
        return TriangleRetrace()
    if method == "flow":
        return Flow()
    if method == "lasso":
        train = []
        if lasso_model is not None:
            model = lasso_model
        elif params.lasso_train == "self":
            memo_key = ("lasso_self", params.lasso_lambda)
            if memo_key not in prep.memo:  # the model depends on the flight and λ only: fit it once
                prep.memo[memo_key] = fit_lasso([forward_slice(prep.flight, prep.rec.time_s)], params.lasso_lambda)
            model = prep.memo[memo_key]
        else:
            train = [f for f in library if f is not prep.flight and f.has_airflow]
            model = fit_lasso(train, params.lasso_lambda)
        policy = LassoPolicy(model, params.lasso_lambda, params.lasso_train)
        if params.lasso_train == "library" and lasso_model is None and not train:
            policy.note = NO_TRAINING_NOTE
        return policy
    raise RequestError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}", field="methods")


def method_jobs(prep: Prepared, methods: Sequence[str], params: MethodParams, library: Sequence[Flight] = (),
                *, route: bool = True, record_wind: bool = False, lasso_model=None) -> list[MethodRun]:
    """One :class:`MethodRun` per method, configured for ``prep``, with its :class:`Job` in ``run.job``
    (None when the method cannot fly, e.g. an untrained LASSO)."""
    runs = []
    for method in methods:
        policy = build_policy(method, prep, params, library, lasso_model=lasso_model)
        run = MethodRun(method, policy)
        if getattr(policy, "model", True) is not None:  # an untrained LASSO cannot fly
            policy.configure(prep.ctx)
            run.job = Job(policy, prep.ctx, route=route, record_wind=record_wind)
        runs.append(run)
    return runs


def finish_runs(prep: Prepared, runs: Sequence[MethodRun], sims: Sequence[SimOutput], draws: int) -> None:
    """Attach each simulated job's output and metrics to its run (in order)."""
    it = iter(sims)
    for run in runs:
        if run.job is None:
            continue
        run.sim = next(it)
        share = run.sim.recorded_share if prep.scenario.wind_source == "recorded" else None
        run.metrics = draw_metrics(run.sim.landing, run.sim.finished, run.sim.return_time,
                                   run.sim.path_length, prep.rec.distance_m, share)
        if np.any(run.sim.clipped):
            run.notes.append(f"the air speed limit clipped the command in "
                             f"{int(np.count_nonzero(run.sim.clipped))} of {draws} draws")


def run_methods(prep: Prepared, methods: Sequence[str], params: MethodParams, *, draws: int, seed: int,
                library: Sequence[Flight] = (), record_wind: bool = False, noise: Noise | None = None,
                lasso_model=None) -> list[MethodRun]:
    """Fly each method on the same ``draws`` draws of ``seed`` (common random numbers), in one batch."""
    runs = method_jobs(prep, methods, params, library, record_wind=record_wind, lasso_model=lasso_model)
    jobs = [r.job for r in runs if r.job is not None]
    finish_runs(prep, runs, simulate_jobs(jobs, draws=draws, seed=seed, noise=noise), draws)
    return runs
