"""The long soak of issue 14: mixed clients and hostile requests against a real ``homewind serve``.

    .venv/bin/python bench/bench_soak.py [--minutes 5] [--clients 8] [--json artefacts/bench_soak.json]

The driver is the suite's (``tests/api/soak.py``; the suite runs it for 60 s): each client uploads,
rescues, sweeps, loss-sweeps, reads series and deletes its own uploads; one more sends a hostile
request every 3 s. Prints the answers per operation and status, the latency of the successful ones
(p50/p95), the failures (a 5xx or a dropped connection; expected 0), the resident memory of the
server with its workers at the start, its peak and at the end (sampled every second), and the
read-back check of every stored flight afterwards. The baseline is the start of the same run: the
memory ratio end/start (the issue's bound is 2×).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from bench_api import start_server  # noqa: E402

from tests.api.procs import tree_rss_bytes  # noqa: E402
from tests.api.soak import soak, verify  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=5.0)
    ap.add_argument("--clients", type=int, default=8)
    ap.add_argument("--json", type=Path, default=REPO / "artefacts" / "bench_soak.json")
    args = ap.parse_args(argv)
    data = Path(tempfile.mkdtemp(prefix="homewind-soak-"))
    proc, url = start_server(data, {"HOMEWIND_ANALYSIS_TIMEOUT_S": "5"})
    try:
        fid = next(r["id"] for r in httpx.get(url + "/api/flights").json()["flights"] if r["name"] == "survey")
        for seed in range(4):
            httpx.post(f"{url}/api/flights/{fid}/rescue", json={"draws": 20, "seed": seed}, timeout=120)
        start = tree_rss_bytes(proc.pid)
        samples, stop = [start], threading.Event()

        def sample():
            while not stop.wait(1.0):
                samples.append(tree_rss_bytes(proc.pid))

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        t0 = time.perf_counter()
        tally = soak(url, clients=args.clients, duration_s=args.minutes * 60.0, seed=2)
        wall = time.perf_counter() - t0
        stop.set()
        sampler.join()
        time.sleep(2.0)
        end = tree_rss_bytes(proc.pid)
        problems = verify(url, tally)
        print(f"soak: {args.clients} clients + 1 hostile, {wall:.0f} s, server {url}")
        print(f"{'operation':36} {'status':>12} {'n':>6}")
        for (op, status), n in sorted(tally.counts.items(), key=lambda kv: (kv[0][0], str(kv[0][1]))):
            print(f"{op:36} {status!s:>12} {n:6d}")
        lat = {}
        for op, xs in sorted(tally.latency.items()):
            a = np.asarray(xs)
            lat[op] = {"n": int(a.size), "p50_ms": round(float(np.percentile(a, 50)) * 1e3, 1),
                       "p95_ms": round(float(np.percentile(a, 95)) * 1e3, 1)}
            print(f"  {op:12} n {a.size:5d}  p50 {lat[op]['p50_ms']:8.1f} ms  p95 {lat[op]['p95_ms']:8.1f} ms")
        print(f"failures: {len(tally.failures)}" + "".join(f"\n  {f}" for f in tally.failures[:20]))
        print(f"memory (server + workers, RSS): start {start / 1e6:.0f} MB, peak {max(samples) / 1e6:.0f} MB, "
              f"end {end / 1e6:.0f} MB, end/start {end / start:.2f}x (bound 2x)")
        print(f"read-back after the soak: {len(problems)} problem(s)" + "".join(f"\n  {p}" for p in problems))
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({
            "clients": args.clients, "seconds": round(wall, 1), "failures": tally.failures,
            "counts": [[op, str(st), n] for (op, st), n in sorted(tally.counts.items(), key=str)],
            "latency": lat, "rss_start_mb": round(start / 1e6), "rss_peak_mb": round(max(samples) / 1e6),
            "rss_end_mb": round(end / 1e6), "problems": problems}, indent=2) + "\n")
    finally:
        proc.terminate()
        proc.wait(30)
        shutil.rmtree(data, ignore_errors=True)
    return 0 if not tally.failures and not problems else 1


if __name__ == "__main__":
    raise SystemExit(main())
