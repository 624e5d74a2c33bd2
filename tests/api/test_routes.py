"""Every route on its happy path (TestClient on a copy of the sample library)."""

from __future__ import annotations

import asyncio
import csv
import hashlib
import io
import json
import re

import httpx
import numpy as np
import pytest

from homewind import __version__
from homewind.api.app import PLOTLY_JS
from homewind.core.geo import latlon_to_north_east
from tests.api.conftest import sample_file, sample_ids, sample_variant
from tests.conftest import REPO, run_async

# One draw of the deterministic "paper" preset keeps each analysis well under a second.
FAST = {"preset": "paper", "draws": 1, "seed": 7}
# [m] the summary rounds distances to 0.01 m: three rounded values of <= 0.005 m each
SUMMARY_ROUNDING_M = 0.015
SUMMARY_TIME_STEP_S = 1e-3  # [s] the summary rounds times to 1 ms (the error is half of it)


def test_health(lib_client):
    body = lib_client.get("/api/health").json()
    assert body["status"] == "ok" and body["version"] == __version__
    assert body["flights"] >= 4 and body["token_required"] is False
    assert body["limits"]["max_upload_bytes"] == 64 * 1024 * 1024


def test_samples_are_listed_and_loaded_as_flights(lib_client):
    samples = lib_client.get("/api/samples").json()["samples"]
    index = json.loads((REPO / "samples" / "index.json").read_text())["samples"]
    assert [s["name"] for s in samples] == [s["name"] for s in index]
    ids = sample_ids(lib_client)
    for s in samples:
        assert s["flight_id"] == ids[s["name"]]
        row = lib_client.get(f"/api/flights/{s['flight_id']}").json()["flight"]
        assert row["sample"] is True and row["has_airflow"] is True


def test_first_start_loads_samples_once(make_client):
    c = make_client(load_samples=True)
    rows = c.get("/api/flights").json()["flights"]
    assert sorted(r["name"] for r in rows) == ["calm", "gusty", "steady", "survey"]
    assert all(r["sample"] for r in rows)


def test_presets_give_defaults_and_fields(lib_client):
    body = lib_client.get("/api/presets").json()
    assert set(body["presets"]) == {"paper", "physical", "stress"}
    assert body["presets"]["paper"]["kappa"] == 0.0 and body["presets"]["physical"]["kappa"] == 1.0
    names = {f["name"] for f in body["fields"]}
    assert {"kappa", "truth", "reading", "gamma_lo", "dt_s"} <= names
    assert set(body["presets"]["physical"]) <= names
    assert body["methods"] == ["replay", "wpm", "lasso", "bearing", "triangle", "triangle_retrace", "flow"]


def test_upload_get_list_delete(lib_client):
    log, anem = sample_file("steady"), sample_file("steady", "anemometer")
    r = lib_client.post(
        "/api/flights",
        files={"log": ("C:\\Users\\pilot\\steady.csv", log), "anemometer": ("../../anem.txt", anem)},
        # an anemometer offset the bundled "steady" sample was not loaded with: a new reading of its
        # files, so a new flight (the same files read the same way would be a duplicate: 200)
        data={"name": "my steady flight", "orientuv": "std", "clock_offset_s": "0.5"},
    )
    assert r.status_code == 201, r.text
    body = r.json()
    row = body["flight"]
    assert row["name"] == "my steady flight" and row["sample"] is False and row["location_stripped"] is False
    assert row["sha256"] == {"log": hashlib.sha256(log).hexdigest(), "anemometer": hashlib.sha256(anem).hexdigest()}
    assert row["dialect"] == "airdata" and row["has_airflow"] and row["has_gnss"]
    assert set(body["summary"]) == {"flight", "forward", "airflow", "checks"}
    assert body["summary"]["airflow"]["calibration_k"] > 0
    got = lib_client.get(f"/api/flights/{row['id']}").json()
    assert got == body
    listed = lib_client.get("/api/flights").json()["flights"]
    assert row in listed
    assert lib_client.delete(f"/api/flights/{row['id']}").status_code == 204
    assert lib_client.get(f"/api/flights/{row['id']}").status_code == 404
    assert row["id"] not in {r["id"] for r in lib_client.get("/api/flights").json()["flights"]}


