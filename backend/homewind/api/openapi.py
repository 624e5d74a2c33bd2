"""The OpenAPI description: tags with their descriptions, the bearer scheme, examples from the samples.

FastAPI builds the schema from the routes and models (once, cached); :func:`install` wraps
it so every ``/openapi.json`` also carries, as examples, the ids of the bundled samples in
*this* library: "Try it out" on ``/api/flights/{flight_id}/rescue`` then starts on a real
flight. The docs page (Swagger UI at ``/docs``) loads its bundle from the installed
``fastapi-offline`` package (Swagger UI 5, which reads OpenAPI 3.1). No ReDoc page: its
standalone bundle fetches its logo from the vendor's CDN, which offline first rules out.
"""

from __future__ import annotations

import copy
from pathlib import Path

import fastapi_offline
from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.security import HTTPBearer
from starlette.exceptions import HTTPException

from homewind.api.static import VENDOR_CACHE_CONTROL, Assets, resolve
from homewind.api.storage import Library

DOCS_ASSETS = Path(fastapi_offline.__file__).resolve().parent / "static"
DOCS_PREFIX = "/vendor/docs"

TAGS = [
    {"name": "health", "description": "Liveness, versions, limits, whether writes need the token."},
    {"name": "config", "description": "What the dashboard needs to know of the server's settings (the base map)."},
    {"name": "samples", "description": "The bundled synthetic flights (loaded into an empty library on first start)."},
    {"name": "flights", "description": "The flight library: upload a DJI log (+ TriSonica log), list, get, delete, "
                                       "and the downsampled time series. Units SI, frame north/east from takeoff."},
    {"name": "analyses", "description": "The engine: rescue (every return method from one GNSS loss), the wpm α/β "
                                        "sweep, the loss sweep (every moment of loss), batch evaluation, one-shot "
                                        "analyze. A key left out of a request takes the defaults table "
                                        "(GET /api/presets → defaults). Every result carries a reproducibility bundle."},
    {"name": "exports", "description": "The same request as /rescue, as a file: CSV (local metres), GeoJSON "
                                       "(RFC 7946), KML (Google Earth) and a self-contained HTML report."},
    {"name": "replay", "description": "Recompute a bundle and report whether every number matches."},
]

# Declared on every write route so /docs shows the lock and sends the header; the check itself is the
# TokenGuard middleware (before any body byte is read), which refuses a wrong token with 401.
bearer = HTTPBearer(auto_error=False, description="Needed for POST and DELETE only when the server sets "
                                                  "HOMEWIND_API_TOKEN (GET /api/health says: token_required).")


def _sample_examples(library: Library) -> dict[str, dict]:
    """Sample name -> OpenAPI example of its flight id, for the samples in ``library``."""
    try:
        rows = library.list_rows()
    except Exception:  # the schema must render even while the library is closed or broken
        return {}
    return {r["name"]: {"summary": f"bundled sample “{r['name']}”", "value": r["id"]} for r in rows if r["sample"]}


def _with_examples(base: dict, examples: dict[str, dict]) -> dict:
    """A copy of the schema ``base`` with the samples' ids as examples of every ``flight_id`` and of evaluate."""
    schema = copy.deepcopy(base)
    if not examples:
        return schema
    for ops in schema.get("paths", {}).values():
        for op in ops.values():
            for param in op.get("parameters", []):
                if param.get("name") == "flight_id":
                    param["examples"] = examples
    evaluate = schema["paths"].get("/api/evaluate", {}).get("post", {})
    content = evaluate.get("requestBody", {}).get("content", {}).get("application/json")
    if content is not None:
        content.setdefault("examples", {})["samples"] = {
            "summary": "every bundled sample, lasso trained leave-one-flight-out",
            "value": {"flight_ids": [e["value"] for e in examples.values()], "methods": ["triangle", "lasso", "wpm"],
                      "lasso_train": "library", "draws": 20, "seed": 0}}
    return schema


def install(app: FastAPI, library: Library) -> None:
    """Serve ``/openapi.json`` with the sample examples and Swagger UI at /docs, offline."""
    build = app.openapi
    # the schema with its examples, rebuilt only when the library's samples change (a deep copy of
    # the whole document per request cost more than the rest of the answer)
    memo: dict = {"key": None, "schema": None}

    def openapi() -> dict:
        examples = _sample_examples(library)
        key = repr(sorted((name, e["value"]) for name, e in examples.items()))
        if memo["key"] != key:
            memo["schema"], memo["key"] = _with_examples(build(), examples), key
        return memo["schema"]

    app.openapi = openapi  # type: ignore[method-assign]
    assets = Assets()

    @app.get(f"{DOCS_PREFIX}/{{path:path}}", include_in_schema=False)
    async def docs_asset(path: str, request: Request):
        found = resolve(DOCS_ASSETS, path)
        if found is None:
            raise HTTPException(404, f"no docs asset {path}")
        return await assets.file(request, found, VENDOR_CACHE_CONTROL)

    @app.get("/docs", include_in_schema=False)
    async def docs():
        return get_swagger_ui_html(
            openapi_url=app.openapi_url,
            title="Homewind API",
            swagger_js_url=f"{DOCS_PREFIX}/swagger-ui-bundle.js",
            swagger_css_url=f"{DOCS_PREFIX}/swagger-ui.css",
            swagger_favicon_url=f"{DOCS_PREFIX}/favicon.png",
            # validatorUrl None: no badge from the public validator service (a third-party request)
            swagger_ui_parameters={"persistAuthorization": True, "displayRequestDuration": True,
                                   "defaultModelsExpandDepth": 0, "validatorUrl": None},
        )
