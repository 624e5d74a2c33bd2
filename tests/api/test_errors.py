"""Every error path: the status, and the ``{"error": {...}}`` body naming file/line/column or field."""

from __future__ import annotations

import json

import pytest

from tests.api.conftest import sample_file, sample_ids
from tests.conftest import SAMPLES, run_async

FAST = {"preset": "paper", "draws": 1, "methods": ["replay"]}
TOKEN = "s3cret-token"


def err(r, status: int, code: str) -> dict:
    """Assert the status and error code; return the error object."""
    assert r.status_code == status, r.text
    body = r.json()
    assert set(body) == {"error"}, body
    assert body["error"]["code"] == code, body
    assert body["error"]["message"]
    return body["error"]


@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("GET", "/api/flights/nope"),
        ("DELETE", "/api/flights/nope"),
        ("GET", "/api/flights/nope/series"),
        ("POST", "/api/flights/nope/rescue"),
        ("POST", "/api/flights/nope/sweep"),
        ("GET", "/api/flights/nope/export"),
        ("GET", "/api/flights/nope/report"),
    ],
)
def test_unknown_flight_is_404(lib_client, method, path):
    r = lib_client.request(method, path, json={} if method == "POST" else None)
    assert "nope" in err(r, 404, "not_found")["message"]


def test_an_absurd_id_is_not_echoed_whole(lib_client):
    # issue 14: a 10 MB id came back as a 10 MB body; ids are cut to 64 characters in messages
    e = err(lib_client.get("/api/flights/" + "a" * 60_000), 404, "not_found")
    assert e["message"] == f"no flight with id {'a' * 64!r}… (60000 characters)"
    r = lib_client.post("/api/evaluate", json={**FAST, "flight_ids": ["b" * 10_000_000]})
    assert len(r.content) < 1000 and "(10000000 characters)" in err(r, 404, "not_found")["message"]
    e = err(lib_client.get("/api/nope/" + "c" * 50_000), 404, "not_found")
    assert len(e["message"]) < 300 and e["message"].endswith("(50010 characters)")  # "/api/nope/" + 50 000
    assert "nope" in err(lib_client.get("/api/flights/nope"), 404, "not_found")["message"]  # short ids as before


def test_evaluate_with_an_unknown_flight_is_404(lib_client):
    ids = sample_ids(lib_client)
    err(lib_client.post("/api/evaluate", json={**FAST, "flight_ids": [ids["calm"], "nope"]}), 404, "not_found")


def test_fastapi_own_errors_have_the_body(lib_client):
    err(lib_client.get("/api/nope"), 404, "not_found")
    err(lib_client.get("/api/flights/x/y/z"), 404, "not_found")
    err(lib_client.delete("/api/flights"), 405, "method_not_allowed")
    err(lib_client.put("/api/health"), 405, "method_not_allowed")
    err(lib_client.get("/no-such-file.js"), 404, "not_found")
    fid = sample_ids(lib_client)["calm"]
    e = err(lib_client.get(f"/api/flights/{fid}/series?max_points=1"), 422, "invalid_request")
    assert e["field"] == "max_points"
    e = err(lib_client.get(f"/api/flights/{fid}/export?format=shp"), 422, "invalid_request")
    assert e["field"] == "format"


@pytest.mark.parametrize(("body", "says"), [
    (b"{not json", "not valid JSON: Expecting property name enclosed in double quotes (at character 1)"),
    (b'{"draws": 3,}', "not valid JSON"),
    (b"[1, 2]", "must be a JSON object"),
    (b"", "the request body is missing"),
])
def test_malformed_json_bodies_get_a_sentence_naming_the_body(lib_client, body, says):
    fid = sample_ids(lib_client)["calm"]
    r = lib_client.post(f"/api/flights/{fid}/rescue", content=body, headers={"content-type": "application/json"})
    e = err(r, 422, "invalid_request")
    assert e["field"] == "body" and says in e["message"], e


