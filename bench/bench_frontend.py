"""Frontend benchmark: a 30-minute flight, from navigation to an interactive flight view.

A 30-minute synthetic survey (``homewind.synth``: the bundled "survey" mission with more
lanes, 10 Hz Airdata CSV + 5 Hz TriSonica log) is uploaded to a real ``homewind serve`` on
127.0.0.1. Then Debian Chromium (Playwright) opens the flight view and we time two moments:

* **interactive**: summary, time series and the 2D forward route drawn and the controls
  enabled (``#app[data-interactive=true]``): the goal is < 2 s on loopback. (The 3D route
  is a tab, drawn when opened: software WebGL would otherwise hold up every frame.)
* **first result**: the default rescue (physical preset, seven methods, the defaults table's 100 draws) is back
  and its table, routes and landing cloud drawn (``#app[data-ready=true]``); dominated by
  the server's simulation time, reported for information.

Three ways of arriving, each run in a fresh browser context:

* ``in-app``: the real upload flow: the library page is open (plotly.js already loaded)
  and the app switches to ``#/flight/<id>``;
* ``warm load``: a full page load with the browser cache and V8 code cache primed;
* ``cold load``: the first page load of an empty profile (4.8 MB of plotly.js to compile).

"wall clock" is measured by this script around the Playwright call (browser process work
included); "page clock" is the page's own performance timeline, from navigation start (a
load) or from the router's ``homewind:route`` mark (in-app) to ``homewind:interactive``.
Median and worst of ``RUNS`` contexts.

**Cold-load transfer**: the bytes on the wire (encoded bodies + headers, as Chromium counts
them) of a first visit to the flight view in an empty profile, every request until the
first result is drawn; the goal is <= 2 MB. A second visit in the same context gives the
warm-load transfer (what revalidation with ETag / 304 and Cache-Control leaves).

**Base map (issue 12)**: the same flight served twice in the same run, by a server without a tile
URL (the baseline) and by one with ``HOMEWIND_TILE_URL`` pointing at a local tile server
(tests/e2e/tileserver.py, PNG tiles made on 127.0.0.1): the warm-load time to interactive of each,
median of ``RUNS``; the goal is <= 2 s with the map on.

**Hover latency**: on the flight view (map on and off), the mouse is moved over the time series at
``HOVER_MOVES`` places, 150 ms apart; each latency runs from the ``mousemove`` event to the page's
``homewind:cursor`` event, which the view fires one animation frame after every plot has moved its
time cursor (so the browser has painted it). Goal: <= 50 ms (median and p90 printed).

Run: ``python bench/bench_frontend.py`` (``--transfer`` measures only the transfer, ``--map`` only
the base map and the hover latency).
"""

from __future__ import annotations

import argparse
import json
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from dataclasses import replace
from pathlib import Path

from homewind.synth.mission import simulate_mission
from homewind.synth.presets import get_preset
from homewind.synth.writers import airdata_csv, trisonica_log

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))   # the tile server lives with the browser tests
from tests.e2e.tileserver import TileServer  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run", "--disable-quic"]
DURATION_S = 30 * 60
RUNS = 5
GOAL_INTERACTIVE_S = 2.0
SEED = 30
SERVER_START_TIMEOUT_S = 120.0
GOAL_COLD_TRANSFER_B = 2_000_000  # the goal: a cold dashboard load transfers <= 2 MB
GOAL_HOVER_MS = 50.0  # issue 12: hovering the time series moves the cursor within 50 ms
HOVER_MOVES = 30
HOVER_JS = """async ([xs, y]) => {
  const out = [];
  for (const x of xs) {
    const done = new Promise((r) => document.addEventListener("homewind:cursor", r, { once: true }));
    const target = document.elementFromPoint(x, y);
    const t0 = performance.now();
    target.dispatchEvent(new MouseEvent("mousemove", { clientX: x, clientY: y, bubbles: true, view: window }));
    const ok = await Promise.race([done.then(() => true), new Promise((r) => setTimeout(() => r(false), 1000))]);
    out.push(ok ? performance.now() - t0 : null);
    await new Promise((r) => setTimeout(r, 150));
  }
  return out;
}"""