def test_client_file_names_are_labels_only(lib_client):
    r = lib_client.post("/api/flights", files={"log": ("../../../etc/passwd", sample_file("calm"))})
    assert r.status_code == 201, r.text
    row = r.json()["flight"]
    assert row["name"] == "passwd"
    data_dir = lib_client.app.state.homewind.settings.data_dir
    stored = [p.name for p in (data_dir / "uploads").iterdir()]
    assert "passwd" not in stored and row["sha256"]["log"] in stored
    lib_client.delete(f"/api/flights/{row['id']}")


def test_strip_location_keeps_local_track_only(lib_client):
    log = sample_file("calm")
    state = lib_client.app.state.homewind
    uploads_before = {p.name for p in (state.settings.data_dir / "uploads").iterdir()}
    r = lib_client.post("/api/flights", files={"log": ("calm.csv", log)}, data={"strip_location": "true"})
    assert r.status_code == 201, r.text
    row = r.json()["flight"]
    assert row["location_stripped"] is True
    flight = state.library.load_flight(row["id"])
    assert np.all(np.isnan(flight.lat)) and np.all(np.isnan(flight.lon)) and flight.start_utc is None
    assert flight.gnss_north is not None and np.isfinite(flight.gnss_north).sum() > 100
    assert {p.name for p in (state.settings.data_dir / "uploads").iterdir()} == uploads_before
    # the series still has the local GNSS track
    s = lib_client.get(f"/api/flights/{row['id']}/series?max_points=500").json()
    assert any(v is not None for v in s["gnss_north"])
    # GeoJSON needs lat/lon: 409 pointing to CSV; CSV works with empty lat/lon
    g = lib_client.get(f"/api/flights/{row['id']}/export?format=geojson")
    assert g.status_code == 409 and g.json()["error"]["code"] == "conflict" and "csv" in g.json()["error"]["message"]
    c = lib_client.get(f"/api/flights/{row['id']}/export?format=csv&preset=paper&methods=replay")
    assert c.status_code == 200
    first = next(csv.DictReader(io.StringIO(c.text)))
    assert first["lat_deg"] == "" and first["north_m"] != ""
    lib_client.delete(f"/api/flights/{row['id']}")


def test_series_is_downsampled_with_shared_indices(lib_client):
    fid = sample_ids(lib_client)["survey"]
    s = lib_client.get(f"/api/flights/{fid}/series?max_points=1000").json()
    n = len(s["t"])
    assert n <= 1000 and s["total_samples"] > 5000
    for key in ("north", "east", "up", "gnss_north", "gnss_east", "v_north", "v_east", "v_up", "airflow_north",
                "airflow_east", "wind_north", "wind_east", "height", "yaw", "indices"):  # fmt: skip
        assert len(s[key]) == n, key
    assert s["indices"][0] == 0 and s["indices"][-1] == s["total_samples"] - 1
    assert all(b > a for a, b in zip(s["t"], s["t"][1:], strict=False))
    summary = lib_client.get(f"/api/flights/{fid}").json()["summary"]
    assert s["loss_time_default_s"] == pytest.approx(summary["forward"]["loss_time_default_s"], abs=SUMMARY_TIME_STEP_S)
    # the point farthest from home is kept. track_indices keeps the dead-reckoned track's
    # farthest sample j; the default loss is the GNSS track's farthest sample i. With drift
    # |P - G| <= drift_max: |G_j| >= |P_j| - d >= |P_i| - d >= |G_i| - 2d, so unless the loss
    # sample itself is kept the kept GNSS track still reaches max_distance - 2·drift_max.
    fwd = summary["forward"]
    kept_gnss_m = max(np.hypot(s["gnss_north"][i] or 0, s["gnss_east"][i] or 0) for i in range(n))
    assert min(abs(t - s["loss_time_default_s"]) for t in s["t"]) < 1e-6 or (
        kept_gnss_m >= fwd["max_distance_m"] - 2 * fwd["drift_max_m"] - SUMMARY_ROUNDING_M
    )


