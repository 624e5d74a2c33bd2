"""Fleet evaluation on dask.distributed gives the in-process numbers (issue 13), on real CMU flights."""

from __future__ import annotations

import pytest

from homewind.service.fleet import FlightSpec, client_for, evaluate_paths
from homewind.service.flights import load_flight_files
from homewind.service.rescue import run_evaluate

CMU = ("flight_1.csv", "flight_6.csv", "flight_100.csv", "flight_211.csv", "flight_201.csv")  # 211 never flies
REQUEST = {"draws": 3, "seed": 2, "loss_sweep": 3, "lasso_train": "library",
           "methods": ["replay", "lasso", "triangle", "flow"]}


@pytest.fixture(scope="module")
def specs(realdata):
    return [FlightSpec(name, str(realdata / "cmu-m100-energy" / name), mapping="cmu-m100") for name in CMU]


def test_two_worker_processes_give_the_in_process_result(specs):
    flights = [(sp.name, load_flight_files(sp.log, mapping="cmu-m100")) for sp in specs]
    here = run_evaluate(flights, REQUEST)
    seen = []
    there = evaluate_paths(specs, REQUEST, scheduler="local:2", progress=lambda done, total: seen.append((done, total)))
    assert there["pooled"] == here["pooled"]
    assert there["flights"] == here["flights"]
    assert "error" in there["flights"][3]  # flight 211 is skipped with its reason, as in-process
    assert seen[-1] == (len(specs), len(specs)) and all(t == len(specs) for _, t in seen)


def test_bad_scheduler_names_the_field():
    from homewind.errors import RequestError

    for bad in ("local:zero", "local:0", "somewhere"):
        with pytest.raises(RequestError) as exc:
            client_for(bad)
        assert exc.value.field == "scheduler"


def test_the_connect_timeout_defaults_to_ten_seconds():
    from homewind.api.settings import Settings
    from homewind.service.fleet import CONNECT_TIMEOUT_S

    assert CONNECT_TIMEOUT_S == 10.0 and Settings().dask_connect_timeout_s == CONNECT_TIMEOUT_S
