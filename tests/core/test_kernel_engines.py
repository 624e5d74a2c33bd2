"""The interpreted kernel (plain Python) and the compiled one (numba) give the same numbers, bit for bit.

A small batch in a process without numba loaded runs interpreted (``simulator.engine_for``): a
``homewind rescue --draws 1`` then never pays numba's import and cache load. That is only allowed
because every output array is identical: checked here over every method, the three presets, both
airflow readings, flow, a loss sweep's instants and a real log.
"""

from __future__ import annotations

import numpy as np
import pytest

from homewind.core import kernel, simulator
from homewind.core.plan import method_jobs
from homewind.service import rescue as rescue_service
from homewind.service.flights import load_flight_files
from tests.conftest import SAMPLES

FIELDS = ("landing", "finished", "return_time", "path_length", "clipped", "recorded_share", "steps")
CASES = [
    ("steady", {"preset": "paper", "draws": 3, "seed": 1}),
    ("gusty", {"preset": "physical", "draws": 4, "seed": 2}),
    ("survey", {"preset": "stress", "draws": 3, "seed": 3}),
    ("calm", {"preset": "physical", "draws": 2, "seed": 4, "overrides": {"reading": "replayed"}}),
    ("gusty", {"preset": "physical", "draws": 2, "seed": 5, "overrides": {"vertical_profile": "holds",
                                                                          "flow_height_m": 8.0}}),
]


def jobs_of(flight, request: dict):
    req = rescue_service.parse_request(request)
    prep = rescue_service._prepare(flight, req)
    runs = method_jobs(prep, req["methods"], rescue_service.method_params(req))
    return [r.job for r in runs if r.job is not None], req


def same(p, q) -> bool:
    if p is None or q is None:
        return p is None and q is None
    if isinstance(p, dict):  # the route: {"t", "north", "east", "up"} arrays
        return isinstance(q, dict) and p.keys() == q.keys() and all(same(p[k], q[k]) for k in p)
    p, q = np.asarray(p), np.asarray(q)
    return p.dtype == q.dtype and np.array_equal(p, q, equal_nan=p.dtype.kind == "f")


def assert_same(a: list, b: list) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for name in (*FIELDS, "route", "wind"):
            assert same(getattr(x, name, None), getattr(y, name, None)), name


@pytest.mark.parametrize(("sample", "request_"), CASES, ids=[f"{s}-{r['preset']}" for s, r in CASES])
def test_interpreted_and_compiled_kernels_agree(sample, request_):
    flight = load_flight_files(SAMPLES / sample / "flight.csv", SAMPLES / sample / "anemometer.txt")
    jobs, req = jobs_of(flight, request_)
    assert {j.policy.method for j in jobs} >= {"replay", "wpm", "triangle", "flow"}
    runs = [simulator.simulate_jobs(jobs, draws=req["draws"], seed=req["seed"], engine=e)
            for e in ("interpreted", "compiled")]
    assert_same(*runs)


def test_a_real_log_agrees_too(realdata):
    flight = load_flight_files(realdata / "nmt-m600p-trisonica" / "20230419-Flight0_merge.csv", mapping="nmt-m600p")
    jobs, req = jobs_of(flight, {"preset": "physical", "draws": 2, "seed": 6})
    assert_same(*[simulator.simulate_jobs(jobs, draws=2, seed=6, engine=e) for e in ("interpreted", "compiled")])


def test_auto_interprets_only_small_batches_before_numba_is_loaded():
    # in this test process the kernel is compiled already (the tests above): auto then always compiles
    kernel.compiled()
    assert simulator.engine_for(1) is not kernel
    assert simulator.engine_for(1, "interpreted") is kernel
    with pytest.raises(ValueError, match="engine must be"):
        simulator.engine_for(1, "fast")