def test_rescue_returns_result_and_bundle(lib_client):
    ids = sample_ids(lib_client)
    r = lib_client.post(f"/api/flights/{ids['steady']}/rescue", json=FAST)
    assert r.status_code == 200, r.text
    body = r.json()
    assert {"loss", "scenario", "results", "forward", "bundle"} <= set(body)
    assert [x["method"] for x in body["results"]] == ["replay", "wpm", "lasso", "bearing", "triangle", "triangle_retrace", "flow"]
    b = body["bundle"]
    row = lib_client.get(f"/api/flights/{ids['steady']}").json()["flight"]
    assert b["kind"] == "rescue" and b["homewind_version"] == __version__ and b["seed"] == 7
    assert b["inputs"][0]["sha256"] == row["sha256"] and b["request"] == FAST
    assert b["scenario"]["preset"] == "paper"
    # reproducible: the same request gives the same numbers
    again = lib_client.post(f"/api/flights/{ids['steady']}/rescue", json=FAST).json()
    assert again["results"] == body["results"]
    # the paper preset at gamma = 1 lands replay exactly home (DESIGN §6)
    replay = body["results"][0]
    assert replay["landing_error_m"]["median"] < 1e-6  # float round-off only


def test_rescue_with_library_training_lists_the_training_flights(lib_client):
    ids = sample_ids(lib_client)
    req = {**FAST, "methods": ["lasso"], "lasso_train": "library"}
    body = lib_client.post(f"/api/flights/{ids['calm']}/rescue", json=req).json()
    trained_on = {x["flight_id"] for x in body["bundle"]["training_library"]}
    assert ids["calm"] not in trained_on and {ids["steady"], ids["gusty"], ids["survey"]} <= trained_on


def test_sweep(lib_client):
    fid = sample_ids(lib_client)["calm"]
    req = {**FAST, "alphas": [0.8, 0.9, 1.0], "betas": {"lo": 0.0, "hi": 0.2, "step": 0.1}}
    r = lib_client.post(f"/api/flights/{fid}/sweep", json=req)
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["alphas"] == [0.8, 0.9, 1.0] and len(body["betas"]) == 3
    assert len(body["median_error_m"]) == 3 and all(len(row) == 3 for row in body["median_error_m"])
    assert body["bundle"]["kind"] == "sweep" and body["bundle"]["request"]["alphas"] == [0.8, 0.9, 1.0]


def test_evaluate_over_flights(lib_client):
    ids = sample_ids(lib_client)
    flight_ids = [ids["calm"], ids["steady"], ids["gusty"]]
    req = {**FAST, "methods": ["replay", "lasso"], "lasso_train": "library", "flight_ids": flight_ids}
    r = lib_client.post("/api/evaluate", json=req)
    assert r.status_code == 200, r.text
    body = r.json()
    assert [f["flight_id"] for f in body["flights"]] == flight_ids
    assert {p["method"] for p in body["pooled"]} == {"replay", "lasso"}
    assert [i["flight_id"] for i in body["bundle"]["inputs"]] == flight_ids


def test_evaluate_skips_a_flight_that_cannot_be_rescued(lib_client):
    """calm lasts 296 s, steady 262 s: a loss at 280 s skips steady only; alone it is a 422 naming it."""
    ids = sample_ids(lib_client)
    req = {**FAST, "methods": ["replay"], "loss_time_s": 280.0, "flight_ids": [ids["calm"], ids["steady"]]}
    r = lib_client.post("/api/evaluate", json=req)
    assert r.status_code == 200, r.text
    calm, steady = r.json()["flights"]
    assert steady["flight_id"] == ids["steady"] and steady["results"] == [] and steady["error"]["code"]
    assert calm["results"] and r.json()["pooled"][0]["flights"] == 1
    r = lib_client.post("/api/evaluate", json={**req, "flight_ids": [ids["steady"]]})
    assert r.status_code == 422 and "steady" in r.json()["error"]["message"]


