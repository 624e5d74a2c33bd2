"""``POST /api/replay``: a result or a saved bundle recomputed from the library; mismatches and missing inputs named."""

from __future__ import annotations

import copy
import json

from tests.api.conftest import sample_file, sample_ids
from tests.conftest import SAMPLES

FAST = {"preset": "paper", "draws": 2, "seed": 5, "methods": ["replay", "wpm", "triangle"]}


def test_an_api_result_and_a_saved_bundle_both_replay(lib_client):
    fid = sample_ids(lib_client)["steady"]
    result = lib_client.post(f"/api/flights/{fid}/rescue", json={**FAST, "alpha": 0.7}).json()
    report = lib_client.post("/api/replay", json=result).json()
    assert report["match"] is True and report["kind"] == "rescue" and report["numbers_compared"] > 100
    bundle, rest = result["bundle"], {k: v for k, v in result.items() if k != "bundle"}
    saved = {**bundle, "result": rest}  # what the dashboard's "Result bundle" button writes
    assert lib_client.post("/api/replay", json=saved).json()["match"] is True


def test_a_changed_number_is_a_mismatch_with_its_path(lib_client):
    fid = sample_ids(lib_client)["gusty"]
    result = lib_client.post(f"/api/flights/{fid}/rescue", json=FAST).json()
    changed = copy.deepcopy(result)
    changed["results"][2]["success_rate"]["20m"] = 0.123
    report = lib_client.post("/api/replay", json=changed).json()
    assert report["match"] is False and report["mismatch_count"] == 1
    assert report["mismatches"] == [{"path": "results[2].success_rate.20m", "bundle": 0.123,
                                     "replayed": result["results"][2]["success_rate"]["20m"]}]


def test_a_stripped_flight_and_a_library_trained_lasso_replay(lib_client):
    up = lib_client.post("/api/flights", files={"log": ("steady.csv", sample_file("steady")),
                                                "anemometer": ("a.txt", sample_file("steady", "anemometer"))},
                         data={"strip_location": "true", "name": "stripped steady"})
    fid = up.json()["flight"]["id"]
    result = lib_client.post(f"/api/flights/{fid}/rescue",
                             json={**FAST, "methods": ["lasso"], "lasso_train": "library"}).json()
    assert result["bundle"]["inputs"][0]["location_stripped"] is True and result["bundle"]["training_library"]
    assert lib_client.post("/api/replay", json=result).json()["match"] is True
    lib_client.delete(f"/api/flights/{fid}")
    gone = lib_client.post("/api/replay", json=result)
    assert gone.status_code == 404 and gone.json()["error"]["code"] == "not_found"
    assert "bundle.inputs.0" in gone.json()["error"]["message"] and "stripped steady" in gone.json()["error"]["message"]


def test_what_is_not_a_bundle_is_a_422_naming_the_field(lib_client):
    r = lib_client.post("/api/replay", json={"results": []})
    assert r.status_code == 422 and r.json()["error"]["field"] == "bundle"
    r = lib_client.post("/api/replay", json=[1, 2])
    assert r.status_code == 422 and r.json()["error"]["field"] == "body"
    r = lib_client.post("/api/replay", json={"kind": "teleport", "inputs": [{"sha256": {"log": "x"}}], "result": {}})
    assert r.status_code == 422 and r.json()["error"]["field"] == "bundle.kind"


def test_a_cli_bundle_replays_on_the_server(lib_client, tmp_path, capsys, realdata):
    """The new-user trial: `homewind rescue --bundle` wrote clock_offset_s 0 and no orientuv, the server
    stores orientuv "std": the same file read the same way is found, for an upload and for a sample."""
    from homewind.cli import main

    m600 = realdata / "nmt-m600p-trisonica" / "20230419-Flight0_merge.csv"
    up = lib_client.post("/api/flights", files={"log": (m600.name, m600.read_bytes())}, data={"mapping": "nmt-m600p"})
    assert up.status_code in (200, 201), up.text
    steady = [str(SAMPLES / "steady" / "flight.csv"), "--anemometer", str(SAMPLES / "steady" / "anemometer.txt")]
    for argv in ([str(m600), "--mapping", "nmt-m600p"], steady):
        bundle = tmp_path / "b.json"
        assert main(["rescue", *argv, "--draws", "3", "--method", "triangle", "flow", "--bundle", str(bundle)]) == 0
        capsys.readouterr()
        r = lib_client.post("/api/replay", json=json.loads(bundle.read_text()))
        assert r.status_code == 200, r.text
        assert r.json()["match"] is True, r.json()
    # another reading of the same file is still not the stored flight
    doc = json.loads(bundle.read_text())
    doc["inputs"][0]["load_params"]["orientuv"] = "ati"
    assert lib_client.post("/api/replay", json=doc).status_code == 404
