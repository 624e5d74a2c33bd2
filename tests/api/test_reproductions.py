"""Issue 14's reproductions against a real ``homewind serve``.

Each now gets a clear 4xx or a clean 504 within the time limit, the server's CPU is idle again
within 2 s of the answer, and another client's small rescue sent meanwhile is answered (before the
heavy request, when that one runs to its deadline). Garbage values at upload and the bounded CSV
reading of narrower cases are in ``test_reliability_uploads.py``; the worker mechanics in
``test_workers.py``.
"""

from __future__ import annotations

import threading
import time

import httpx

from tests.api.conftest import SAMPLES
from tests.api.test_workers import IDLE_CPU_S, idle_cpu, survey_id

TIMEOUT_S = 4.0  # HOMEWIND_ANALYSIS_TIMEOUT_S of these servers: the 504 cases end within it
SMALL = {"preset": "paper", "draws": 1}


def with_small_rescue(url: str, fid: str, send) -> tuple[httpx.Response, httpx.Response, list[str]]:
    """``send()`` on a thread; a small rescue sent 0.5 s later. (heavy answer, small answer, finish order)."""
    out: dict[str, httpx.Response] = {}
    order: list[str] = []

    def heavy():
        out["heavy"] = send()
        order.append("heavy")

    t = threading.Thread(target=heavy)
    t.start()
    time.sleep(0.5)
    out["small"] = httpx.post(f"{url}/api/flights/{fid}/rescue", json={**SMALL, "seed": int(time.time())},
                              timeout=60)
    order.append("small")
    t.join()
    return out["heavy"], out["small"], order


def test_reproductions_get_clear_answers_and_the_server_stays_free(serve, sample_library, tmp_path):
    s = serve(env={"HOMEWIND_ANALYSIS_TIMEOUT_S": str(TIMEOUT_S)}, samples=True, library=sample_library)
    fid = survey_id(s.url)
    assert httpx.post(f"{s.url}/api/flights/{fid}/rescue", json=SMALL, timeout=60).status_code == 200
    flights_before = len(httpx.get(s.url + "/api/flights").json()["flights"])

    # 1. one row of 25 M cells more than its header (50 MB, under every size limit)
    csv = tmp_path / "wide.csv"
    header, first, rest = (SAMPLES / "calm" / "flight.csv").read_bytes().split(b"\n", 2)
    csv.write_bytes(header + b"\n" + first + b",1" * 25_000_000 + b"\n" + rest)
    heavy, small, _ = with_small_rescue(s.url, fid, lambda: httpx.post(
        s.url + "/api/flights", files={"log": ("wide.csv", csv.read_bytes())}, timeout=120))
    assert heavy.status_code == 400, heavy.text[:500]
    err = heavy.json()["error"]
    assert err["file"] == "wide.csv" and err["line"] == 2, err
    assert small.status_code == 200
    assert idle_cpu(s.proc.pid) < IDLE_CPU_S

    # 2. 2000 draws at dt_s 0.01 with a day of t_max_s and a wind the drone cannot beat
    req = {"preset": "stress", "draws": 2000,
           "overrides": {"dt_s": 0.01, "t_max_s": 86400, "wind_north": 25.0, "wind_east": 0.0}}
    got = httpx.post(f"{s.url}/api/flights/{fid}/rescue", json=req, timeout=60)
    assert got.status_code == 422 and got.json()["error"]["field"] == "dt_s", got.text

    # 3. the largest physical α/β sweep the fields allow: 40 × 50 cells × 2000 draws
    sweep = {"preset": "physical", "draws": 2000, "alphas": [i / 39 for i in range(40)],
             "betas": [0.5 * i / 49 for i in range(50)]}
    got = httpx.post(f"{s.url}/api/flights/{fid}/sweep", json=sweep, timeout=60)
    assert got.status_code == 422 and "HOMEWIND_MAX_WORK" in got.json()["error"]["message"], got.text
    assert idle_cpu(s.proc.pid) < IDLE_CPU_S

    # 4. two analyses that run past the limit at once: clean 504s, and a small rescue meanwhile
    heavy_req = {"instants": 100, "draws": 500}
    answers: dict[int, httpx.Response] = {}

    def second():
        answers[2] = httpx.post(f"{s.url}/api/flights/{fid}/loss-sweep", json={**heavy_req, "seed": 2}, timeout=60)

    other = threading.Thread(target=second)
    other.start()
    first, small, order = with_small_rescue(s.url, fid, lambda: httpx.post(
        f"{s.url}/api/flights/{fid}/loss-sweep", json={**heavy_req, "seed": 1}, timeout=60))
    other.join()
    for r in (first, answers[2]):
        assert r.status_code == 504 and r.json()["error"]["code"] == "analysis_timeout", r.text
    assert small.status_code == 200 and order == ["small", "heavy"]  # served while the sweeps ran
    assert idle_cpu(s.proc.pid) < IDLE_CPU_S

    # nothing was added, the server answers
    assert len(httpx.get(s.url + "/api/flights").json()["flights"]) == flights_before
    assert httpx.get(s.url + "/api/health").status_code == 200
