"""Fixtures for the API tests: in-process apps (TestClient) and real ``homewind serve`` processes.

Every app gets its own temporary data dir. Building a library with the four bundled
samples costs a few seconds of parsing, so it is built once per session
(``sample_library``) and copied for each app or server that needs one.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from fastapi.testclient import TestClient

from homewind.api.app import create_app
from homewind.api.routers.samples import load_samples
from homewind.api.settings import Settings
from homewind.api.storage import Library
from tests.conftest import REPO, SAMPLES

VENV_BIN = Path(sys.executable).parent
SERVER_START_TIMEOUT_S = 60.0  # generous: the machine is shared and the first start imports pandas/sklearn


def sample_file(name: str, role: str = "log") -> bytes:
    """Bytes of a bundled sample's file (role "log" or "anemometer")."""
    return (SAMPLES / name / ("flight.csv" if role == "log" else "anemometer.txt")).read_bytes()


def sample_variant(name: str, salt: int = 0) -> bytes:
    """A bundled sample's log as other bytes, the same flight: CRLF line ends plus ``salt`` blank lines at the end,
    so a test's upload is no duplicate of another test's (pick a ``salt`` of your own)."""
    return sample_file(name).replace(b"\n", b"\r\n") + b"\r\n" * salt


@pytest.fixture(scope="session")
def sample_library(tmp_path_factory) -> Path:
    """A data dir holding the bundled samples (built once; copy it, never write to it)."""
    d = tmp_path_factory.mktemp("sample-library")
    lib = Library(d).open()
    ids = load_samples(lib, SAMPLES)
    lib.close()
    assert len(ids) == 4, "the four bundled samples should load"
    return d


def copy_library(src: Path, dest: Path) -> Path:
    """A private copy of a library data dir."""
    shutil.copytree(src, dest)
    return dest


@pytest.fixture
def make_client(tmp_path):
    """Factory: ``make_client(library=None, **settings) -> TestClient`` (entered; closed after the test)."""
    clients = []

    def make(library: Path | None = None, raise_server_exceptions: bool = True, **settings) -> TestClient:
        data = tmp_path / f"data{len(clients)}"
        if library is not None:
            copy_library(library, data)
        settings.setdefault("load_samples", False)
        app = create_app(Settings(data_dir=data, **settings))
        client = TestClient(app, raise_server_exceptions=raise_server_exceptions)
        client.__enter__()
        clients.append(client)
        return client

    yield make
    for c in clients:
        c.__exit__(None, None, None)


@pytest.fixture(scope="module")
def lib_client(sample_library, tmp_path_factory):
    """A module-wide TestClient on a copy of the sample library (tests may add flights, not delete samples)."""
    data = copy_library(sample_library, tmp_path_factory.mktemp("lib") / "data")
    with TestClient(create_app(Settings(data_dir=data, load_samples=False))) as client:
        yield client


def sample_ids(client) -> dict[str, str]:
    """Sample name -> flight id in the client's library."""
    return {r["name"]: r["id"] for r in client.get("/api/flights").json()["flights"] if r["sample"]}


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """A real ``homewind serve`` subprocess on 127.0.0.1."""

    def __init__(self, data_dir: Path, log_path: Path, env: dict | None = None, samples: bool = False,
                 log_level: str | None = "warning"):
        self.log_level = log_level
        self.data_dir = data_dir
        self.log_path = log_path
        self.env = {**os.environ, **(env or {})}
        self.samples = samples
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.proc: subprocess.Popen | None = None

    def start(self) -> Server:
        cmd = [str(VENV_BIN / "homewind"), "serve", "--host", "127.0.0.1", "--port", str(self.port),
               "--data-dir", str(self.data_dir)]  # fmt: skip
        if self.log_level:  # None: the level comes from HOMEWIND_LOG_LEVEL
            cmd += ["--log-level", self.log_level]
        if not self.samples:
            cmd.append("--no-samples")
        self._log = open(self.log_path, "ab")
        self.proc = subprocess.Popen(cmd, cwd=REPO, env=self.env, stdout=self._log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + SERVER_START_TIMEOUT_S
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"homewind serve exited with {self.proc.returncode}: {self.log_path.read_text()}")
            try:
                if httpx.get(self.url + "/api/health", timeout=1.0).status_code == 200:
                    return self
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"homewind serve did not answer within {SERVER_START_TIMEOUT_S} s")

    def kill9(self) -> None:
        """SIGKILL: no shutdown handler runs (a crash)."""
        if self.proc is not None and self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
            self.proc.wait(10)
        self._log.close()

    def stop(self) -> None:
        """SIGTERM and wait (uvicorn shuts down cleanly)."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        if not self._log.closed:
            self._log.close()


@pytest.fixture
def serve(tmp_path):
    """Factory: ``serve(data_dir=None, env=None, samples=False, log_level="warning", library=None) -> Server``
    (started; stopped after the test). ``library``: a data dir copied into the server's first (a server with
    ``samples=True`` on a copy of ``sample_library`` finds them loaded and skips loading them: the same library
    as its own first start makes, ~1.3 s sooner)."""
    servers = []

    def start(data_dir: Path | None = None, env: dict | None = None, samples: bool = False,
              log_level: str | None = "warning", library: Path | None = None) -> Server:
        data_dir = data_dir or tmp_path / f"serve{len(servers)}"
        if library is not None:  # e.g. sample_library: the samples as data, without parsing them again at start
            copy_library(library, data_dir)
        s = Server(data_dir, tmp_path / f"serve{len(servers)}.log", env=env, samples=samples, log_level=log_level)
        servers.append(s)
        return s.start()

    yield start
    for s in servers:
        s.stop()