def thirty_minute_flight() -> tuple[bytes, bytes, float]:
    """(Airdata CSV, TriSonica log, duration [s]) of a lawnmower survey lasting >= 30 min."""
    lanes = 22
    while True:
        points = []
        for i in range(lanes):
            north = 40.0 * i
            points += [(north, 0.0), (north, 400.0)] if i % 2 == 0 else [(north, 400.0), (north, 0.0)]
        params = replace(get_preset("survey"), name="bench30", title="30-minute survey", waypoints=tuple(points))
        syn = simulate_mission(params, SEED)
        duration = float(syn.flight.t[-1] - syn.flight.t[0])
        if duration >= DURATION_S:
            return airdata_csv(syn), trisonica_log(syn), duration
        lanes += 2


def multipart(files: dict[str, tuple[str, bytes]]) -> tuple[bytes, str]:
    boundary = "homewind-bench-boundary"
    parts = [f"--{boundary}\r\nContent-Disposition: form-data; name=\"{field}\"; filename=\"{name}\"\r\n"
             f"Content-Type: application/octet-stream\r\n\r\n".encode() + data + b"\r\n"
             for field, (name, data) in files.items()]
    return b"".join(parts) + f"--{boundary}--\r\n".encode(), f"multipart/form-data; boundary={boundary}"


def start_server(data_dir: Path, env: dict[str, str] | None = None) -> tuple[subprocess.Popen, str]:
    import os

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen([sys.executable, "-m", "homewind", "serve", "--host", "127.0.0.1", "--port", str(port),
                             "--data-dir", str(data_dir), "--no-samples", "--log-level", "warning"],
                            env={**os.environ, **(env or {})})
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + SERVER_START_TIMEOUT_S
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(base + "/api/health", timeout=2):
                return proc, base
        except OSError:
            if proc.poll() is not None:
                raise SystemExit(f"homewind serve exited with {proc.returncode}") from None
            time.sleep(0.3)
    proc.terminate()
    raise SystemExit("homewind serve did not start")


def timed(page, navigate, in_app: bool = False) -> tuple[float, float, float]:
    """(wall s to interactive, page-clock s to interactive, wall s to the first result)."""
    start = time.perf_counter()
    navigate()
    page.wait_for_selector("#app[data-view=flight][data-interactive=true]", timeout=120_000)
    interactive = time.perf_counter() - start
    assert page.locator("#controls[data-enabled=true]").count() == 1
    for plot in ("#route2d", "#timeseries"):
        assert page.locator(f"{plot}[data-rendered=true]").count() == 1, plot
    # wait for the result too, so the next run does not share the server with this one
    page.wait_for_selector("#app[data-view=flight][data-ready=true]", timeout=120_000)
    ready = time.perf_counter() - start
    origin = "m('homewind:route')" if in_app else "0"   # a load starts at navigation start = 0
    marks = page.evaluate(
        "() => { const m = (n) => performance.getEntriesByName(n, 'mark').pop().startTime;"
        f" return m('homewind:interactive') - {origin}; }}"
    )
    return interactive, marks / 1000.0, ready


def transfer(browser, url: str, compressed: bool = True) -> tuple[int, int, dict[str, int]]:
    """(cold bytes, warm bytes, cold bytes per path) of loading ``url`` twice in one fresh context.

    Bytes = encoded response body + response headers + request headers, from Chromium's own
    accounting (``Request.sizes()``): what crossed the loopback socket, compression included.
    ``compressed=False`` asks for ``Accept-Encoding: identity``: the same pages as the service
    sent them before gzip, the baseline the cold-load figure is compared with in the same run.
    """
    headers = {} if compressed else {"Accept-Encoding": "identity"}
    ctx = browser.new_context(viewport={"width": 1280, "height": 800}, extra_http_headers=headers)
    page = ctx.new_page()
    seen: list = []
    page.on("requestfinished", seen.append)

    def load() -> tuple[int, dict[str, int]]:
        seen.clear()
        page.goto(url)
        page.wait_for_selector("#app[data-view=flight][data-ready=true]", timeout=120_000)
        per: dict[str, int] = {}
        for req in list(seen):
            sz = req.sizes()
            n = sz["responseBodySize"] + sz["responseHeadersSize"] + sz["requestHeadersSize"]
            path = req.url.split("://", 1)[-1].split("/", 1)[-1].split("?", 1)[0]
            per["/" + path] = per.get("/" + path, 0) + n
        return sum(per.values()), per

    cold, per = load()
    page.goto("about:blank")
    warm, _ = load()
    ctx.close()
    return cold, warm, per


