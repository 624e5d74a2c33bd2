"""Helpers of the browser tests: the server handle, watched pages, waits (no fixtures here)."""

from __future__ import annotations

import json
import socket
import subprocess
import urllib.error
import urllib.request
from pathlib import Path
from urllib.parse import urlsplit

REPO = Path(__file__).resolve().parents[2]
ARTEFACTS = REPO / "artefacts"
# Budget of one page becoming ready [ms]: a rescue of 7 methods × the default draws plus the
# plots; generous because the machine is shared.
READY_TIMEOUT_MS = 60_000
LOCAL_HOSTS = {"127.0.0.1"}
LOCAL_SCHEMES = {"data", "blob", "about"}


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """A running ``homewind serve``: its base URL and a tiny JSON client for test set-up."""

    def __init__(self, base: str, data_dir: Path, proc: subprocess.Popen):
        self.base = base
        self.data_dir = data_dir
        self.proc = proc

    def json(self, method: str, path: str, body: dict | None = None):
        data = json.dumps(body).encode() if body is not None else None
        req = urllib.request.Request(self.base + path, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=120) as resp:
                raw = resp.read()
                return resp.status, json.loads(raw) if raw else None
        except urllib.error.HTTPError as exc:
            return exc.code, json.loads(exc.read() or b"null")

    def upload(self, path: Path, name: str | None = None, fields: dict[str, str] | None = None,
               payload: bytes | None = None) -> tuple[int, dict]:
        """POST /api/flights with one file (multipart built by hand: stdlib only).

        ``fields``: text fields of the form (e.g. ``strip_location``); ``payload``: bytes to send
        instead of the file's (a variant of a sample, so the library does not take it for a duplicate).
        """
        boundary = "homewind-e2e-boundary"
        payload = path.read_bytes() if payload is None else payload
        parts = [
            f"--{boundary}\r\nContent-Disposition: form-data; name=\"log\"; filename=\"{name or path.name}\"\r\n"
            "Content-Type: text/csv\r\n\r\n".encode() + payload + b"\r\n",
            *(f"--{boundary}\r\nContent-Disposition: form-data; name=\"{k}\"\r\n\r\n{v}\r\n".encode()
              for k, v in (fields or {}).items()),
            f"--{boundary}--\r\n".encode(),
        ]
        req = urllib.request.Request(self.base + "/api/flights", data=b"".join(parts), method="POST",
                                     headers={"Content-Type": f"multipart/form-data; boundary={boundary}"})
        try:
            with urllib.request.urlopen(req, timeout=120) as resp:
                return resp.status, json.loads(resp.read())
        except urllib.error.HTTPError as exc:
            return exc.code, json.loads(exc.read() or b"null")

    def flights(self) -> list[dict]:
        return self.json("GET", "/api/flights")[1]["flights"]

    def sample(self, name: str) -> dict:
        """The library row of a bundled sample whose name contains ``name``."""
        rows = [r for r in self.flights() if r["sample"] and name in r["name"].lower()]
        assert rows, f"no bundled sample named like {name!r} in {[r['name'] for r in self.flights()]}"
        return rows[0]


class PageWatch:
    """What a page did that a test must not allow: foreign requests, page and console errors."""

    def __init__(self):
        self.foreign: list[str] = []
        self.errors: list[str] = []
        self.allowed_console: list[str] = []

    def allow_console(self, fragment: str) -> None:
        """Accept console errors containing ``fragment`` (e.g. the 4xx of a bad upload)."""
        self.allowed_console.append(fragment)


def _watch(context, watch: PageWatch) -> None:
    def gate(route):
        url = route.request.url
        parts = urlsplit(url)
        if parts.scheme in LOCAL_SCHEMES or parts.hostname in LOCAL_HOSTS:
            route.continue_()
        else:
            watch.foreign.append(url)
            route.abort()

    context.route("**/*", gate)


def open_page(browser, server, viewport=(1280, 800)):
    """A new watched page (own context) on ``server``; check it with :func:`check_page`."""
    context = browser.new_context(viewport={"width": viewport[0], "height": viewport[1]}, accept_downloads=True)
    watch = PageWatch()
    _watch(context, watch)
    pg = context.new_page()
    pg.set_default_timeout(READY_TIMEOUT_MS)
    pg.on("pageerror", lambda exc: watch.errors.append(f"page error: {exc}"))

    def on_console(msg):
        if msg.type == "error" and not any(f in msg.text for f in watch.allowed_console):
            watch.errors.append(f"console error: {msg.text}")

    pg.on("console", on_console)
    pg.watch = watch
    pg.server = server
    return pg


def check_page(pg, shot_name: str) -> None:
    """Save a full-page screenshot, close the page, fail on foreign requests or JS errors.

    JPEG (quality 85): Chromium encodes a full page of plots about twice as fast as PNG (~0.1 s a test)."""
    ARTEFACTS.mkdir(exist_ok=True)
    try:
        pg.screenshot(path=str(ARTEFACTS / f"e2e-{shot_name}.jpg"), full_page=True, type="jpeg", quality=85)
    finally:
        pg.context.close()
    assert not pg.watch.foreign, f"requests left 127.0.0.1: {pg.watch.foreign}"
    assert not pg.watch.errors, "\n".join(pg.watch.errors)


