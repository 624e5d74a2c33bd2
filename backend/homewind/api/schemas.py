"""Pydantic models of the HTTP API's request bodies (validated) and of its error body.

Shapes follow docs/architecture.md. Request models forbid unknown keys; the service
layer checks ranges and consistency again (RequestError -> 422) so the CLI and the API
refuse the same things. Response models are in :mod:`homewind.api.models`. The body
examples (``*_EXAMPLES``) run on the bundled samples (every sample is long enough for
a loss at 120 s).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from homewind.api.models.base import Method, Preset
from homewind.core.methods import METHODS  # noqa: F401  (re-exported: the routers read it here)
from homewind.service.rescue import DEFAULTS as D
from homewind.service.rescue import MAX_DRAWS


class FieldError(BaseModel):
    """One refused field of a request (all of them, when several are wrong)."""

    field: str
    message: str


class ErrorDetail(BaseModel):
    """One error: ``file``/``line`` (1-based)/``column`` when an input file is to blame, ``field`` a request key."""

    code: str
    message: str
    file: str | None = None
    line: int | None = None
    column: str | None = None
    field: str | None = None
    limit: int | None = None
    unit: str | None = None
    details: list[FieldError] | None = None


class ErrorBody(BaseModel):
    """The body of every error response."""

    error: ErrorDetail


ERROR_RESPONSES: dict[int | str, dict[str, Any]] = {
    status: {"model": ErrorBody, "description": text}
    for status, text in (
        (400, "an input file could not be read (file, line, column)"),
        (401, "a write without the bearer token (HOMEWIND_API_TOKEN)"),
        (404, "no such flight"),
        (409, "the flight cannot give this (e.g. GeoJSON of a flight without lat/lon)"),
        (413, "a size or row limit was exceeded"),
        (422, "a request field is invalid"),
        (504, "the analysis took longer than HOMEWIND_ANALYSIS_TIMEOUT_S"),
    )
}


class RescueRequest(BaseModel):
    """The rescue request of docs/architecture.md (same keys as the CLI flags). Units: s, m/s.

    A key left out takes its value from the defaults table (``GET /api/presets`` → ``defaults``).
    """

    # strict: a JSON number for a number, a JSON true/false for nothing here (lax mode took "5" and true as
    # draws); integers are still taken for floats (JSON has one number type)
    model_config = ConfigDict(extra="forbid", strict=True)

    preset: Preset | None = Field(None, description=f"default {D['preset']}")
    methods: list[Method] | None = Field(None, description="default: all seven")
    loss_time_s: float | None = Field(None, description="GNSS loss time [s]; null = greatest distance from home")
    draws: int | None = Field(None, ge=1, le=MAX_DRAWS, description=f"random draws, default {D['draws']}")
    seed: int | None = Field(None, ge=0, le=2**63 - 1, description=f"default {D['seed']}")
    alpha: float | None = Field(None, description=f"wpm α, default {D['alpha']}")
    beta: float | None = Field(None, description=f"wpm β, default {D['beta']}")
    sign: Literal["plus", "minus"] | None = Field(None, description="wpm: plus = Algorithm 1, minus = eq. 6")
    epsilon: float | None = Field(None, description="[m/s] wpm guard |a_F| <= ε, default 0")
    ratio_clip: float | None = Field(None, description="wpm ratio clip, default none")
    lasso_lambda: float | None = Field(None, description=f"LASSO λ, default {D['lasso_lambda']}")
    lasso_train: Literal["self", "library"] | None = Field(None, description="LASSO training set, default self")
    wind_window_s: float | None = Field(None, description=f"[s] wind estimate window, default {D['wind_window_s']:g}")
    overrides: dict[str, Any] | None = Field(None, description="any Scenario field (GET /api/presets)")

    def as_request(self) -> dict:
        """The keys the client set, as the service's request dict."""
        return self.model_dump(exclude_unset=True)


class SweepRequest(RescueRequest):
    """A rescue request plus the α/β grids: a list of numbers, ``{"lo","hi","step"}`` or "LO:HI:STEP"."""

    alphas: list[float] | dict[str, float] | str | None = Field(None, description="default 0..1 step 0.05")
    betas: list[float] | dict[str, float] | str | None = Field(None, description="default 0..0.5 step 0.05")


class LossSweepRequest(RescueRequest):
    """A rescue request flown from ``instants`` GNSS-loss moments spread over the flight (DESIGN §6.1)."""

    instants: int | None = Field(None, ge=1, le=500, description="default 60; instants × draws ≤ 100 000")


class EvaluateRequest(RescueRequest):
    """A rescue request over several stored flights; ``loss_sweep`` = N flies each flight from N loss
    moments instead of one. ``lasso_train`` defaults to "library" here (leave-one-flight-out)."""

    flight_ids: list[str] = Field(..., min_length=1, max_length=200)
    loss_sweep: int | None = Field(None, ge=1, le=500, description="loss instants per flight; null = one")
    lasso_train: Literal["self", "library"] | None = Field(
        None, description="LASSO training set, default library here: the other flights of this request "
                          "(leave-one-flight-out)")

    def as_request(self) -> dict:
        d = super().as_request()
        d.pop("flight_ids", None)
        return d


# Request-body examples, shown by /docs ("Try it out" starts from them).
RESCUE_EXAMPLES = {
    "physical": {"summary": "the realistic case: the wind the log recorded (defaults for the rest)",
                 "value": {"preset": "physical", "methods": ["triangle", "flow", "replay"], "draws": 100, "seed": 0}},
    "paper": {"summary": "the paper's protocol, α 0.9 β 0.1 (lands replay and wpm home at γ = 1)",
              "value": {"preset": "paper", "methods": ["replay", "wpm", "lasso"], "alpha": 0.9, "beta": 0.1,
                        "draws": 1, "seed": 0}},
    "what_if": {"summary": "stress: the wind changes by ±20 % at the loss, GNSS lost at 120 s",
                "value": {"preset": "stress", "loss_time_s": 120.0, "methods": ["triangle", "bearing"],
                          "draws": 200, "seed": 1, "overrides": {"gamma_lo": 0.8, "gamma_hi": 1.2}}},
}
SWEEP_EXAMPLES = {
    "paper_grid": {"summary": "the paper's α/β grid under its own protocol",
                   "value": {"preset": "paper", "alphas": "0:1:0.05", "betas": "0:0.5:0.05", "draws": 20}},
}
LOSS_SWEEP_EXAMPLES = {
    "every_moment": {"summary": "three methods from 30 moments of GNSS loss",
                     "value": {"methods": ["triangle", "flow", "bearing"], "instants": 30, "draws": 20, "seed": 0}},
}