def test_analyze_stores_nothing(lib_client):
    before = lib_client.get("/api/flights").json()["flights"]
    r = lib_client.post(
        "/api/analyze",
        files={"log": ("steady.csv", sample_file("steady")), "anemometer": ("a.txt", sample_file("steady", "anemometer"))},
        data={"request": json.dumps({**FAST, "methods": ["triangle"]})},
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["summary"]["flight"]["has_airflow"] is True
    assert [x["method"] for x in body["rescue"]["results"]] == ["triangle"]
    assert body["rescue"]["bundle"]["inputs"][0]["sha256"]["log"] == hashlib.sha256(sample_file("steady")).hexdigest()
    assert lib_client.get("/api/flights").json()["flights"] == before
    plain = lib_client.post("/api/analyze", files={"log": ("calm.csv", sample_file("calm"))})
    assert plain.status_code == 200 and plain.json()["rescue"] is None


def test_export_geojson_is_wgs84_and_matches_the_routes(lib_client):
    fid = sample_ids(lib_client)["calm"]
    r = lib_client.get(f"/api/flights/{fid}/export?format=geojson&preset=paper&methods=replay,triangle")
    assert r.status_code == 200 and r.headers["content-type"].startswith("application/geo+json")
    gj = r.json()
    assert gj["type"] == "FeatureCollection"
    kinds = [(f["properties"].get("route"), f["properties"].get("method")) for f in gj["features"] if f["geometry"]["type"] == "LineString"]
    assert kinds == [("forward", None), ("gnss", None), ("return", "replay"), ("return", "triangle")]
    flight = lib_client.app.state.homewind.library.load_flight(fid)
    home = next(f for f in gj["features"] if f["properties"].get("point") == "home")["geometry"]["coordinates"]
    i0 = int(np.flatnonzero(flight.gnss_valid)[0])
    assert home == pytest.approx([flight.lon[i0], flight.lat[i0]], abs=1e-8)
    # the GNSS line, projected back, is the flight's GNSS track (0.1 m: equirectangular round trip, rounding to 1e-8 deg)
    gnss = next(f for f in gj["features"] if f["properties"].get("route") == "gnss")["geometry"]["coordinates"]
    lon, lat = np.array([c[0] for c in gnss]), np.array([c[1] for c in gnss])
    n, e = latlon_to_north_east(lat, lon, flight.lat[i0], flight.lon[i0])
    ok = flight.gnss_valid
    n_ref, e_ref = latlon_to_north_east(flight.lat[ok], flight.lon[ok], flight.lat[i0], flight.lon[i0])
    np.testing.assert_allclose(n, n_ref, atol=0.1)
    np.testing.assert_allclose(e, e_ref, atol=0.1)


def test_export_csv(lib_client):
    fid = sample_ids(lib_client)["calm"]
    r = lib_client.get(f"/api/flights/{fid}/export?format=csv&preset=paper&methods=wpm")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert {row["route"] for row in rows} == {"forward", "gnss", "return"}
    assert {row["method"] for row in rows if row["route"] == "return"} == {"wpm"}
    assert all(row["lat_deg"] for row in rows)


def test_report_is_self_contained_html(lib_client):
    fid = sample_ids(lib_client)["calm"]
    r = lib_client.get(f"/api/flights/{fid}/report?preset=paper&methods=replay,triangle")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    page = r.text
    assert "<title>Homewind report: calm</title>" in page
    assert page.count("Plotly.newPlot") == 3
    # plotly.js is inlined, and nothing is fetched from the network
    assert PLOTLY_JS.read_text()[:200] in page or "plotly.js v" in page
    assert not re.search(r"<script[^>]+src=", page)
    # the only CDN mention is plotly.js's own default topojson URL (used by geo maps, which we do not draw)
    assert page.count("cdn.plot.ly") == PLOTLY_JS.read_text().count("cdn.plot.ly")


def test_dashboard_and_vendored_plotly(lib_client):
    index = lib_client.get("/")
    assert index.status_code == 200 and index.headers["content-type"].startswith("text/html")
    js = lib_client.get("/vendor/plotly.min.js")
    assert js.status_code == 200 and js.content == PLOTLY_JS.read_bytes()
    css = lib_client.get("/css/app.css")
    assert css.status_code == 200 and css.content == (REPO / "frontend" / "css" / "app.css").read_bytes()
    assert lib_client.get("/docs").status_code == 200
    schema = lib_client.get("/openapi.json").json()
    assert "/api/flights/{flight_id}/rescue" in schema["paths"]
    assert "multipart/form-data" in schema["paths"]["/api/flights"]["post"]["requestBody"]["content"]


def test_repeated_analysis_is_served_from_the_cache_until_the_flight_goes(lib_client):
    r = lib_client.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))}, data={"name": "cache"})
    fid = r.json()["flight"]["id"]
    req = {**FAST, "methods": ["replay"]}
    first = lib_client.post(f"/api/flights/{fid}/rescue", json=req)
    assert first.headers["x-homewind-cache"] == "miss"
    # same request, keys in another order: a hit with the very same body
    second = lib_client.post(f"/api/flights/{fid}/rescue", json=dict(reversed(list(req.items()))))
    assert second.headers["x-homewind-cache"] == "hit" and second.content == first.content
    other_seed = lib_client.post(f"/api/flights/{fid}/rescue", json={**req, "seed": 8})
    assert other_seed.headers["x-homewind-cache"] == "miss"
    library = lib_client.post(f"/api/flights/{fid}/rescue", json={**req, "methods": ["lasso"], "lasso_train": "library"})
    assert library.headers["x-homewind-cache"] == "off"
    lib_client.delete(f"/api/flights/{fid}")
    assert lib_client.post(f"/api/flights/{fid}/rescue", json=req).status_code == 404