def test_a_bad_request_in_the_export_query_names_its_field(lib_client):
    fid = sample_ids(lib_client)["calm"]
    e = err(lib_client.get(f"/api/flights/{fid}/export", params={"format": "csv", "request": "{oops"}), 422,
            "invalid_request")
    assert e["field"] == "request" and "line 1, column 2" in e["message"]
    e = err(lib_client.get(f"/api/flights/{fid}/export", params={"format": "csv", "request": '{"draws": 0}'}), 422,
            "invalid_request")
    assert e["field"] == "request.draws"
    assert e["message"].startswith("request.draws: ") and e["message"].count("request.draws") == 1   # named once
    e = err(lib_client.get(f"/api/flights/{fid}/report", params={"request": '{"overrides": {"kappa": 9}}'}), 422,
            "invalid_request")
    assert e["field"] == "overrides.kappa"


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"draws": 0}, "draws"),
        ({"methods": ["teleport"]}, "methods.0"),
        ({"warp": 9}, "warp"),
        ({"preset": "moon"}, "preset"),
        ({"overrides": {"kappa": 5}}, "overrides.kappa"),
        ({"overrides": {"no_such_field": 1}}, "overrides.no_such_field"),
        ({"methods": []}, "methods"),
    ],
)
def test_bad_rescue_requests_are_422_naming_the_field(lib_client, body, field):
    fid = sample_ids(lib_client)["calm"]
    e = err(lib_client.post(f"/api/flights/{fid}/rescue", json={**FAST, **body}), 422, "invalid_request")
    assert e["field"] == field


@pytest.mark.parametrize("body,field", [
    ({"preset": "storm"}, "preset"),
    ({"instants": 0}, "instants"),
    ({"instants": 400, "draws": 1000}, "instants"),
    ({"overrides": {"flow_height_m": 0}}, "overrides.flow_height_m"),
    ({"methods": ["flow", "teleport"]}, "methods.1"),
])
def test_bad_loss_sweep_requests_are_422_naming_the_field(lib_client, body, field):
    ids = sample_ids(lib_client)
    r = lib_client.post(f"/api/flights/{ids['steady']}/loss-sweep", json=body)
    assert err(r, 422, "invalid_request")["field"] == field


def test_loss_sweep_of_a_flight_that_never_leaves_home_is_422(lib_client):
    data = ("time(millisecond),latitude,longitude,xSpeed(m/s),ySpeed(m/s),zSpeed(m/s),height_above_takeoff(meters),"
            "compass_heading(degrees)\n")
    data += "".join(f"{i * 100},48.2,1.6,0.5,0,0,10,0\n" for i in range(100))  # 5 m north in 10 s
    up = lib_client.post("/api/flights", files={"log": ("hop.csv", data.encode())})
    assert up.status_code == 201, up.text
    fid = up.json()["flight"]["id"]
    r = lib_client.post(f"/api/flights/{fid}/loss-sweep", json={"draws": 1})
    assert err(r, 422, "invalid_request")["field"] == "loss_sweep"
    lib_client.delete(f"/api/flights/{fid}")


def test_bad_sweep_grid_is_422(lib_client):
    fid = sample_ids(lib_client)["calm"]
    e = err(lib_client.post(f"/api/flights/{fid}/sweep", json={**FAST, "alphas": "0:1"}), 422, "invalid_request")
    assert e["field"] == "alphas"


def test_evaluate_needs_flight_ids(lib_client):
    e = err(lib_client.post("/api/evaluate", json={**FAST, "flight_ids": []}), 422, "invalid_request")
    assert e["field"] == "flight_ids"


def _bad_inputs():
    return json.loads((SAMPLES / "index.json").read_text())["bad"]


@pytest.mark.parametrize("bad", _bad_inputs(), ids=lambda b: b["name"])
def test_bad_sample_inputs_name_file_line_column(lib_client, bad):
    role, rel = next(iter(bad["files"].items()))
    data = (SAMPLES / rel).read_bytes()
    name = rel.rsplit("/", 1)[-1]
    files = {role: (name, data)}
    if role == "anemometer":
        files["log"] = ("calm.csv", sample_file("calm"))
    exp = bad["expected_error"]
    e = err(lib_client.post("/api/flights", files=files), 400, exp["code"])
    assert e["file"] == name
    assert e.get("line") == exp["line"]
    if exp["column"] is not None:  # index.json leaves it open for some inputs; where it names one, it must match
        assert e.get("column") == exp["column"]
    assert exp["message_contains"] in e["message"]


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({"orientuv": "sideways"}, "orientuv"),
        ({"airflow": "sonic"}, "airflow"),
        ({"name": "n" * 201}, "name"),
        ({"clock_offset_s": "soon"}, "clock_offset_s"),
        ({"clock_offset_s": "nan"}, "clock_offset_s"),
        ({"strip_location": "maybe"}, "strip_location"),
        ({"mapping": "{broken"}, "mapping"),
        ({"anemometer_rate_hz": "10"}, "anemometer"),
        ({"colour": "red"}, "colour"),
    ],
)
def test_bad_form_fields_are_422(lib_client, data, field):
    r = lib_client.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))}, data=data)
    assert err(r, 422, "invalid_request")["field"] == field


