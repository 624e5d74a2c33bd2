"""The flight library and the analyze summary (``homewind analyze --json``), as the API sends them."""

from __future__ import annotations

from pydantic import Field

from homewind.api.models.base import AirflowSource, Out
from homewind.api.models.results import RescueResult
from homewind.flight import DIALECTS


class FlightFacts(Out):
    """What the log holds. ``duration_s`` [s], ``rate_hz`` [Hz]."""

    dialect: str = Field(description=f"one of {', '.join(DIALECTS)} (dji-txt: a raw DJI flight record)")
    record_version: int | None = Field(None, description="format version of a raw DJI flight record (dji-txt)")
    aircraft: str | None = Field(None, description="the aircraft model as the log or the mapping names it")
    samples: int
    duration_s: float | None
    rate_hz: float | None
    has_gnss: bool
    has_airflow: bool
    has_attitude: bool = False
    attitude_columns: list[str] = Field(default_factory=list, description="columns pitch/roll came from")
    airflow_source: AirflowSource | None = Field(None, description="where the airflow comes from; null = none")
    warnings: list[str] = Field(description="parser warnings, then the checks' warnings")


class ForwardSummary(Out):
    """Dead reckoning against GNSS [m, % of the path length]; drift figures null without GNSS."""

    path_length_m: float | None
    max_distance_m: float | None
    drift_max_m: float | None
    drift_final_m: float | None
    drift_rms_m: float | None
    drift_max_pct: float | None
    drift_final_pct: float | None
    drift_rms_pct: float | None
    loss_time_default_s: float | None = Field(description="[s] the moment of greatest distance from home")


class AttitudeFit(Out):
    """The tilt law u = (c1 + c2·|q|)·q fitted against GNSS (DESIGN §3.4)."""

    c1: float | None = Field(description="[m/s per unit tilt] slope")
    c2: float | None = Field(description="[m/s per unit tilt²] quadratic term")
    offset_forward: float | None = Field(description="body-frame tilt offset, forward [unit tilt]")
    offset_right: float | None = Field(description="body-frame tilt offset, right [unit tilt]")
    offset_fitted: bool = Field(description="false when the log keeps one heading (offset taken as zero)")
    r2: float | None
    rms_m_s: float | None = Field(description="[m/s] residual of the velocity fit (the virtual sensor's noise)")
    scale: str = Field(description='"fitted" or "prior (<airframe>)"')
    samples: int = Field(description="grid points (1 s) used")
    rel_se: float | None = Field(description="relative standard error of c1")


class AttitudeComparison(Out):
    """The wind from attitude against the anemometer's (30 s means), or why it could not be compared."""

    rms_diff_m_s: float | None = Field(None, description="[m/s]")
    corr_north: float | None = None
    corr_east: float | None = None
    windows: int | None = None
    reason: str | None = None


class AirflowSummary(Out):
    """Airflow facts: lag [s] of the alignment, corr(v, a), calibration k, mean wind [m/s] (towards)."""

    samples_valid: int
    samples_invalid: int
    lag_s: float | None
    lag_score: float | None
    corr_north: float | None
    corr_east: float | None
    calibration_k: float | None
    wind_mean_north: float | None = Field(description="[m/s] k = 1")
    wind_mean_east: float | None = Field(description="[m/s] k = 1")
    wind_mean_calibrated_north: float | None = Field(description="[m/s] the fitted k")
    wind_mean_calibrated_east: float | None = Field(description="[m/s] the fitted k")
    source: AirflowSource | None = None
    fit: AttitudeFit | None = Field(None, description="the tilt law, for the attitude source")
    attitude_comparison: AttitudeComparison | None = Field(None, description="a log with both airflows")


class AxisCheck(Out):
    """Which axis/unit convention fits GNSS best; RMS [m] null without GNSS."""

    best: str
    current_rms_m: float | None
    best_rms_m: float | None
    warning: str | None


class AxisScale(Out):
    """GNSS against the logged velocity along one axis, over windows of the check."""

    slope: float | None
    corr: float | None
    windows: int
    travel_m: float | None = Field(description="[m] logged travel along the axis in those windows")
    state: str = Field(description='"ok", "mismatch", "not_enough_motion"')


class ScaleCheck(Out):
    """Whether the velocities have the scale of GNSS (a unit or axis mix-up shows here)."""

    state: str = Field(description='"ok", "mismatch", "not_enough_motion"')
    north: AxisScale | None
    east: AxisScale | None
    window_s: float = Field(description="[s] window of the comparison")
    tolerance: float = Field(description="accepted |slope − 1|")
    warning: str | None


class DriftCheck(Out):
    """Whether the dead-reckoning drift is plausible for the path length."""

    state: str = Field(description='"ok", "suspicious", "not_enough_motion"')
    floor_m: float = Field(description="[m] drift always accepted")
    limit_pct: float = Field(description="[% of the path] drift accepted above the floor")
    warning: str | None


