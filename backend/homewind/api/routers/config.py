"""``GET /api/config``: the server settings the dashboard needs before it draws (the base map)."""

from __future__ import annotations

from fastapi import APIRouter

from homewind.api.models import Config
from homewind.api.state import State

router = APIRouter(tags=["config"])


@router.get("/api/config", operation_id="get_config", response_model=Config)
async def get_config(state: State) -> dict:
    """``{"map": {"tile_url", "attribution", "origin"}}`` when HOMEWIND_TILE_URL is set, else ``{"map": null}``."""
    s = state.settings
    if not s.tile_url:
        return {"map": None}
    return {"map": {"tile_url": s.tile_url, "attribution": s.tile_attribution, "origin": s.tile_origin}}
