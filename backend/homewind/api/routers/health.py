"""``GET /api/health``: liveness and a cheap database check (the Docker HEALTHCHECK uses it)."""

from __future__ import annotations

from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from homewind import __version__
from homewind.api.models import Health
from homewind.api.state import State
from homewind.api.storage import PARSER_VERSION

router = APIRouter(tags=["health"])


@router.get("/api/health", operation_id="get_health", response_model=Health)
async def health(state: State) -> dict:
    """``{"status": "ok", "version", "parser_version", "flights", "token_required", limits}``."""
    flights = await run_in_threadpool(state.library.count)
    s = state.settings
    return {
        "status": "ok",
        "version": __version__,
        "parser_version": PARSER_VERSION,
        "flights": flights,
        "token_required": s.token is not None,
        "limits": {
            "max_upload_bytes": s.max_upload_bytes,
            "max_rows": s.max_rows,
            "analysis_timeout_s": s.analysis_timeout_s,
            "max_work": s.max_work,
        },
    }
