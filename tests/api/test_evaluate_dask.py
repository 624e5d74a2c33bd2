"""``POST /api/evaluate`` on a Dask cluster (HOMEWIND_DASK_SCHEDULER) gives the in-process numbers.

A real ``homewind serve`` with ``HOMEWIND_DASK_SCHEDULER=local:2`` (a LocalCluster of two worker
processes, started by the analysis worker): the Dask workers read the stored arrays from the data
dir. Compared with the same evaluation in this process on the same real CMU logs.
"""

from __future__ import annotations

import httpx

from homewind.service.flights import load_flight_files
from homewind.service.rescue import run_evaluate

CMU = ("flight_1.csv", "flight_6.csv", "flight_211.csv")  # 211 never leaves home: skipped with its reason
REQUEST = {"draws": 3, "seed": 4, "loss_sweep": 3, "methods": ["replay", "lasso", "triangle"]}


def test_evaluate_on_a_local_dask_cluster_matches_in_process(serve, realdata):
    s = serve(env={"HOMEWIND_DASK_SCHEDULER": "local:2", "HOMEWIND_ANALYSIS_TIMEOUT_S": "300"})
    paths = [realdata / "cmu-m100-energy" / name for name in CMU]
    ids = []
    for path in paths:
        up = httpx.post(s.url + "/api/flights", files={"log": (path.name, path.read_bytes())},
                        data={"mapping": "cmu-m100"}, timeout=120)
        assert up.status_code == 201, up.text
        ids.append(up.json()["flight"]["id"])
    got = httpx.post(s.url + "/api/evaluate", json={"flight_ids": ids, **REQUEST}, timeout=300)
    assert got.status_code == 200, got.text
    there = got.json()
    here = run_evaluate([(p.name, load_flight_files(p, mapping="cmu-m100")) for p in paths],
                        {**REQUEST, "lasso_train": "library"})
    assert there["pooled"] == here["pooled"]
    for mine, theirs, fid in zip(here["flights"], there["flights"], ids, strict=True):
        assert theirs.pop("flight_id") == fid
        assert theirs == mine
    assert "error" in there["flights"][2]


def test_a_scheduler_that_does_not_answer_is_a_503_naming_it(serve, sample_library):
    from tests.api.conftest import free_port

    address = f"tcp://127.0.0.1:{free_port()}"  # nothing listens there
    # a refused connection is retried until the connect timeout: 1 s here, not the default 10 s
    s = serve(env={"HOMEWIND_DASK_SCHEDULER": address, "HOMEWIND_DASK_CONNECT_TIMEOUT_S": "1"}, samples=True,
              library=sample_library)
    ids = [r["id"] for r in httpx.get(s.url + "/api/flights").json()["flights"]][:2]
    got = httpx.post(s.url + "/api/evaluate", json={"flight_ids": ids, "draws": 1}, timeout=120)
    assert got.status_code == 503, got.text
    assert got.json()["error"]["code"] == "cluster_unavailable" and address in got.json()["error"]["message"]
    assert "within 1 s" in got.json()["error"]["message"]  # the setting reached the worker that connects
