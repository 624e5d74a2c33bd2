"""Service settings, read from the environment (prefix ``HOMEWIND_``) by pydantic-settings.

Every limit the API enforces is here, with its unit, so an operator can see and change
them in one place (``HOMEWIND_MAX_UPLOAD_BYTES=1000000 homewind serve``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal
from urllib.parse import urlsplit

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from homewind.core.budget import DEFAULT_MAX_ELEMENT_STEPS

# The dashboard and the bundled samples ship inside the package (homewind/_data, see pyproject.toml):
# copies in an installed wheel, symlinks to the repository's frontend/ and samples/ in a checkout.
_DATA = Path(__file__).resolve().parents[1] / "_data"

MIB = 1024 * 1024


class Settings(BaseSettings):
    """Settings of one Homewind web service.

    ``data_dir``: where the library lives (SQLite database, original uploads by sha256,
    parsed-array cache, temp files). ``database_url``: only ``sqlite:///PATH`` is
    supported; empty means ``sqlite:///<data_dir>/library.sqlite3``.
    ``max_upload_bytes`` [bytes]: the whole request body of one request (the log, the
    anemometer log and the form fields together). ``max_rows`` [lines]: lines of one
    uploaded file (a cheap count done before parsing). ``analysis_timeout_s`` [s]: wall
    time an analysis may take, queueing included, before the request gets a 504; the simulator
    checks it between chunks, so a timed-out analysis also stops computing.
    ``max_work`` [element-steps]: ceiling of simulated work of one request
    (draws × methods × cells × instants × return steps); more is refused with a 422 before it starts.
    ``analysis_workers``: worker processes (or threads) running the CPU-bound work of requests.
    ``analysis_isolation``: ``process`` (each call on a worker process, killed at the deadline or when
    the client disconnects) or ``thread`` (a thread pool in the server: for embedding; the simulator
    still stops at the deadline, other work cannot be stopped). ``analysis_worker_max_rss_mb`` [MiB]: a
    worker process resident above this after a call is replaced, so the memory of a peak goes back to
    the system (0 = never). ``dask_scheduler``: ``POST /api/evaluate`` runs one task per flight on this
    dask.distributed cluster (``tcp://HOST:PORT``, or ``local:N`` for a cluster of N processes started
    per request) whose workers read this data dir; unset, the evaluation runs on one analysis worker.
    ``dask_connect_timeout_s`` [s]: how long that ``tcp://`` scheduler may take to answer before the
    request is a 503 ``cluster_unavailable``. ``log_level``: of the ``homewind``
    loggers, among them the one JSON line per request (``homewind.access``, at ``info``). ``flight_cache_size`` /
    ``result_cache_size``: parsed flights / rendered rescue and sweep responses kept in memory. ``api_token``: when set,
    every POST/DELETE needs ``Authorization: Bearer <token>``. ``cors_origins``: a JSON list
    in the environment (``HOMEWIND_CORS_ORIGINS='["http://localhost:5173"]'``); empty = no CORS
    (the dashboard is served from the same origin and needs none).
    ``tile_url``: an XYZ raster tile template (``https://tiles.example.org/{z}/{x}/{y}.png``) that
    puts a base map under the dashboard's 2D route; empty (the default) = no map, and the
    dashboard makes no request off this server. Only the template's origin is added to the
    dashboard's Content-Security-Policy (images and connections), and only when it is set.
    ``tile_attribution``: the credit line the tile provider asks for, shown on the map.
    """

    model_config = SettingsConfigDict(env_prefix="HOMEWIND_", extra="ignore")

    data_dir: Path = Path("data")
    database_url: str = ""
    max_upload_bytes: int = Field(64 * MIB, ge=1)
    max_rows: int = Field(2_000_000, ge=1)
    api_token: SecretStr | None = None
    cors_origins: list[str] = Field(default_factory=list)
    analysis_timeout_s: float = Field(120.0, gt=0)
    analysis_workers: int = Field(2, ge=1, le=64)
    max_work: int = Field(DEFAULT_MAX_ELEMENT_STEPS, ge=1)
    analysis_isolation: Literal["process", "thread"] = "process"
    dask_scheduler: str | None = None
    dask_connect_timeout_s: float = Field(10.0, gt=0)  # service.fleet.CONNECT_TIMEOUT_S
    # [MiB] a worker idles at ~250 MB and a 1 000-draw rescue of a 60-minute flight peaks at ~330 MB
    # (bench_rescue); a worker past 1 GiB has kept a peak nobody needs any more
    analysis_worker_max_rss_mb: int = Field(1024, ge=0)
    flight_cache_size: int = Field(32, ge=0)
    result_cache_size: int = Field(64, ge=0)
    load_samples: bool = True
    samples_dir: Path = _DATA / "samples"
    frontend_dir: Path = _DATA / "frontend"
    log_level: Literal["critical", "error", "warning", "info", "debug"] = "info"
    tile_url: str = ""
    tile_attribution: str = Field("", max_length=500)

    @field_validator("tile_url", mode="after")
    @classmethod
    def _check_tile_url(cls, value: str) -> str:
        value = value.strip()
        if not value:
            return ""
        parts = urlsplit(value)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValueError(f"HOMEWIND_TILE_URL must be an http(s) URL, got {value[:80]!r}")
        missing = [p for p in ("{z}", "{x}", "{y}") if p not in value]
        if missing:
            raise ValueError(f"HOMEWIND_TILE_URL must contain {{z}}, {{x}} and {{y}} (missing {', '.join(missing)})")
        return value

    @property
    def tile_origin(self) -> str | None:
        """``scheme://host[:port]`` of the tile server, or None when there is no base map."""
        if not self.tile_url:
            return None
        parts = urlsplit(self.tile_url)
        return f"{parts.scheme}://{parts.netloc}"

    @field_validator("dask_scheduler", mode="before")
    @classmethod
    def _dask_scheduler(cls, value):
        if value in ("", None):
            return None
        value = str(value).strip()
        if not (value == "local" or value.startswith("local:") or "://" in value):
            raise ValueError(f"HOMEWIND_DASK_SCHEDULER must be local, local:N or tcp://HOST:PORT, got {value!r}")
        return value

    @field_validator("log_level", mode="before")
    @classmethod
    def _lower_level(cls, value):
        return value.lower() if isinstance(value, str) else value

    @field_validator("api_token", mode="before")
    @classmethod
    def _empty_token_is_none(cls, value):
        # HOMEWIND_API_TOKEN="" (a common docker-compose default) means "no token".
        return None if value in ("", None) else value

    @property
    def database_path(self) -> Path:
        """Filesystem path of the SQLite database (from ``database_url`` or the data dir)."""
        url = self.database_url.strip()
        if not url:
            return self.data_dir / "library.sqlite3"
        prefix = "sqlite:///"
        if not url.startswith(prefix) or len(url) == len(prefix):
            raise ValueError(f"HOMEWIND_DATABASE_URL must look like sqlite:///PATH, got {url!r}")
        return Path(url[len(prefix) :])

    @property
    def token(self) -> str | None:
        """The API token in clear, or None when writes are open."""
        return self.api_token.get_secret_value() if self.api_token is not None else None