def upload(base: str, csv_bytes: bytes, anem_bytes: bytes) -> str:
    body, ctype = multipart({"log": ("bench30.csv", csv_bytes), "anemometer": ("bench30-anemometer.txt", anem_bytes)})
    req = urllib.request.Request(base + "/api/flights", data=body, method="POST", headers={"Content-Type": ctype})
    with urllib.request.urlopen(req, timeout=300) as resp:
        return json.loads(resp.read())["flight"]["id"]


def hover_latency(page) -> list[float | None]:
    """Latencies [ms] of HOVER_MOVES mouse moves over the time series (None: no cursor within 1 s)."""
    page.locator("#timeseries").scroll_into_view_if_needed()
    xs, y = page.evaluate(
        """(n) => { const el = document.getElementById('timeseries'); const xa = el._fullLayout.xaxis;
             const r = el.getBoundingClientRect(); const lo = xa.range[0], hi = xa.range[1];
             const xs = []; for (let i = 0; i < n; i++) xs.push(r.left + xa._offset + xa.l2p(lo + (hi - lo) * (i + 0.5) / n));
             return [xs, r.top + el._fullLayout._size.t + 40]; }""", HOVER_MOVES)
    page.mouse.move(xs[0], y)   # a real pointer first, so Plotly knows the mouse is over the plot
    page.wait_for_timeout(300)
    return page.evaluate(HOVER_JS, [xs, y])


def bench_map(browser, csv_bytes: bytes, anem_bytes: bytes) -> None:
    """Warm load to interactive with the base map on vs off (same run), and the hover latency of each."""
    with tempfile.TemporaryDirectory() as tmp, TileServer() as tiles:
        servers = {}
        try:
            for label, env in (("map off", {}), ("map on", {"HOMEWIND_TILE_URL": tiles.template,
                                                           "HOMEWIND_TILE_ATTRIBUTION": "bench tiles"})):
                proc, base = start_server(Path(tmp) / label.replace(" ", "-"), env)
                servers[label] = (proc, base, upload(base, csv_bytes, anem_bytes))
            warm: dict[str, list[float]] = {k: [] for k in servers}
            hover: dict[str, list[float]] = {k: [] for k in servers}
            missed: dict[str, int] = {k: 0 for k in servers}
            seeds = iter(range(2000, 2000 + 4 * RUNS))
            for _ in range(RUNS):
                for label, (_, base, fid) in servers.items():   # interleaved: the machine's load hits both
                    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
                    page = ctx.new_page()
                    page.goto(f"{base}/#/flight/{fid}?seed={next(seeds)}")
                    page.wait_for_selector("#app[data-view=flight][data-ready=true]", timeout=120_000)
                    page.goto("about:blank")
                    h = f"#/flight/{fid}?seed={next(seeds)}"
                    warm[label].append(timed(page, lambda pg=page, u=base + "/" + h: pg.goto(u))[0])
                    if label == "map on":
                        assert page.locator("#route2d[data-map=true]").count() == 1, "the map is not on"
                    lat = hover_latency(page)
                    hover[label] += [v for v in lat if v is not None]
                    missed[label] += sum(v is None for v in lat)
                    ctx.close()
            print(f"tiles served by the local tile server: {len(tiles.tiles_served())}")
            med = statistics.median
            for label in servers:
                h = sorted(hover[label])
                p90 = h[int(0.9 * (len(h) - 1))] if h else float("nan")
                print(f"{label:<8} | warm load -> interactive: median {med(warm[label]):5.2f} s, worst {max(warm[label]):5.2f} s"
                      f" | hover -> cursor: median {med(h) if h else float('nan'):5.1f} ms, p90 {p90:5.1f} ms,"
                      f" worst {max(h) if h else float('nan'):5.1f} ms ({len(h)} moves, {missed[label]} without a cursor)")
            on, off = med(warm["map on"]), med(warm["map off"])
            print(f"map on / map off (warm load, same run): {on:.2f} s / {off:.2f} s = {on / off:.2f}×")
            print(f"{'PASS' if on <= GOAL_INTERACTIVE_S else 'MISS'}: warm load with the map on -> interactive, "
                  f"median {on:.2f} s (goal <= {GOAL_INTERACTIVE_S:.0f} s)")
            hov = med(hover["map on"]) if hover["map on"] else float("inf")
            print(f"{'PASS' if hov <= GOAL_HOVER_MS else 'MISS'}: hover -> cursor with the map on, median {hov:.1f} ms "
                  f"(goal <= {GOAL_HOVER_MS:.0f} ms)")
        finally:
            for proc, _, _ in servers.values():
                proc.terminate()
                proc.wait(timeout=30)


