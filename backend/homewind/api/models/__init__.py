"""Pydantic models of the API's responses: the typed contract of docs/architecture.md in OpenAPI.

The service builds responses as JSON-ready dicts and the routes send them pre-rendered (no
per-field validation on the hot path); these models describe them so that ``/openapi.json``
types every field and a generated client returns objects, not dicts. Every model allows
extra keys (contract changes are additive) and ``tests/api/test_contract.py`` checks that
each real response is described completely, key for key.
"""

from homewind.api.models.meta import Config, Health, Presets, SampleList
from homewind.api.models.replay import ReplayBundle, ReplayReport
from homewind.api.models.results import (
    EvaluateResult,
    GeoJSONFeatureCollection,
    LossSweepResult,
    RescueResult,
    SweepResult,
)
from homewind.api.models.summary import (
    AnalyzeResponse,
    AnalyzeSummary,
    FlightList,
    FlightRow,
    FlightWithSummary,
    Series,
)

__all__ = [
    "AnalyzeResponse",
    "AnalyzeSummary",
    "Config",
    "EvaluateResult",
    "FlightList",
    "FlightRow",
    "FlightWithSummary",
    "GeoJSONFeatureCollection",
    "Health",
    "LossSweepResult",
    "Presets",
    "ReplayBundle",
    "ReplayReport",
    "RescueResult",
    "SampleList",
    "Series",
    "SweepResult",
]