def test_upload_without_a_log_or_not_multipart(lib_client):
    assert err(lib_client.post("/api/flights", data={"name": "x"}), 422, "invalid_request")["field"] == "log"
    assert err(lib_client.post("/api/flights", json={"log": "x"}), 422, "invalid_request")["field"] == "log"
    r = lib_client.post("/api/flights", data={"log": "not a file"}, files={"anemometer": ("a.txt", b"x")})
    assert err(r, 422, "invalid_request")["field"] == "log"


def test_unknown_mapping_preset_is_an_error_not_a_file_lookup(lib_client):
    r = lib_client.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))}, data={"mapping": "/etc/passwd"})
    assert r.status_code in (400, 422), r.text
    assert "root:" not in r.text


def test_analyze_request_field_errors(lib_client):
    files = {"log": ("calm.csv", sample_file("calm"))}
    e = err(lib_client.post("/api/analyze", files=files, data={"request": "[1, 2]"}), 422, "invalid_request")
    assert e["field"] == "request"
    e = err(lib_client.post("/api/analyze", files=files, data={"request": '{"draws": -1}'}), 422, "invalid_request")
    assert e["field"] == "request.draws"


def test_body_over_the_limit_is_413_naming_the_limit(make_client):
    c = make_client(max_upload_bytes=10_000)
    e = err(c.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))}), 413, "limit_exceeded")
    assert e["limit"] == 10_000 and e["unit"] == "bytes" and "10000" in e["message"]


def test_streamed_body_without_length_is_413(make_client):
    # TestClient buffers the body; that the server stops reading is checked on a real server (test_server.py)
    c = make_client(max_upload_bytes=50_000)

    def chunks():
        for _ in range(10):  # chunked: no Content-Length to refuse up front
            yield b"x" * 10_000

    r = c.post("/api/flights", content=chunks(), headers={"content-type": "multipart/form-data; boundary=zz"})
    assert err(r, 413, "limit_exceeded")["limit"] == 50_000


def test_row_limit_is_413_naming_file_and_limit(make_client):
    c = make_client(max_rows=1000)
    e = err(c.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))}), 413, "limit_exceeded")
    assert e["file"] == "calm.csv" and e["limit"] == 1000 and e["unit"] == "lines"
    # lines ended by a lone \r (which the parsers read) count too: they used to count as one line
    cr_only = sample_file("calm").replace(b"\r\n", b"\n").replace(b"\n", b"\r")
    e = err(c.post("/api/flights", files={"log": ("mac.csv", cr_only)}), 413, "limit_exceeded")
    assert e["file"] == "mac.csv"


def test_token_guards_writes_only(make_client):
    c = make_client(api_token=TOKEN)
    e = err(c.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))}), 401, "unauthorized")
    assert "Bearer" in e["message"]
    r = c.post("/api/flights", files={"log": ("calm.csv", b"x")}, headers={"Authorization": "Bearer wrong"})
    assert err(r, 401, "unauthorized")["message"] == "the bearer token is wrong"
    assert r.headers["www-authenticate"] == "Bearer"
    assert c.get("/api/health").json()["token_required"] is True
    assert c.get("/api/flights").status_code == 200
    auth = {"Authorization": f"Bearer {TOKEN}"}
    r = c.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))}, headers=auth)
    assert r.status_code == 201, r.text
    fid = r.json()["flight"]["id"]
    err(c.post(f"/api/flights/{fid}/rescue", json=FAST), 401, "unauthorized")
    assert c.post(f"/api/flights/{fid}/rescue", json=FAST, headers=auth).status_code == 200
    err(c.delete(f"/api/flights/{fid}"), 401, "unauthorized")
    assert c.get(f"/api/flights/{fid}").status_code == 200
    assert c.delete(f"/api/flights/{fid}", headers=auth).status_code == 204


