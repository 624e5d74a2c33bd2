"""Browser tests: a REAL ``homewind serve`` subprocess + Debian Chromium driven by Playwright.

The server runs on a free 127.0.0.1 port with a fresh data dir (the bundled samples are
loaded on first start). Every page is watched: a request to any host other than 127.0.0.1
is blocked and fails the test, and so does an uncaught page error or a console error.
Each test saves a screenshot under ``artefacts/`` (git-ignored) for a human to look at.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import urllib.error
import urllib.request
from contextlib import contextmanager
from pathlib import Path

import pytest

from tests.e2e.helpers import REPO, Server, _free_port, check_page, open_page
from tests.e2e.tileserver import TileServer

CHROMIUM = Path("/usr/bin/chromium")
# Flags for Debian Chromium in a container: no sandbox (no user namespaces), no GPU, nothing
# that phones home (component updates, sync, background networking, QUIC probes).
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]
# Startup budget of the server [s]: first start imports numpy/pandas and ingests the four
# bundled samples (measured ~35 s on the shared 2-core machine under load).
SERVER_START_TIMEOUT_S = 120.0
TEST_TOKEN = "e2e-token-not-a-secret"

if not CHROMIUM.exists():
    # not a skip: the browser suite is part of the acceptance, and `make test` installs it
    raise pytest.UsageError(f"{CHROMIUM} is absent: run `make test` (it installs Debian chromium) "
                            "or `apt-get install chromium`")

from playwright.sync_api import sync_playwright  # noqa: E402  (after the skip: needs the browser)


@contextmanager
def running_server(data_dir: Path, *extra_args: str, token: str = "", env: dict[str, str] | None = None):
    """``homewind serve`` on a free 127.0.0.1 port until the block ends; yields a Server.

    ``env``: extra ``HOMEWIND_*`` settings (e.g. the base map's tile URL).
    """
    port = _free_port()
    log = open(data_dir / "server.log", "wb")
    env = {**os.environ, "HOMEWIND_API_TOKEN": token, **(env or {})}
    proc = subprocess.Popen(
        [sys.executable, "-m", "homewind", "serve", "--host", "127.0.0.1", "--port", str(port),
         "--data-dir", str(data_dir), *extra_args],
        stdout=log, stderr=subprocess.STDOUT, env=env, cwd=REPO,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + SERVER_START_TIMEOUT_S
        while True:
            if proc.poll() is not None:
                pytest.fail(f"homewind serve exited with {proc.returncode}:\n{(data_dir / 'server.log').read_text()[-3000:]}")
            try:
                with urllib.request.urlopen(base + "/api/health", timeout=2) as resp:
                    if resp.status == 200:
                        break
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                pass
            if time.monotonic() > deadline:
                pytest.fail(f"homewind serve did not answer /api/health within {SERVER_START_TIMEOUT_S} s")
            time.sleep(0.05)  # a local health check costs ~1 ms: poll often, answer as soon as it is up
        yield Server(base, data_dir, proc)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


@pytest.fixture(scope="session")
def server(tmp_path_factory) -> Server:
    """The shared server, with the bundled samples loaded into a fresh library."""
    with running_server(tmp_path_factory.mktemp("homewind-data")) as srv:
        yield srv


@pytest.fixture()
def token_server(tmp_path) -> Server:
    """A server that wants ``Authorization: Bearer`` on writes (no samples: quick to start)."""
    with running_server(tmp_path, "--no-samples", token=TEST_TOKEN) as srv:
        srv.token = TEST_TOKEN
        yield srv


TILE_ATTRIBUTION = "Test tiles made by the e2e suite"


@pytest.fixture(scope="session")
def tile_server():
    """A local XYZ tile server (127.0.0.1, PNG tiles made by the test)."""
    with TileServer() as tiles:
        yield tiles


@pytest.fixture(scope="session")
def map_server(tmp_path_factory, tile_server) -> Server:
    """A server with the base map on (HOMEWIND_TILE_URL = the local tile server) and the samples."""
    env = {"HOMEWIND_TILE_URL": tile_server.template, "HOMEWIND_TILE_ATTRIBUTION": TILE_ATTRIBUTION}
    with running_server(tmp_path_factory.mktemp("homewind-map-data"), env=env) as srv:
        srv.tiles = tile_server
        yield srv


@pytest.fixture(scope="session")
def browser():
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture()
def page(browser, server, request):
    """A fresh 1280×800 page on the server; fails the test on foreign requests or JS errors."""
    pg = open_page(browser, server)
    yield pg
    check_page(pg, request.node.name)


