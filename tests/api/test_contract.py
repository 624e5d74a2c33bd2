"""The typed contract: every real response is described by its model, key for key, and /openapi.json says so.

``described`` walks a response and its pydantic model together: every key of the response
must be a declared field (so no shape goes undocumented behind ``extra="allow"``), and the
model must validate the response (so no declared type is wrong). The responses are real:
the bundled samples (anemometer airflow, attitude comparison), a log without an anemometer
(wind from attitude: ``airflow.fit``), every analysis route.
"""

from __future__ import annotations

import json
import types
import typing

import pytest
from pydantic import BaseModel

from homewind.api import models
from homewind.api.models.results import MethodSummary, SweepSummaryRow
from homewind.service.rescue import DEFAULTS, defaults_table
from tests.api.conftest import sample_file, sample_ids

FAST = {"preset": "paper", "draws": 2, "seed": 1}


def _models_in(annotation) -> list[type[BaseModel]]:
    """The BaseModel classes an annotation can hold (through Optional, unions, lists, dicts)."""
    origin = typing.get_origin(annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    if origin in (typing.Union, types.UnionType, list, dict, tuple):
        return [m for arg in typing.get_args(annotation) for m in _models_in(arg)]
    return []


def described(model: type[BaseModel], data, path: str = "$") -> None:
    """Assert ``data`` validates against ``model`` and every key of it (recursively) is a declared field."""
    model.model_validate(data)
    fields = {(f.alias or name): f for name, f in model.model_fields.items()}
    undeclared = sorted(set(data) - set(fields))
    assert not undeclared, f"{path}: keys not in {model.__name__}: {undeclared}"
    for key, value in data.items():
        candidates = _models_in(fields[key].annotation)
        if not candidates or value is None:
            continue
        items = value if isinstance(value, list) else list(value.values()) if isinstance(value, dict) and \
            typing.get_origin(fields[key].annotation) is dict else [value]
        for i, item in enumerate(items):
            if isinstance(item, list):  # e.g. list[list[...]]
                continue
            fitting = [m for m in candidates if _fits(m, item)]
            assert fitting, f"{path}.{key}[{i}]: no model of {[m.__name__ for m in candidates]} describes it"
            described(fitting[0], item, f"{path}.{key}[{i}]")


def _fits(model: type[BaseModel], item) -> bool:
    try:
        model.model_validate(item)
    except Exception:
        return False
    return set(item) <= {(f.alias or n) for n, f in model.model_fields.items()}


@pytest.fixture(scope="module")
def ids(lib_client):
    return sample_ids(lib_client)


def test_library_routes_are_described(lib_client, ids):
    described(models.Health, lib_client.get("/api/health").json())
    described(models.SampleList, lib_client.get("/api/samples").json())
    described(models.FlightList, lib_client.get("/api/flights").json())
    described(models.Presets, lib_client.get("/api/presets").json())
    for name in ("steady", "survey"):
        described(models.FlightWithSummary, lib_client.get(f"/api/flights/{ids[name]}").json())
        described(models.Series, lib_client.get(f"/api/flights/{ids[name]}/series?max_points=300").json())


def test_an_upload_with_wind_from_attitude_is_described(lib_client):
    """calm without its anemometer: the airflow comes from the attitude, and the summary has the tilt law fit."""
    r = lib_client.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))}, data={"name": "attitude"})
    assert r.status_code == 201, r.text
    body = r.json()
    assert body["summary"]["airflow"]["source"] == "attitude" and body["summary"]["airflow"]["fit"]["scale"]
    described(models.FlightWithSummary, body)
    series = lib_client.get(f"/api/flights/{body['flight']['id']}/series?max_points=200").json()
    assert series["airflow_source"] == "attitude" and series["pitch"]
    described(models.Series, series)
    lib_client.delete(f"/api/flights/{body['flight']['id']}")