def test_identical_requests_in_flight_share_one_computation(make_client, sample_library):
    c = make_client(library=sample_library)
    fid = sample_ids(c)["steady"]
    req = {**FAST, "methods": ["replay", "wpm"], "seed": 99}

    async def burst():
        transport = httpx.ASGITransport(app=c.app)
        async with httpx.AsyncClient(transport=transport, base_url="http://t") as ac:
            return await asyncio.gather(*(ac.post(f"/api/flights/{fid}/rescue", json=req) for _ in range(8)))

    answers = run_async(burst())
    assert {r.status_code for r in answers} == {200}
    how = sorted(r.headers["x-homewind-cache"] for r in answers)
    assert how.count("miss") == 1 and set(how) <= {"miss", "shared", "hit"}
    assert len({r.content for r in answers}) == 1


def test_loss_sweep_route(lib_client):
    ids = sample_ids(lib_client)
    req = {"draws": 2, "instants": 8, "methods": ["replay", "triangle", "flow"]}
    r = lib_client.post(f"/api/flights/{ids['survey']}/loss-sweep", json=req)
    assert r.status_code == 200, r.text
    body = r.json()
    assert {"scenario", "loss_sweep", "bundle"} <= set(body)
    assert body["bundle"]["kind"] == "loss-sweep" and body["bundle"]["request"] == req
    assert len(body["loss_sweep"]["instants"]) == 8
    assert [s["method"] for s in body["loss_sweep"]["summary"]] == ["replay", "triangle", "flow"]
    again = lib_client.post(f"/api/flights/{ids['survey']}/loss-sweep", json=req)
    assert again.headers["X-Homewind-Cache"] == "hit" and again.json()["loss_sweep"] == body["loss_sweep"]


def test_evaluate_with_a_loss_sweep(lib_client):
    ids = sample_ids(lib_client)
    body = {"flight_ids": [ids["steady"], ids["gusty"]], "draws": 2, "methods": ["replay", "triangle"],
            "loss_sweep": 5}
    r = lib_client.post("/api/evaluate", json=body)
    assert r.status_code == 200, r.text
    pooled = r.json()["pooled"]
    assert all(p["instants"] == 10 and "e_over_d_p90" in p for p in pooled)


