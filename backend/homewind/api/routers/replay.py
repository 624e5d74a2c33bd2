"""``POST /api/replay``: recompute a bundle from this library's flights and say whether every number matches.

The inputs are found by the sha256 of their files and the options they were loaded with
(the bundle's ``flight_id`` first, when that flight is still here and is the same one); a
bundle whose flight is not in this library is a 404 naming the input: upload the same file
with the same options, then replay. The body is what the dashboard's "Result bundle" button
saves (a bundle with its ``result``) or an API response as is (a result with its ``bundle``).
"""

from __future__ import annotations

from fastapi import APIRouter, Body, Depends, Request

from homewind.api.echo import echo
from homewind.api.jsonable import RenderedJSON, dumps
from homewind.api.models import ReplayReport
from homewind.api.openapi import bearer
from homewind.api.runner import disconnected
from homewind.api.schemas import ERROR_RESPONSES
from homewind.api.state import State
from homewind.api.storage import Library
from homewind.errors import NotFound
from homewind.flight import Flight
from homewind.service.replay import replay as replay_bundle

router = APIRouter(tags=["replay"])

# No example: a bundle is only worth replaying whole (save one with the dashboard's "Result bundle" button).
REPLAY_BODY = Body(description="a bundle with its `result` (the dashboard's and the CLI's bundle file), or an API "
                               "result with its `bundle`")


def library_loader(library: Library):
    """A ``load(record, where)`` for :func:`homewind.service.replay.replay` over the stored flights."""

    def load(rec: dict, where: str) -> Flight:
        # the duplicate rule finds it (an option at its default counts as absent, so a CLI bundle finds the
        # upload of its file); the bundle's own flight first, when it is still here and the same
        sha = rec.get("sha256") or {}
        pick = library.find_duplicate(sha, rec.get("load_params") or {}, bool(rec.get("location_stripped")),
                                      prefer=rec.get("flight_id"))
        if pick is None:
            raise NotFound(f"{where}: no flight in this library is {echo(rec.get('name'))} (log sha256 "
                           f"{sha.get('log', '?')[:12]}…, loaded with the same options); upload it, then replay")
        return library.load_flight(pick["id"])

    return load


def replay_task(lib: Library, document: dict) -> bytes:
    """Recompute a bundle on the stored flights and compare, as JSON: the task a worker runs."""
    return dumps(replay_bundle(document, library_loader(lib)))


@router.post("/api/replay", operation_id="replay_bundle", response_model=ReplayReport, responses=ERROR_RESPONSES,
             dependencies=[Depends(bearer)])
async def replay(state: State, request: Request, document: dict = REPLAY_BODY) -> RenderedJSON:
    """Recompute the bundled analysis on the same inputs and compare every value (numbers within a
    round-off tolerance): ``match``, how many were compared, and the first mismatches with their path."""
    # heavy: a bundle may hold any analysis (a sweep, an evaluation); the light lane stays for rescues
    return RenderedJSON(await state.runner.run(replay_task, document, what="the replay", gone=disconnected(request),
                                               heavy=True))