def test_a_log_with_both_airflows_has_its_comparison_described(lib_client, ids):
    summary = lib_client.get(f"/api/flights/{ids['steady']}").json()["summary"]
    assert summary["airflow"]["source"] == "anemometer" and "attitude_comparison" in summary["airflow"]
    described(models.AnalyzeSummary, summary)


@pytest.mark.parametrize("request_", [FAST, {"draws": 3, "methods": ["triangle", "flow", "lasso"]},
                                      {**FAST, "methods": ["lasso"], "lasso_train": "library"}])
def test_rescue_results_are_described(lib_client, ids, request_):
    body = lib_client.post(f"/api/flights/{ids['gusty']}/rescue", json=request_).json()
    described(models.RescueResult, body)


def test_sweep_and_loss_sweep_are_described(lib_client, ids):
    sweep = lib_client.post(f"/api/flights/{ids['calm']}/sweep", json={**FAST, "alphas": [0.9, 1.0], "betas": [0, 0.1]})
    described(models.SweepResult, sweep.json())
    loss = lib_client.post(f"/api/flights/{ids['survey']}/loss-sweep", json={"draws": 2, "instants": 5,
                                                                            "methods": ["replay", "flow"]})
    assert loss.status_code == 200, loss.text
    described(models.LossSweepResult, loss.json())


def test_evaluate_results_are_described_with_a_skipped_flight(lib_client, ids):
    # a loss at 280 s: steady (262 s long) cannot be flown and is skipped with its reason
    one = lib_client.post("/api/evaluate", json={**FAST, "methods": ["replay", "lasso"], "loss_time_s": 280.0,
                                                 "flight_ids": [ids["calm"], ids["steady"]]}).json()
    assert one["flights"][1]["error"]["code"]
    described(models.EvaluateResult, one)
    assert all(MethodSummary.model_validate(r) for r in one["flights"][0]["results"])
    swept = lib_client.post("/api/evaluate", json={"draws": 2, "methods": ["triangle"], "loss_sweep": 3,
                                                   "flight_ids": [ids["steady"], ids["gusty"]]}).json()
    described(models.EvaluateResult, swept)
    assert all(SweepSummaryRow.model_validate(r) for f in swept["flights"] for r in f["results"])


def test_analyze_is_described(lib_client):
    r = lib_client.post("/api/analyze", files={"log": ("steady.csv", sample_file("steady")),
                                               "anemometer": ("a.txt", sample_file("steady", "anemometer"))},
                        data={"request": json.dumps({**FAST, "methods": ["triangle"]})})
    described(models.AnalyzeResponse, r.json())
    described(models.AnalyzeResponse, lib_client.post("/api/analyze", files={"log": ("c.csv", sample_file("calm"))}).json())


def test_geojson_export_is_described(lib_client, ids):
    r = lib_client.post(f"/api/flights/{ids['calm']}/export/geojson", json=FAST)
    assert r.headers["content-type"].startswith("application/geo+json")
    described(models.GeoJSONFeatureCollection, r.json())


def test_replay_report_is_described(lib_client, ids):
    result = lib_client.post(f"/api/flights/{ids['calm']}/rescue", json=FAST).json()
    described(models.ReplayReport, lib_client.post("/api/replay", json=result).json())


