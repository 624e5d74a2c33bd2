"""Health, presets (with the defaults table) and the bundled samples."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from homewind.api.models.base import Method, Out


class Limits(Out):
    max_upload_bytes: int = Field(description="[bytes] one request body")
    max_rows: int = Field(description="[lines] one uploaded file")
    analysis_timeout_s: float = Field(description="[s]")
    max_work: int = Field(description="[element-steps] the simulated work one request may cost "
                                      "(HOMEWIND_MAX_WORK): draws × methods × cells × moments × return steps, "
                                      "plus the preparation of each loss moment of an evaluation; more is a 422")


class Health(Out):
    """Liveness, versions, library size, whether writes need the bearer token, the limits."""

    status: str
    version: str
    parser_version: str
    flights: int
    token_required: bool
    limits: Limits


class BaseMap(Out):
    """The opt-in base map under the 2D route (HOMEWIND_TILE_URL, HOMEWIND_TILE_ATTRIBUTION)."""

    tile_url: str = Field(description="XYZ raster template with {z}, {x}, {y}")
    attribution: str = Field(description="credit line shown on the map (may be empty)")
    origin: str = Field(description="scheme://host[:port] of the tile server: the only other origin the "
                                    "dashboard's policy allows")


class Config(Out):
    """Settings the dashboard reads at start. ``map`` null: no base map, no request leaves the machine."""

    map: BaseMap | None = None


class FieldInfo(Out):
    """One Scenario field: type ("float" | "choice"), unit, bounds or choices, a line of doc."""

    name: str
    type: str
    doc: str
    unit: str
    nullable: bool
    choices: list[str] | None = None
    min: float | None = None
    max: float | None = None


class DefaultsTable(Out):
    """The one defaults table (service/rescue.py DEFAULTS): what a request that omits a key gets, everywhere."""

    request: dict[str, Any] = Field(description="rescue-request key -> default")
    loss_time_rule: str = Field(description="what a null loss_time_s means")
    evaluate: dict[str, Any] = Field(description="keys whose default differs for POST /api/evaluate")
    loss_sweep_instants: int = Field(description="loss-sweep moments when `instants` is not given")
    limits: dict[str, list[int] | int]


class Presets(Out):
    """Scenario defaults per preset, the field list, the method ids and the defaults table."""

    presets: dict[str, dict[str, Any]]
    fields: list[FieldInfo]
    methods: list[Method]
    defaults: DefaultsTable


class TrueWind(Out):
    north_mps: float
    east_mps: float
    speed_mps: float
    from_deg: float | None
    gust_sigma_mps: float
    gust_tau_s: float | None


class Sample(Out):
    """A bundled synthetic sample (samples/index.json) and its library id (null when not loaded)."""

    name: str
    title: str
    description: str
    seed: int
    duration_s: float
    calibration_k: float
    true_wind: TrueWind
    flight_id: str | None


class SampleList(Out):
    samples: list[Sample]
