"""HTTP latency and throughput of a real ``homewind serve`` on loopback.

    .venv/bin/python bench/bench_api.py [--requests N] [--json artefacts/bench_api.json]

Starts ``homewind serve`` on a free 127.0.0.1 port with a fresh data dir (the bundled
samples load on first start), then measures, with 1 and 16 concurrent clients (threads,
one ``httpx.Client`` each):

* ``POST /api/flights/{survey}/rescue`` with every method, preset ``paper``, one draw, on
  the 15-minute ``survey`` sample. *cold*: every request has its own seed, so the result
  cache never answers; *cached*: the same request repeated (what the dashboard sends when
  the user toggles back to a setting);
* ``GET /api/flights/{survey}/series``: *cold* with a ``max_points`` never asked before,
  *cached* with the dashboard's ``max_points=3000``;
* ``POST /api/flights/{survey}/export/geojson`` (the same request as the rescue, a new seed
  each time: a rescue plus the file) and ``GET /vendor/plotly.min.js`` gzipped (compressed
  once, then from memory);
* the GeoJSON export of the dashboard's default request (``physical``, 50 draws), 1 client: cold,
  and right after ``/rescue`` answered the same request (the export then reads the cached result).

Then the dashboard's default request (``physical``, 50 draws, every method, a new seed each time)
with 1 and 8 clients, one server after the other on the same machine: the code of
``--baseline-rev`` (default eded819, turn 1: what issue 13 measured as "today", run from a temporary
git worktree on this venv), this code with ``HOMEWIND_ANALYSIS_ISOLATION=thread`` (the analyses on
threads of the server) and with ``process`` (the default): p50/p95 and the throughput ratios.

It also prints the bytes on the wire of one rescue response (default request, 100 draws)
with and without gzip.

Reports p50 / p95 latency [ms] and throughput [requests/s]. The goal is p95 < 100 ms at
one client for the rescue.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import numpy as np

REPO = Path(__file__).resolve().parents[1]
RESCUE = {"preset": "paper", "draws": 1}
GOAL_P95_MS = 100.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(data_dir: Path, env: dict | None = None, source: Path | None = None) -> tuple[subprocess.Popen, str]:
    """``homewind serve`` on a free port; ``source``: a checkout whose ``backend/`` is imported instead."""
    port = free_port()
    env = dict(env or {})
    if source is not None:
        env["PYTHONPATH"] = str(source / "backend")
    proc = subprocess.Popen(
        [sys.executable, "-m", "homewind", "serve", "--host", "127.0.0.1", "--port", str(port),
         "--data-dir", str(data_dir), "--log-level", "warning"],
        cwd=source or REPO, env={**os.environ, **env},
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"homewind serve exited with {proc.returncode}")
        try:
            if httpx.get(url + "/api/health", timeout=1).status_code == 200:
                return proc, url
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise SystemExit("homewind serve did not start")


DASHBOARD = {"preset": "physical", "draws": 50}  # the dashboard's default request (every method)


def export_after_rescue(url: str, fid: str, n: int) -> list[dict]:
    """The dashboard's GeoJSON export of the dashboard's default request, 1 client: cold (a seed never
    asked) against right after ``/rescue`` answered the same request (the export reads its cached result)."""
    cold = measure(url, 1, n, lambda c, i: c.post(f"/api/flights/{fid}/export/geojson",
                                                  json={**DASHBOARD, "seed": 20_000 + i}))
    for i in range(n):  # what the screen showed before the pilot pressed Export
        httpx.post(f"{url}/api/flights/{fid}/rescue", json={**DASHBOARD, "seed": 30_000 + i}, timeout=600)
    after = measure(url, 1, n, lambda c, i: c.post(f"/api/flights/{fid}/export/geojson",
                                                   json={**DASHBOARD, "seed": 30_000 + i}))
    return [{"case": "export dashboard (cold)", **cold}, {"case": "export after its rescue", **after}]


def measure(url: str, clients: int, requests: int, call) -> dict:
    """Run ``requests`` calls ``call(client, i)`` over ``clients`` threads; latency stats."""

    def worker(w: int) -> list[float]:
        out = []
        with httpx.Client(base_url=url, timeout=600) as c:
            for i in range(w, requests, clients):
                t0 = time.perf_counter()
                r = call(c, i)
                out.append(time.perf_counter() - t0)
                if r.status_code != 200:
                    raise SystemExit(f"HTTP {r.status_code}: {r.text[:300]}")
        return out

    t0 = time.perf_counter()
    with ThreadPoolExecutor(clients) as pool:
        lat = np.concatenate([np.asarray(x) for x in pool.map(worker, range(clients))])
    wall = time.perf_counter() - t0
    return {
        "clients": clients,
        "requests": int(lat.size),
        "p50_ms": round(float(np.percentile(lat, 50)) * 1e3, 1),
        "p95_ms": round(float(np.percentile(lat, 95)) * 1e3, 1),
        "throughput_rps": round(lat.size / wall, 2),
    }


def checkout(rev: str) -> Path:
    """A detached worktree of ``rev`` in a temp dir (removed by :func:`drop_checkout`)."""
    where = Path(tempfile.mkdtemp(prefix="homewind-baseline-")) / "tree"
    subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", "-q", str(where), rev], check=True)
    return where


def drop_checkout(where: Path) -> None:
    subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(where)], check=False)
    shutil.rmtree(where.parent, ignore_errors=True)


def isolation_compare(requests: int, baseline_rev: str | None) -> list[dict]:
    """The dashboard's default rescue, 1 and 8 clients: on the code of ``baseline_rev`` (the issue's
    "today"), then on this code with the analyses on threads and on worker processes."""
    rows = []
    runs = [("thread", None), ("process", None)]
    if baseline_rev:
        runs.insert(0, (f"rev {baseline_rev}", baseline_rev))
    for isolation, rev in runs:
        data = Path(tempfile.mkdtemp(prefix="homewind-bench-"))
        source = checkout(rev) if rev else None
        try:
            proc, url = start_server(data, {"HOMEWIND_ANALYSIS_ISOLATION": isolation}, source=source)
        except BaseException:
            if source is not None:
                drop_checkout(source)
            raise
        try:
            fid = next(f["id"] for f in httpx.get(url + "/api/flights").json()["flights"] if f["name"] == "survey")
            for warm in range(4):  # both workers warm (imports, the flight cache)
                httpx.post(f"{url}/api/flights/{fid}/rescue", json={**DASHBOARD, "seed": 90 + warm}, timeout=600)
            for clients in (1, 8):
                n = max(requests, clients * 4)
                r = measure(url, clients, n, lambda c, i, k=clients, f=fid: c.post(
                    f"/api/flights/{f}/rescue", json={**DASHBOARD, "seed": 100 * k + i}))  # fmt: skip
                rows.append({"isolation": isolation, **r})
        finally:
            proc.terminate()
            proc.wait(30)
            shutil.rmtree(data, ignore_errors=True)
            if source is not None:
                drop_checkout(source)
    print("dashboard default rescue (physical, 50 draws, every method), survey sample:")
    print(f"{'isolation':10} {'clients':>7} {'n':>5} {'p50 ms':>9} {'p95 ms':>9} {'req/s':>8}")
    for r in rows:
        print(f"{r['isolation']:10} {r['clients']:7d} {r['requests']:5d} {r['p50_ms']:9.1f} {r['p95_ms']:9.1f} "
              f"{r['throughput_rps']:8.2f}")  # fmt: skip
    by = {(r["isolation"], r["clients"]): r for r in rows}
    for clients in (1, 8):
        for base in ("thread", f"rev {baseline_rev}" if baseline_rev else None):
            if base is not None:
                ratio = by[("process", clients)]["throughput_rps"] / by[(base, clients)]["throughput_rps"]
                print(f"  {clients} client(s): process / {base} throughput {ratio:.2f}x")
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--requests", type=int, default=16, help="rescue requests per (case, clients) run")
    ap.add_argument("--series-requests", type=int, default=64)
    ap.add_argument("--json", type=Path, default=REPO / "artefacts" / "bench_api.json")
    ap.add_argument("--dashboard-requests", type=int, default=32, help="per (isolation, clients) run")
    ap.add_argument("--baseline-rev", default="eded819",
                    help="the code issue 13 measured as today (turn 1); '' to skip it")
    args = ap.parse_args(argv)
    isolation = isolation_compare(args.dashboard_requests, args.baseline_rev or None)

    data = Path(tempfile.mkdtemp(prefix="homewind-bench-"))
    proc, url = start_server(data)
    try:
        flights = httpx.get(url + "/api/flights").json()["flights"]
        survey = next(f for f in flights if f["name"] == "survey")
        fid = survey["id"]
        print(f"survey: {survey['samples']} samples, {survey['duration_s']:.0f} s; server {url}")
        rows = []
        httpx.post(f"{url}/api/flights/{fid}/rescue", json=RESCUE, timeout=600)  # warm-up: imports, flight cache
        for clients in (1, 16):
            n = max(args.requests, clients * 2)
            cold = measure(url, clients, n, lambda c, i, k=clients: c.post(
                f"/api/flights/{fid}/rescue", json={**RESCUE, "seed": 1000 * k + i}))  # fmt: skip
            rows.append({"case": "POST rescue (cold)", **cold})
            cached = measure(url, clients, n * 4, lambda c, i: c.post(f"/api/flights/{fid}/rescue", json=RESCUE))
            rows.append({"case": "POST rescue (cached)", **cached})
            # cold: a max_points never asked before (the cache key); cached: the dashboard's 3000
            series = measure(url, clients, args.series_requests,
                             lambda c, i, k=clients: c.get(f"/api/flights/{fid}/series?max_points={2000 + 100 * k + i}"))  # fmt: skip
            rows.append({"case": "GET series (cold)", **series})
            series = measure(url, clients, args.series_requests * 4,
                             lambda c, i: c.get(f"/api/flights/{fid}/series?max_points=3000"))  # fmt: skip
            rows.append({"case": "GET series (cached)", **series})
            export = measure(url, clients, max(args.requests // 2, clients * 2), lambda c, i, k=clients: c.post(
                f"/api/flights/{fid}/export/geojson", json={**RESCUE, "seed": 5000 + 1000 * k + i}))  # fmt: skip
            rows.append({"case": "POST export geojson", **export})
            vendor = measure(url, clients, args.series_requests,
                             lambda c, i: c.get("/vendor/plotly.min.js", headers={"Accept-Encoding": "gzip"}))
            rows.append({"case": "GET plotly.min.js (gzip)", **vendor})
        rows.extend(export_after_rescue(url, fid, args.requests))
        print(f"{'case':24} {'clients':>7} {'n':>5} {'p50 ms':>9} {'p95 ms':>9} {'req/s':>8}")
        for r in rows:
            print(f"{r['case']:24} {r['clients']:7d} {r['requests']:5d} {r['p50_ms']:9.1f} {r['p95_ms']:9.1f} "
                  f"{r['throughput_rps']:8.2f}")  # fmt: skip
        wire = {}
        for enc in ("identity", "gzip"):
            with httpx.stream("POST", f"{url}/api/flights/{fid}/rescue", json={"seed": 77}, timeout=600,
                              headers={"Accept-Encoding": enc}) as r:
                wire[enc] = sum(len(chunk) for chunk in r.iter_raw())
        print(f"rescue response, default request (100 draws, 7 methods): {wire['identity'] / 1e3:.0f} kB plain, "
              f"{wire['gzip'] / 1e3:.0f} kB gzipped")
        cold1 = rows[0]
        verdict = "met" if cold1["p95_ms"] < GOAL_P95_MS else "NOT met"
        print(f"goal p95 < {GOAL_P95_MS:.0f} ms at 1 client (cold rescue): {verdict} ({cold1['p95_ms']} ms)")
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"survey_samples": survey["samples"], "cpu_count": os.cpu_count(),
                                         "results": rows, "rescue_wire_bytes": wire,
                                         "dashboard_default": isolation}, indent=2) + "\n")  # fmt: skip
    finally:
        proc.terminate()
        proc.wait(30)
        shutil.rmtree(data, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
