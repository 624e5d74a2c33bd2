"""The FastAPI application: ``create_app(settings)``.

Layers of one request, outermost first: AccessLog (one JSON line per request) -> GZip (JSON
and HTML bodies; static files come pre-compressed) -> CORS (only when origins are
configured) -> TokenGuard (401 for writes without the token, before any body byte is read)
-> BodyLimit (413 past ``max_upload_bytes``, counted while streaming) -> FastAPI routing,
with every error turned into the ``{"error": {...}}`` body in :mod:`homewind.api.errors`.

Besides /api, the app serves the dashboard: ``/`` is ``frontend/index.html``, other paths
are files of ``frontend/`` (never outside it), ``/vendor/plotly.min.js`` is the plotly.js
bundled in the ``plotly`` Python package, and /docs uses the Swagger UI bundle of
``fastapi-offline``: no CDN anywhere. Static files carry ETag and Cache-Control
(:mod:`homewind.api.static`).
"""

from __future__ import annotations

import logging
import threading
from contextlib import asynccontextmanager
from pathlib import Path

import plotly
from fastapi import FastAPI, Request
from fastapi.middleware.cors import CORSMiddleware
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.middleware.gzip import GZipMiddleware

from homewind import __version__
from homewind.api import errors, openapi
from homewind.api.accesslog import AccessLog
from homewind.api.cache import ResultCache
from homewind.api.echo import PATH_ECHO_CHARS, echo
from homewind.api.guards import BodyLimit, TokenGuard
from homewind.api.routers import analyses, config, exports, flights, health, replay, report, samples
from homewind.api.runner import AnalysisRunner
from homewind.api.security import SecurityHeaders
from homewind.api.settings import Settings
from homewind.api.state import AppState
from homewind.api.static import APP_CACHE_CONTROL, VENDOR_CACHE_CONTROL, Assets, resolve
from homewind.api.storage import Library

log = logging.getLogger("homewind.api")

SERIES_CACHE_SIZE = 32  # rendered series (~0.2 MB each at 3000 points)
PLOTLY_JS = Path(plotly.__file__).resolve().parent / "package_data" / "plotly.min.js"
# Dynamic bodies: zlib's level 6 gives within ~3 % of level 9's size at a third of its CPU, and a
# rescue result (0.3 MB) is compressed on every request; 1 KB floor: smaller bodies gain nothing.
GZIP_LEVEL = 6
GZIP_MIN_BYTES = 1024


def _mount_frontend(app: FastAPI, frontend_dir: Path) -> None:
    assets = Assets()

    # GET and HEAD (`curl -I`, link checkers, uptime probes): a static file answers both
    @app.api_route("/vendor/plotly.min.js", methods=["GET", "HEAD"], include_in_schema=False)
    async def plotly_js(request: Request):
        return await assets.file(request, PLOTLY_JS, VENDOR_CACHE_CONTROL, media_type="text/javascript")

    @app.api_route("/", methods=["GET", "HEAD"], include_in_schema=False)
    async def index(request: Request):
        page = frontend_dir / "index.html"
        if not page.is_file():
            raise HTTPException(404, f"the dashboard is not installed (no {page.name} in {frontend_dir})")
        return await assets.file(request, page, APP_CACHE_CONTROL, media_type="text/html")

    # A GET-only catch-all, registered last: unlike a Mount at "/", it leaves wrong
    # methods on API paths to the API routes (405), and /api/... never reads a file.
    @app.api_route("/{path:path}", methods=["GET", "HEAD"], include_in_schema=False)
    async def frontend_file(path: str, request: Request):
        if path == "api" or path.startswith("api/"):
            if request.method == "HEAD":  # HEAD is for the static files; the API answers GET only
                raise HTTPException(405, f"HEAD {echo('/' + path, PATH_ECHO_CHARS, quote=False)}: the API takes GET (and POST/DELETE where documented)")
            raise HTTPException(404, f"no route GET {echo('/' + path, PATH_ECHO_CHARS, quote=False)}")
        found = resolve(frontend_dir, path)
        if found is None:
            raise HTTPException(404, f"no file {echo('/' + path, PATH_ECHO_CHARS, quote=False)}")
        return await assets.file(request, found, APP_CACHE_CONTROL)


def create_app(settings: Settings | None = None) -> FastAPI:
    """A Homewind web service on ``settings`` (default: from the ``HOMEWIND_*`` environment).

    The library is opened (and orphan files swept) when the app starts, and the bundled
    samples loaded into an empty library when ``settings.load_samples``.
    """
    settings = settings or Settings()
    library = Library(settings.data_dir, settings.database_path, cache_size=settings.flight_cache_size)
    runner = AnalysisRunner(library, settings.analysis_workers, settings.analysis_timeout_s,
                            settings.max_work, isolation=settings.analysis_isolation,
                            max_rss_mb=settings.analysis_worker_max_rss_mb)
    state = AppState(
        settings=settings,
        library=library,
        runner=runner,
        results=ResultCache(settings.result_cache_size),
        series_cache=ResultCache(SERIES_CACHE_SIZE if settings.result_cache_size else 0),
    )

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        await run_in_threadpool(library.open)
        # the first worker starts while the samples load (and the first request finds it ready)
        warming = threading.Thread(target=runner.warm, name="homewind-warm", daemon=True)
        warming.start()
        if settings.load_samples:
            loaded = await run_in_threadpool(samples.load_samples, library, settings.samples_dir)
            if loaded:
                log.info("loaded %d bundled samples into %s", len(loaded), settings.data_dir)
        try:
            yield
        finally:
            runner.shutdown()
            library.close()

    app = FastAPI(
        title="Homewind",
        version=__version__,
        description="GNSS-free return-home analysis for drones: upload DJI logs (+ TriSonica airflow), "
        "rebuild the route, cut GNSS, fly the return methods in one simulator. SI units throughout "
        "(m, s, m/s; angles in degrees). Every error is `{\"error\": {\"code\", \"message\", ...}}`.",
        lifespan=lifespan,
        openapi_tags=openapi.TAGS,
        license_info={"name": "MIT", "identifier": "MIT"},
        docs_url=None,  # openapi.install serves /docs from local files (offline first)
        redoc_url=None,  # no offline ReDoc: its bundle loads its logo from a CDN
    )
    app.state.homewind = state
    errors.install(app)
    for module in (health, config, samples, flights, analyses, exports, report, replay):
        app.include_router(module.router)
    openapi.install(app, library)
    _mount_frontend(app, Path(settings.frontend_dir))

    # add_middleware wraps: the last one added is the outermost
    app.add_middleware(BodyLimit, limit=settings.max_upload_bytes)
    app.add_middleware(TokenGuard, token=settings.token)
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["GET", "POST", "DELETE"],
            allow_headers=["Authorization", "Content-Type"],
        )
    app.add_middleware(GZipMiddleware, minimum_size=GZIP_MIN_BYTES, compresslevel=GZIP_LEVEL)
    app.add_middleware(SecurityHeaders, tile_origin=settings.tile_origin)  # outside the guards: a 401 or a 413 carries the headers too
    app.add_middleware(AccessLog)
    return app
