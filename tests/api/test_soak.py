"""Issue 14's soak, small: 8 clients for 60 s of mixed work on a real server, a hostile request every 3 s.

Afterwards the server answers, every stored flight reads back intact, and the resident memory of
the server and its workers is within 2× of what it was after warming up. The longer version is
``bench/bench_soak.py``.
"""

from __future__ import annotations

import httpx

from tests.api.procs import tree_rss_bytes
from tests.api.soak import soak, verify

CLIENTS = 8
DURATION_S = 60.0
HOSTILE_EVERY_S = 3.0
RSS_GROWTH_MAX = 2.0  # the bound: memory back within 2× of the start


def test_soak_mixed_clients_and_hostile_requests(serve):
    # a short deadline, so the hostile "past its deadline" request is a 504 within the soak
    s = serve(env={"HOMEWIND_ANALYSIS_TIMEOUT_S": "5"}, samples=True)
    fid = next(r["id"] for r in httpx.get(s.url + "/api/flights").json()["flights"] if r["name"] == "survey")
    for seed in range(4):  # both workers warm: imports, kernels, a flight in each cache
        assert httpx.post(f"{s.url}/api/flights/{fid}/rescue", json={"draws": 20, "seed": seed},
                          timeout=120).status_code == 200
    start_rss = tree_rss_bytes(s.proc.pid)
    tally = soak(s.url, clients=CLIENTS, duration_s=DURATION_S, hostile_every_s=HOSTILE_EVERY_S, seed=1)
    assert not tally.failures, "\n".join(tally.failures[:20])
    hostile = {op for op, _ in tally.counts if op.startswith("hostile: ")}
    assert len(hostile) >= 8, f"only {sorted(hostile)} of the hostile requests were sent"
    assert sum(n for (op, st), n in tally.counts.items() if op == "rescue" and st == 200) >= 20
    assert not verify(s.url, tally)
    end_rss = tree_rss_bytes(s.proc.pid)
    assert end_rss <= RSS_GROWTH_MAX * start_rss, f"{start_rss / 1e6:.0f} MB -> {end_rss / 1e6:.0f} MB"
