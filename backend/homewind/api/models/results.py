"""Analysis results: rescue, α/β sweep, loss sweep, evaluate, their bundle, and the GeoJSON export.

Shapes: service/rescue.py (docs/architecture.md "Rescue result", "Loss sweep", "Evaluate").
Distances [m], times [s], speeds [m/s]; rates are fractions 0..1; null where a figure does
not exist (an infeasible method, a NaN).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from homewind.api.models.base import ErrorInfo, Method, Out, Preset, ScenarioFields


class BundleInput(Out):
    """One input flight of an analysis: how to find it again (sha256) and how it was loaded."""

    flight_id: str | None = Field(description="library id; null for a one-shot analyze or the CLI")
    name: str
    sha256: dict[str, str] = Field(description='role ("log", "anemometer") -> sha256 of the file')
    parser_version: str | None = None
    location_stripped: bool | None = None
    load_params: dict[str, Any] = Field(description="file names and load options (mapping, clock offset...)")


class Bundle(Out):
    """Reproducibility bundle: with the result beside it, ``POST /api/replay`` / ``homewind replay`` recompute it."""

    kind: Literal["rescue", "sweep", "loss-sweep", "evaluate"]
    homewind_version: str
    parser_version: str
    created: str = Field(description="ISO-8601 UTC")
    inputs: list[BundleInput]
    request: dict[str, Any] = Field(description="the request as sent")
    request_resolved: dict[str, Any] | None = Field(None, description="the request as run, every default filled in")
    scenario: dict[str, Any]
    seed: int | None
    training_library: list[BundleInput] | None = Field(None, description="lasso train=library: the flights used")


class LandingError(Out):
    """Landing error over the draws [m]."""

    median: float | None
    mean: float | None
    p95: float | None
    max: float | None


class SuccessRate(Out):
    """Share of draws landing within 5 / 10 / 20 m of home."""

    within_5m: float | None = Field(alias="5m")
    within_10m: float | None = Field(alias="10m")
    within_20m: float | None = Field(alias="20m")


class Track(Out):
    """A route: flight time ``t`` [s] and north/east/up [m], at most 2000 points."""

    t: list[float | None]
    north: list[float | None]
    east: list[float | None]
    up: list[float | None]


class Landings(Out):
    """Every draw's landing point [m], error [m] and whether it finished."""

    north: list[float | None]
    east: list[float | None]
    error_m: list[float | None]
    finished: list[bool]


class MethodSummary(Out):
    """One method's figures over the draws (no route)."""

    method: Method
    params: dict[str, Any] = Field(description="the method's own parameters (α, β, λ...)")
    feasible: bool
    note: str | None
    landing_error_m: LandingError
    success_rate: SuccessRate
    finished_rate: float | None = Field(description="share of draws that ended on their own criterion")
    e_over_d_median: float | None = Field(description="median landing error / distance from home at the loss")
    return_time_s_median: float | None
    path_length_m_median: float | None
    recorded_fraction: float | None = Field(description="share of the return flown in recorded wind")


class MethodResult(MethodSummary):
    """A method's figures, its route (draw 0, true path) and every landing."""

    route: Track
    landings: Landings


class Loss(Out):
    """Where and when GNSS was lost; positions [m] north/east of home."""

    time_s: float
    index: int
    distance_m: float
    believed_north: float
    believed_east: float
    true_north: float
    true_east: float
    forward_drift_m: float | None
    recorded_fraction: float | None = None
    wind_estimate_north: float | None = Field(None, description="[m/s] the drone's own frozen estimate ŵ")
    wind_estimate_east: float | None = Field(None, description="[m/s]")


class RescueScenario(ScenarioFields):
    """The resolved scenario of one flight, with why the simulation assumed what it did."""

    preset: Preset
    draws: int
    seed: int
    notes: list[str]
    wind_source_reason: str | None = None
    u_max_source: str | None = None
    vertical_rates_source: str | None = None


class RescueResult(Out):
    """``POST /api/flights/{id}/rescue``."""

    loss: Loss
    scenario: RescueScenario
    results: list[MethodResult]
    forward: Track = Field(description="the dead-reckoned forward phase up to the loss")
    bundle: Bundle


class PaperSetting(Out):
    alpha: float
    beta: float
    median_error_m: float | None
    landing_north: float | None
    landing_east: float | None


class SweepLine(Out):
    """wpm along α + β = 1."""

    alpha: list[float]
    median_error_m: list[float | None]