def test_slow_analysis_is_504(make_client):
    c = make_client(analysis_timeout_s=0.001)
    # parsing goes through the same pool: the upload itself times out
    e = err(c.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))}), 504, "analysis_timeout")
    assert "HOMEWIND_ANALYSIS_TIMEOUT_S" in e["message"] and "0.001 s" in e["message"]
    assert "smaller file" in e["message"] and "draws" not in e["message"]  # an upload has no draws to cut


def test_work_past_the_ceiling_is_refused_before_it_runs(make_client, sample_library):
    c = make_client(library=sample_library, max_work=100)  # one draw of replay here is ~700 element-steps
    fid = sample_ids(c)["calm"]
    e = err(c.post(f"/api/flights/{fid}/rescue", json=FAST), 422, "invalid_request")
    assert e["field"] == "draws" and "element-steps" in e["message"] and "HOMEWIND_MAX_WORK" in e["message"]
    # the server keeps serving what fits: reading the flight simulates nothing
    assert c.get(f"/api/flights/{fid}").status_code == 200


def test_a_run_too_long_for_its_step_is_refused_naming_dt_s(lib_client):
    # the reproduction: 2000 draws at dt_s 0.01 with a day of t_max_s used to allocate gigabytes,
    # then compute for an hour after its 504; one return of 8.6 M steps is now refused up front
    fid = sample_ids(lib_client)["calm"]
    req = {"preset": "stress", "draws": 2000, "overrides": {"dt_s": 0.01, "t_max_s": 86400,
                                                           "wind_north": 20.0, "wind_east": 0.0}}
    e = err(lib_client.post(f"/api/flights/{fid}/rescue", json=req), 422, "invalid_request")
    assert e["field"] == "dt_s" and "t_max_s" in e["message"] and "8.64e+06 steps" in e["message"]
    for kind in ("sweep", "loss-sweep"):  # every door of the simulator
        got = lib_client.post(f"/api/flights/{fid}/{kind}", json={k: v for k, v in req.items() if k != "draws"})
        assert err(got, 422, "invalid_request")["field"] == "dt_s"


def test_a_timed_out_analysis_stops_computing():
    """The runner's deadline reaches the worker thread: the analysis stops at its next check."""
    import threading

    from homewind.api.errors import AnalysisTimeout
    from homewind.api.runner import AnalysisRunner
    from homewind.core import budget

    stopped = threading.Event()

    def endless(library):  # the shape of the simulator's chunk loop: work, then budget.check()
        try:
            while True:
                budget.check()
                threading.Event().wait(0.005)
        except budget.AnalysisCancelled:
            stopped.set()
            raise

    # thread isolation: the simulator's own deadline check is all that stops a thread (worker
    # processes are killed instead: tests/api/test_workers.py)
    runner = AnalysisRunner(None, workers=1, timeout_s=0.05, isolation="thread")
    with pytest.raises(AnalysisTimeout):
        run_async(runner.run(endless))
    # generous wait (the loop checks every 5 ms): it is the stopping that is tested, not its speed
    assert stopped.wait(timeout=30.0)
    runner.shutdown()


def test_unexpected_failure_is_500_without_a_stack_trace(make_client, sample_library):
    c = make_client(library=sample_library, raise_server_exceptions=False)
    fid = sample_ids(c)["calm"]
    data_dir = c.app.state.homewind.settings.data_dir
    (data_dir / "flights" / f"{fid}.npz").write_bytes(b"PK\x03\x04 this cache file is damaged")
    r = c.get(f"/api/flights/{fid}/series")
    e = err(r, 500, "internal_error")
    assert "Traceback" not in r.text and "File \"" not in r.text and ".py" not in r.text
    assert "server log" in e["message"]