def test_openapi_names_types_and_secures_every_operation(lib_client, ids):
    schema = lib_client.get("/openapi.json").json()
    tags = {t["name"]: t["description"] for t in schema["tags"]}
    ops = {(m, p): op for p, item in schema["paths"].items() for m, op in item.items()}
    assert {op["operationId"] for op in ops.values()} >= {
        "upload_flight", "rescue_flight", "sweep_flight", "loss_sweep_flight", "evaluate_flights", "analyze_upload",
        "export_flight", "export_geojson", "export_csv", "export_kml", "report_flight", "replay_bundle",
        "get_presets", "get_health", "list_flights", "get_series"}
    for (method, path), op in ops.items():
        assert "__" not in op["operationId"] and op["tags"] and all(tags[t] for t in op["tags"]), (method, path)
        assert op.get("summary") or op.get("description"), (method, path)
        if method in ("post", "delete"):
            assert op.get("security") == [{"HTTPBearer": []}], (method, path)  # the lock in /docs
    assert schema["components"]["securitySchemes"]["HTTPBearer"]["scheme"] == "bearer"
    typed = {"/api/flights/{flight_id}/rescue": "RescueResult", "/api/flights/{flight_id}/sweep": "SweepResult",
             "/api/flights/{flight_id}/loss-sweep": "LossSweepResult", "/api/evaluate": "EvaluateResult",
             "/api/analyze": "AnalyzeResponse", "/api/replay": "ReplayReport"}
    for path, name in typed.items():
        ref = schema["paths"][path]["post"]["responses"]["200"]["content"]["application/json"]["schema"]["$ref"]
        assert ref == f"#/components/schemas/{name}"
    summary_ref = schema["components"]["schemas"]["FlightWithSummary"]["properties"]["summary"]["$ref"]
    assert summary_ref.endswith("/AnalyzeSummary")
    # the request examples run on the bundled samples: "Try it out" starts on a real flight
    rescue = schema["paths"]["/api/flights/{flight_id}/rescue"]["post"]
    assert {e["value"] for e in rescue["parameters"][0]["examples"].values()} == set(ids.values())
    assert rescue["requestBody"]["content"]["application/json"]["examples"]
    evaluate = schema["paths"]["/api/evaluate"]["post"]["requestBody"]["content"]["application/json"]["examples"]
    assert set(evaluate["samples"]["value"]["flight_ids"]) == set(ids.values())


def test_the_openapi_examples_follow_the_library(sample_library, make_client):
    """The schema is built once and kept, but a deleted sample leaves its examples at once."""
    client = make_client(sample_library)

    def example_ids() -> set[str]:
        rescue = client.get("/openapi.json").json()["paths"]["/api/flights/{flight_id}/rescue"]["post"]
        return {e["value"] for e in rescue["parameters"][0]["examples"].values()}

    before = example_ids()
    assert before == example_ids() and len(before) >= 2
    gone = sorted(before)[0]
    assert client.delete(f"/api/flights/{gone}").status_code == 204
    assert example_ids() == before - {gone}


def test_the_openapi_examples_are_valid_requests(lib_client, ids):
    """Every body example in /docs is accepted by its route (200) on the sample it names."""
    schema = lib_client.get("/openapi.json").json()
    fid = ids["survey"]
    for path, item in schema["paths"].items():
        post = item.get("post", {})
        examples = post.get("requestBody", {}).get("content", {}).get("application/json", {}).get("examples", {})
        for name, example in examples.items():
            r = lib_client.post(path.replace("{flight_id}", fid), json=example["value"])
            assert r.status_code == 200, (path, name, r.text[:300])


def test_presets_publish_the_one_defaults_table(lib_client, ids):
    table = lib_client.get("/api/presets").json()["defaults"]
    assert table == json.loads(json.dumps(defaults_table()))
    assert table["request"]["draws"] == DEFAULTS["draws"] and table["request"]["seed"] == DEFAULTS["seed"]
    assert table["request"]["methods"] == lib_client.get("/api/presets").json()["methods"]
    assert "farthest" in table["loss_time_rule"] or "greatest distance" in table["loss_time_rule"]
    # an empty request is the table's request, at the rescue and at the export
    empty = lib_client.post(f"/api/flights/{ids['calm']}/rescue", json={}).json()
    explicit = lib_client.post(f"/api/flights/{ids['calm']}/rescue", json=table["request"]).json()
    assert empty["results"] == explicit["results"] and empty["scenario"]["draws"] == DEFAULTS["draws"]
    exported = lib_client.get(f"/api/flights/{ids['calm']}/export?format=geojson").json()
    by_method = {f["properties"]["method"]: f["properties"] for f in exported["features"]
                 if f["properties"].get("route") == "return"}
    for r in empty["results"]:
        assert by_method[r["method"]]["landing_error_m"] == r["landing_error_m"], r["method"]