def test_an_evaluation_over_the_work_ceiling_is_a_422_for_the_request_not_a_subset(sample_library, make_client):
    """The REST trial: 42 flights × 500 moments × 200 draws came back 200 over the first 8 flights. The whole
    batch is estimated before any flight flies (core.evaluate.screen_flight): a ceiling between one flight's
    work and four flights' work lets one through and refuses the four, naming what to ask less of."""
    from homewind.core.evaluate import screen_flight
    from homewind.service.flights import load_flight
    from homewind.service.rescue import evaluate_request

    req = {"loss_sweep": 12, "draws": 10, "methods": ["replay", "triangle", "flow"]}
    s = evaluate_request(req)
    works = [screen_flight(load_flight(sample_file(n), "f.csv", anemometer=sample_file(n, "anemometer"),
                                     anemometer_name="a.txt"), s)[2] for n in ("calm", "steady", "gusty", "survey")]
    client = make_client(sample_library, max_work=int(1.05 * max(works)))
    assert client.get("/api/health").json()["limits"]["max_work"] == int(1.05 * max(works))
    ids = list(sample_ids(client).values())
    alone = client.post("/api/evaluate", json={**req, "flight_ids": ids[:1]})
    assert alone.status_code == 200, alone.text
    every = client.post("/api/evaluate", json={**req, "flight_ids": ids})
    assert every.status_code == 422, every.text[:300]
    error = every.json()["error"]
    assert error["field"] == "draws" and "HOMEWIND_MAX_WORK" in error["message"]
    assert "loss moments (loss_sweep)" in error["message"]


def test_the_same_file_uploaded_at_once_is_one_flight(lib_client):
    """The REST trial: ten parallel uploads of one new file made ten flights. Now one 201, nine 200s naming it."""
    import threading

    data = sample_variant("steady", 7)
    before = len(lib_client.get("/api/flights").json()["flights"])
    answers, gate = [], threading.Barrier(10)

    def upload():
        gate.wait()
        answers.append(lib_client.post("/api/flights", files={"log": ("same.csv", data)}))

    threads = [threading.Thread(target=upload) for _ in range(10)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    codes = sorted(r.status_code for r in answers)
    assert codes == [200] * 9 + [201], codes
    ids = {r.json()["flight"]["id"] for r in answers}
    assert len(ids) == 1 and {r.headers["location"] for r in answers} == {f"/api/flights/{ids.pop()}"}
    assert sorted(r.json()["duplicate"] for r in answers) == [False] + [True] * 9
    assert len(lib_client.get("/api/flights").json()["flights"]) == before + 1
    assert len(lib_client.app.state.homewind.uploads) == 0   # no lock kept once nobody holds or waits
    op = lib_client.get("/openapi.json").json()["paths"]["/api/flights"]["post"]["responses"]
    assert "Location" in op["201"]["headers"] and "Location" in op["200"]["headers"]


def test_a_flight_deleted_while_its_evaluation_runs_is_still_in_that_evaluation(lib_client):
    """The REST trial: a DELETE during a batch turned the whole answer into a 404 after the work. The batch
    is of the flights as they were when it started, bundle included."""
    import threading
    import time

    ids = []
    for name in ("steady", "gusty", "survey"):
        variant = sample_variant(name, 11)
        r = lib_client.post("/api/flights", files={"log": (f"{name}-del.csv", variant)})
        assert r.status_code in (200, 201), r.text
        ids.append(r.json()["flight"]["id"])
    answer = {}

    def evaluate():
        # about 2 s of work here (60 moments × 200 draws of three long flights): the DELETE lands mid-way
        answer["r"] = lib_client.post("/api/evaluate", json={"flight_ids": ids, "loss_sweep": 60, "draws": 200,
                                                             "methods": ["replay", "triangle", "flow"]})
        answer["answered"] = time.monotonic()

    runner = threading.Thread(target=evaluate)
    runner.start()
    time.sleep(0.5)   # the worker has read the rows and loaded the flights, and is flying them
    assert lib_client.delete(f"/api/flights/{ids[0]}").status_code == 204
    deleted = time.monotonic()
    runner.join()
    assert deleted < answer["answered"], "the evaluation ended before the DELETE: it tested nothing"
    r = answer["r"]
    assert r.status_code == 200, r.text[:300]
    body = r.json()
    assert [f["flight_id"] for f in body["flights"]] == ids and all("error" not in f for f in body["flights"])
    assert [i["flight_id"] for i in body["bundle"]["inputs"]] == ids
    for fid in ids[1:]:
        assert lib_client.delete(f"/api/flights/{fid}").status_code == 204