class SweepResult(Out):
    """``POST /api/flights/{id}/sweep``: median landing error [m] of wpm per (α, β); rows are α."""

    alphas: list[float]
    betas: list[float]
    median_error_m: list[list[float | None]]
    paper_settings: list[PaperSetting]
    line: SweepLine
    solver: str = Field(description='"linear" (exact superposition under replayed readings) or "batch"')
    sign: Literal["plus", "minus"]
    scenario: RescueScenario
    loss: Loss
    bundle: Bundle


class Range(Out):
    min: float | None
    max: float | None


class InstantResult(Out):
    """One method at one loss moment."""

    method: Method
    feasible: bool
    median_error_m: float | None
    e_over_d_median: float | None
    finished_rate: float | None


class Instant(Out):
    """One GNSS-loss moment of a loss sweep (``error`` instead of figures when it could not be flown)."""

    time_s: float
    distance_m: float | None = None
    wind_source: str | None = None
    recorded_fraction: float | None = None
    calibration_k: float | None = None
    results: list[InstantResult]
    error: ErrorInfo | None = None


class SweepSummaryRow(Out):
    """One method over the loss moments: e/D median and p90, median error [m], share within 20 m."""

    method: Method
    e_over_d_median: float | None
    e_over_d_p90: float | None
    median_error_m: float | None
    share_within_20m: float | None
    instants: int


class LossSweepBlock(Out):
    instants: list[Instant]
    summary: list[SweepSummaryRow]
    instants_requested: int
    min_distance_m: float = Field(description="[m] moments only where the drone is farther than this from home")


class LossSweepScenario(RescueScenario):
    """The scenario of a loss sweep; k and T_max vary per moment (their ranges here, null above)."""

    wind_sources: dict[str, int] = Field(description="wind source -> number of moments that used it")
    loss_time_s: float | None = Field(description="[s] the loss time of the request (marked, not flown)")
    calibration_k_range: Range
    t_max_s_range: Range


class LossSweepResult(Out):
    """``POST /api/flights/{id}/loss-sweep``."""

    scenario: LossSweepScenario
    loss_sweep: LossSweepBlock
    bundle: Bundle


class EvaluateFlight(Out):
    """One flight of a batch: per-method figures (one loss moment) or summary rows (a loss sweep), or why not."""

    flight: str
    flight_id: str | None = None
    distance_m: float | None = None
    loss_time_s: float | None = None
    notes: list[str] = Field(default_factory=list)
    results: list[MethodSummary | SweepSummaryRow]
    instants: list[Instant] | None = None
    error: ErrorInfo | None = None


class PooledRow(Out):
    """One method pooled over the flights (and moments of a loss sweep).

    What the figures are over depends on the request. One loss moment: every draw of every flight
    (``landing_error_m`` of the draws, ``success_rate`` the share of draws within 5 / 10 / 20 m). A loss
    sweep (``loss_sweep`` = N): every moment of every flight, each moment counted once by its median
    over the draws (``landing_error_m`` of those medians, ``success_rate`` and ``share_within_20m`` the
    share of moments whose median is within the radius, ``instants`` how many moments).
    """

    method: Method
    landing_error_m: LandingError
    success_rate: SuccessRate
    finished_rate: float | None
    e_over_d_median: float | None
    e_over_d_p90: float | None
    flights: int
    leave_one_flight_out: bool
    share_within_20m: float | None = None
    instants: int | None = None


class EvaluateScenario(ScenarioFields):
    """The preset with the overrides before each flight adapts it (so per-flight fields are null)."""

    preset: Preset
    draws: int
    seed: int
    loss_sweep: int | None


class EvaluateResult(Out):
    """``POST /api/evaluate``."""

    flights: list[EvaluateFlight]
    pooled: list[PooledRow]
    scenario: EvaluateScenario
    bundle: Bundle


class GeoJSONGeometry(Out):
    """A LineString ([lon, lat] per vertex) or a Point ([lon, lat]) [deg, WGS-84]."""

    type: Literal["LineString", "Point"]
    coordinates: list[list[float]] | list[float]


class GeoJSONFeature(Out):
    type: Literal["Feature"]
    properties: dict[str, Any] = Field(description="route, method, t_s, height_above_takeoff_m, figures; "
                                                   "`omitted` says why a route has no geometry")
    geometry: GeoJSONGeometry | None


class GeoJSONFeatureCollection(Out):
    """RFC 7946 FeatureCollection of the export; ``homewind``: request, bundle, scenario (a foreign member)."""

    type: Literal["FeatureCollection"]
    features: list[GeoJSONFeature]
    homewind: dict[str, Any]