class Checks(Out):
    """Sanity checks of the log against GNSS (DESIGN §3.3); ``verdict`` sums them up."""

    axis: AxisCheck
    reread: dict[str, str] | None = Field(None, description="the convention keys that re-read the log the way "
                                                            "the checks prefer, or null")
    scale: ScaleCheck | None = None
    drift: DriftCheck | None = None
    verdict: str | None = Field(None, description='"ok", "warning" or "reject" (the velocities do not match GNSS)')
    reasons: list[str] = Field(default_factory=list, description="why the verdict is what it is")


class AnalyzeSummary(Out):
    """The ``homewind analyze --json`` shape (docs/architecture.md). SI units."""

    flight: FlightFacts
    forward: ForwardSummary
    airflow: AirflowSummary | None = Field(description="null without airflow")
    checks: Checks


class HomePoint(Out):
    """The takeoff fix, origin of the local north/east frame, and the projection's scale there."""

    lat: float = Field(description="[deg] WGS-84")
    lon: float = Field(description="[deg] WGS-84")
    m_per_deg_lat: float = Field(description="[m/deg] north = (lat − lat0) · m_per_deg_lat (equirectangular)")
    m_per_deg_lon: float = Field(description="[m/deg] east = (lon − lon0) · m_per_deg_lon")


class FlightRow(Out):
    """One library row. ``size_bytes`` [bytes] of the uploads, ``duration_s`` [s]."""

    id: str
    name: str
    created: str
    dialect: str
    samples: int
    duration_s: float
    has_airflow: bool
    has_gnss: bool
    size_bytes: int
    sha256: dict[str, str] = Field(description='role ("log", "anemometer") -> sha256 of the upload')
    parser_version: str
    location_stripped: bool
    sample: bool
    start_utc: str | None = Field(None, description="ISO 8601 UTC time of t = 0, when the log has it")
    timezone: str | None = Field(None, description="IANA zone of the home point (offline lookup), null if unknown")
    local_start: str | None = Field(None, description="start_utc in that zone, ISO 8601 with its offset; "
                                                      "null = time unknown")
    aircraft: str | None = Field(None, description="the aircraft model when the export names it")
    airflow_source: AirflowSource | None = Field(None, description="where the airflow comes from; null = none")
    max_distance_m: float | None = Field(None, description="[m] greatest GNSS (or dead-reckoned) distance from home")
    home: HomePoint | None = Field(None, description="takeoff fix; null without GNSS or with strip_location")


class FlightWithSummary(Out):
    """A row and its analyze summary (as returned by the upload).

    ``duplicate`` is true in the 200 answer of an upload the library already had (nothing stored).
    """

    flight: FlightRow
    summary: AnalyzeSummary
    duplicate: bool = Field(False, description="true: this upload was already in the library; no copy was added")


class FlightList(Out):
    """Every flight in the library, oldest first."""

    flights: list[FlightRow]


class AnalyzeResponse(Out):
    """``POST /api/analyze``: the summary, and the rescue result when a ``request`` was given."""

    summary: AnalyzeSummary
    rescue: RescueResult | None


class Series(Out):
    """Time series on shared LTTB indices, rounded to 1e-3; null where absent. SI units, deg."""

    t: list[float | None] = Field(description="[s]")
    north: list[float | None] = Field(description="[m] dead-reckoned")
    east: list[float | None] = Field(description="[m] dead-reckoned")
    up: list[float | None] = Field(description="[m] dead-reckoned")
    gnss_north: list[float | None] | None = Field(description="[m]")
    gnss_east: list[float | None] | None = Field(description="[m]")
    v_north: list[float | None] = Field(description="[m/s]")
    v_east: list[float | None] = Field(description="[m/s]")
    v_up: list[float | None] = Field(description="[m/s]")
    airflow_north: list[float | None] | None = Field(description="[m/s] a = w − v")
    airflow_east: list[float | None] | None = Field(description="[m/s]")
    wind_north: list[float | None] | None = Field(description="[m/s] w = v + k·a (towards)")
    wind_east: list[float | None] | None = Field(description="[m/s]")
    height: list[float | None] = Field(description="[m] above takeoff")
    yaw: list[float | None] = Field(description="[deg] clockwise from north")
    calibration_k: float | None = None
    airflow_source: AirflowSource | None = None
    dji_wind_north: list[float | None] | None = Field(None, description="[m/s] DJI's own estimate (comparison)")
    dji_wind_east: list[float | None] | None = Field(None, description="[m/s]")
    pitch: list[float | None] | None = Field(None, description="[deg] negative = nose down")
    roll: list[float | None] | None = Field(None, description="[deg] positive = right side down")
    loss_time_default_s: float | None = Field(description="[s]")
    indices: list[int]
    total_samples: int