def wait_ready(pg, view: str) -> None:
    """Wait until ``view`` is routed and says it is ready (plots drawn, controls enabled).

    The view name matters: right after a navigation the previous view's ready flag is still
    up until the router runs. On the flight page the flag also drops the moment a setting
    changes and comes back once the result of the new settings is drawn (or refused), so
    this waits for that result too.
    """
    pg.wait_for_selector(f"#app[data-view={view}][data-ready=true]", timeout=READY_TIMEOUT_MS)


def wait_idle(pg) -> None:
    """Wait until no rescue request is pending or in flight and the last one has been drawn
    (the status is idle and the page's ready flag is up again)."""
    pg.wait_for_function(
        "() => { const s = document.getElementById('rescue-status');"
        " return s && s.dataset.busy === 'false' && document.getElementById('app').dataset.ready === 'true'; }",
        timeout=READY_TIMEOUT_MS,
    )


def open_flight(pg, flight_id: str, query: str = "") -> None:
    """Navigate to a flight's view (``query``: its URL state) and wait for its first result."""
    pg.goto(f"{pg.server.base}/#/flight/{flight_id}" + (f"?{query}" if query else ""))
    wait_ready(pg, "flight")
    wait_idle(pg)


def wait_loss_sweep(pg) -> None:
    """Wait until the loss-sweep panel shows an answer (plot and table, or the refusal)."""
    pg.wait_for_function(
        "() => { const s = document.getElementById('loss-sweep-status');"
        " return s && s.dataset.busy === 'false' && (!!s.dataset.request || s.classList.contains('failed')); }",
        timeout=READY_TIMEOUT_MS,
    )


def open_loss_sweep(pg) -> None:
    """Scroll the loss-sweep panel into view (it is computed only then) and wait for it."""
    pg.locator("#loss-sweep-panel").scroll_into_view_if_needed()
    wait_loss_sweep(pg)


def upload_in_library(pg, path) -> None:
    """Open the library, choose ``path`` as the flight log and press Upload (no wait for the outcome)."""
    pg.goto(f"{pg.server.base}/#/library")
    wait_ready(pg, "library")
    pg.set_input_files("#log-file", str(path))
    pg.click("#upload-button")


def upload_refused(pg, path):
    """Upload ``path`` in the library, expecting the server's 400; the shown error message (a Locator)."""
    pg.watch.allow_console("status of 400")
    upload_in_library(pg, path)
    message = pg.locator("#upload-error [data-testid=error-message]")
    message.wait_for()
    return message


def shown_flight_id(pg) -> str:
    """The id of the flight the page shows (from its ``#/flight/<id>?...`` URL)."""
    return pg.url.split("#/flight/")[1].split("?")[0]


def upload_and_open(pg) -> dict:
    """Press Upload, follow to the flight (new, or the stored one it duplicates) and return its library row."""
    pg.click("#upload-button")
    open_uploaded(pg)
    wait_ready(pg, "flight")
    return pg.server.json("GET", f"/api/flights/{shown_flight_id(pg)}")[1]["flight"]


def screen_result(pg, flight_id: str) -> dict:
    """The API's own answer to the request the flight page sent last (its ``data-request``)."""
    request = json.loads(pg.locator("#rescue-status").get_attribute("data-request"))
    status, result = pg.server.json("POST", f"/api/flights/{flight_id}/rescue", request)
    assert status == 200, result
    return result


def open_uploaded(pg) -> None:
    """After pressing Upload: wait for the new flight's view, or, when the library already had these
    files (issue 12: nothing is added, the page links to the stored flight), follow that link."""
    pg.wait_for_function("() => location.hash.startsWith('#/flight/') || !!document.getElementById('duplicate-link')",
                         timeout=READY_TIMEOUT_MS, polling=100)
    if not pg.evaluate("location.hash.startsWith('#/flight/')"):
        pg.click("#duplicate-link")
    pg.wait_for_url("**/#/flight/**")


HOVER_ATTEMPTS = 4
HOVER_WAIT_MS = 5000  # per attempt: a hover that registers paints its cursor in well under 0.1 s


def hover_until(pg, x: float, y: float, condition: str, arg=None) -> None:
    """Move the mouse to page pixel (x, y), approaching from a few pixels away, until the JS
    ``condition`` holds (polled every 100 ms).

    A single synthetic jump sometimes fires no Plotly hover at all (Plotly throttles its hover
    checks; about one move in ten in headless Chromium): a real mouse sends many moves, so each
    attempt sends a short run of them, a pixel lower each time."""
    for attempt in range(HOVER_ATTEMPTS):
        pg.mouse.move(x - 6, y + attempt)
        pg.mouse.move(x, y + attempt, steps=4)
        try:
            pg.wait_for_function(condition, arg=arg, polling=100, timeout=HOVER_WAIT_MS)
            return
        except Exception:  # playwright's TimeoutError: move again
            if attempt == HOVER_ATTEMPTS - 1:
                raise
