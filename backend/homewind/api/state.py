"""What the routers share: settings, the flight library, the analysis pool (one per app)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated

from fastapi import Depends, Request

from homewind.api.cache import ResultCache
from homewind.api.keylock import KeyLocks
from homewind.api.runner import AnalysisRunner
from homewind.api.settings import Settings
from homewind.api.storage import Library


@dataclass
class AppState:
    """Per-app singletons, created in ``create_app`` and opened/closed by its lifespan."""

    settings: Settings
    library: Library
    runner: AnalysisRunner
    results: ResultCache
    series_cache: ResultCache
    uploads: KeyLocks = field(default_factory=KeyLocks)  # per "same files read the same way" (upload route)


def get_state(request: Request) -> AppState:
    """FastAPI dependency: the AppState of the app serving ``request``."""
    return request.app.state.homewind


# Annotated dependency: `state: State` in a route signature
State = Annotated[AppState, Depends(get_state)]