def test_cors_only_for_configured_origins(make_client):
    c = make_client(cors_origins=["http://dash.example"])
    r = c.options(
        "/api/flights", headers={"Origin": "http://dash.example", "Access-Control-Request-Method": "POST"}
    )
    assert r.headers.get("access-control-allow-origin") == "http://dash.example"
    r = c.get("/api/health", headers={"Origin": "http://evil.example"})
    assert "access-control-allow-origin" not in r.headers


def test_content_is_sniffed_not_the_file_name(lib_client):
    # a CSV named .txt is still read as the Airdata CSV it is ...
    r = lib_client.post("/api/flights", files={"log": ("notes.txt", sample_file("calm"))})
    assert r.status_code == 201 and r.json()["flight"]["dialect"] == "airdata"
    lib_client.delete(f"/api/flights/{r.json()['flight']['id']}")
    # ... and a raw binary record named .csv is still refused as one
    raw = (SAMPLES / "bad" / "raw-record.txt").read_bytes()
    e = err(lib_client.post("/api/flights", files={"log": ("flight.csv", raw)}), 400, "raw_flight_record")
    assert e["file"] == "flight.csv" and "export a CSV" in e["message"]


def test_bare_anemometer_lines_with_rate_and_start_time(lib_client):
    """The upload form can place clock-less TriSonica lines (rate + start), and a bad start is a 422."""
    lines = sample_file("gusty", "anemometer").decode().splitlines()
    start = lines[0].split(" ", 1)[0]
    bare = ("\n".join(line.split(" ", 1)[1] for line in lines) + "\n").encode()
    files = {"log": ("gusty.csv", sample_file("gusty")), "anemometer": ("bare.txt", bare)}
    r = lib_client.post("/api/flights", files=files, data={"anemometer_rate_hz": "5", "anemometer_start_utc": start})
    assert r.status_code == 201, r.text
    air = r.json()["summary"]["airflow"]
    assert air["samples_valid"] == len(lines)
    assert abs(air["lag_s"]) < 0.2  # the same placement as the stamped log (lag 0.12 s, samples/README)
    r = lib_client.post("/api/flights", files=files, data={"anemometer_rate_hz": "5", "anemometer_start_utc": "noon"})
    assert err(r, 422, "invalid_request")["field"] == "anemometer_start_utc"
    r = lib_client.post("/api/flights", files=files)
    e = err(r, 400, "parse_error")
    assert e["file"] == "bare.txt" and e["line"] == 1 and "anemometer_rate_hz" in e["message"]


def test_a_five_line_anemometer_log_is_a_422_not_a_crash(lib_client):
    """The new-user trial's 500: a log of a few lines (its first five here) is refused by name."""
    five = b"".join(sample_file("steady", "anemometer").splitlines(keepends=True)[:5])
    r = lib_client.post("/api/flights", files={"log": ("steady.csv", sample_file("steady")),
                                               "anemometer": ("five.txt", five)})
    body = err(r, 422, "invalid_request")
    assert body["field"] == "anemometer" and "5 valid anemometer sample(s)" in body["message"]
    assert lib_client.get("/api/health").status_code == 200


@pytest.mark.parametrize(("method", "path", "allow"), [
    ("PUT", "/api/flights", "GET, POST"),
    ("PATCH", "/api/flights/{id}", "DELETE, GET"),
    ("DELETE", "/api/health", "GET"),
    ("HEAD", "/api/health", "GET"),
])
def test_a_405_lists_every_method_of_the_path(lib_client, method, path, allow):
    """The REST trial: PUT /api/flights said Allow: POST although GET exists too (the first route tried)."""
    fid = sample_ids(lib_client)["calm"]
    r = lib_client.request(method, path.replace("{id}", fid))
    assert r.status_code == 405 and r.headers["allow"] == allow


@pytest.mark.parametrize("bad", [{"draws": "5"}, {"draws": True}, {"seed": "1"}, {"alpha": "0.9"}, {"methods": "flow"}])
def test_a_value_of_another_json_type_is_refused_as_the_schema_says(lib_client, bad):
    """The REST trial: "5" and true were taken as draws (pydantic's lax mode) where the schema says integer."""
    fid = sample_ids(lib_client)["calm"]
    e = err(lib_client.post(f"/api/flights/{fid}/rescue", json={**bad, "preset": "paper"}), 422, "invalid_request")
    assert e["field"] == next(iter(bad))