def main(argv: list[str] | None = None) -> int:
    from playwright.sync_api import sync_playwright

    ap = argparse.ArgumentParser(description="frontend benchmark: interactive time and cold-load transfer")
    ap.add_argument("--transfer", action="store_true", help="measure only the cold/warm-load transfer")
    ap.add_argument("--map", action="store_true", help="measure only the base map (on vs off) and the hover latency")
    args = ap.parse_args(argv)
    csv_bytes, anem_bytes, duration = thirty_minute_flight()
    rows = csv_bytes.count(b"\n") - 1
    print(f"flight: {duration / 60:.1f} min, {rows} log rows, "
          f"{len(csv_bytes) / 1e6:.1f} MB CSV + {len(anem_bytes) / 1e6:.1f} MB anemometer")
    if args.map:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            bench_map(browser, csv_bytes, anem_bytes)
            browser.close()
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        proc, base = start_server(Path(tmp))
        try:
            body, ctype = multipart({"log": ("bench30.csv", csv_bytes), "anemometer": ("bench30-anemometer.txt", anem_bytes)})
            t0 = time.perf_counter()
            req = urllib.request.Request(base + "/api/flights", data=body, method="POST", headers={"Content-Type": ctype})
            with urllib.request.urlopen(req, timeout=300) as resp:
                flight_id = json.loads(resp.read())["flight"]["id"]
            print(f"upload + parse (API, not timed below): {time.perf_counter() - t0:.2f} s")
            times: dict[str, list[tuple[float, float, float]]] = {"in-app": [], "warm load": [], "cold load": []}
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
                cold_b, warm_b, per = transfer(browser, f"{base}/#/flight/{flight_id}?seed=999")
                biggest = sorted(per.items(), key=lambda kv: -kv[1])[:4]
                print(f"cold-load transfer: {cold_b / 1e6:.2f} MB over {len(per)} paths "
                      f"({', '.join(f'{k} {v / 1e6:.2f} MB' for k, v in biggest)}); warm load {warm_b / 1e6:.3f} MB")
                plain_b, _, _ = transfer(browser, f"{base}/#/flight/{flight_id}?seed=998", compressed=False)
                print(f"baseline, the same cold load without compression (Accept-Encoding: identity): "
                      f"{plain_b / 1e6:.2f} MB; ratio {cold_b / plain_b:.2f}")
                print(f"{'PASS' if cold_b <= GOAL_COLD_TRANSFER_B else 'MISS'}: cold load transfers "
                      f"{cold_b / 1e6:.2f} MB (goal <= {GOAL_COLD_TRANSFER_B / 1e6:.0f} MB)")
                if args.transfer:
                    browser.close()
                    return 0
                seeds = iter(range(1000, 1000 + 3 * RUNS))   # a new seed per visit: no cached result
                for _ in range(RUNS):
                    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
                    page = ctx.new_page()
                    cold, warm, in_app = (f"#/flight/{flight_id}?seed={next(seeds)}" for _ in range(3))
                    times["cold load"].append(timed(page, lambda pg=page, h=cold: pg.goto(base + "/" + h)))
                    page.goto("about:blank")
                    times["warm load"].append(timed(page, lambda pg=page, h=warm: pg.goto(base + "/" + h)))
                    page.goto(f"{base}/#/library")
                    page.wait_for_selector("#app[data-view=library][data-ready=true]", timeout=120_000)
                    times["in-app"].append(timed(page, lambda pg=page, h=in_app: pg.evaluate(f"location.hash = '{h}'"),
                                                 in_app=True))
                    ctx.close()
                bench_map(browser, csv_bytes, anem_bytes)
                browser.close()
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    med = statistics.median
    print(f"{'arrival':<10} | interactive, wall clock  | interactive, page clock | first result, wall clock")
    for name, runs in times.items():
        wall, page_clock, ready = ([r[i] for r in runs] for i in range(3))
        print(f"{name:<10} | median {med(wall):5.2f} s, worst {max(wall):5.2f} | median {med(page_clock):5.2f} s, "
              f"worst {max(page_clock):5.2f} | median {med(ready):5.2f} s, worst {max(ready):5.2f}")
    goal = med([r[0] for r in times["in-app"]])
    print(f"{'PASS' if goal < GOAL_INTERACTIVE_S else 'MISS'}: in-app navigation -> interactive (wall clock), "
          f"median {goal:.2f} s (goal < {GOAL_INTERACTIVE_S:.0f} s), {RUNS} runs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
