"""Issue 12 over HTTP: the library rows a pilot recognises, the duplicate rule, the base-map settings.

* A row carries the log's UTC start, the home point's time zone (offline lookup) and the local start
  time, the aircraft, the airflow source, the max distance and the home point; a flight stored with
  ``strip_location`` has none of the where/when.
* Uploading files the library already holds, read the same way, stores nothing: 200 with the stored
  flight, ``duplicate: true`` and its ``Location``. Another reading (mapping, anemometer options,
  ``strip_location``) is a new flight; another name is not.
* An old data dir (rows without the new metadata) is migrated at open.
* ``HOMEWIND_TILE_URL`` reaches the page through ``GET /api/config`` and admits the tile server's
  origin, and only it, into the dashboard's policy.
"""

from __future__ import annotations

import json
import math
import sqlite3
from datetime import datetime

import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError

from homewind.api.app import create_app
from homewind.api.security import dashboard_csp
from homewind.api.settings import Settings
from tests.api.conftest import sample_file, sample_ids

TILES = "http://127.0.0.1:8123/{z}/{x}/{y}.png"


def test_rows_say_when_and_where(lib_client):
    rows = {r["name"]: r for r in lib_client.get("/api/flights").json()["flights"]}
    steady = rows["steady"]
    assert steady["timezone"] == "Europe/Paris"   # the synthetic samples take off in France
    start = datetime.fromisoformat(steady["start_utc"])
    local = datetime.fromisoformat(steady["local_start"])
    assert local.utcoffset().total_seconds() == 7200   # May: CEST
    assert abs((local - start).total_seconds()) < 1
    assert steady["airflow_source"] == "anemometer" and steady["max_distance_m"] > 100
    home = steady["home"]
    assert home["m_per_deg_lat"] == pytest.approx(111_194, rel=1e-3)
    assert home["m_per_deg_lon"] == pytest.approx(111_320 * math.cos(math.radians(home["lat"])), rel=2e-3)


def test_the_same_files_read_the_same_way_are_a_duplicate(lib_client):
    before = lib_client.get("/api/flights").json()["flights"]
    steady = sample_ids(lib_client)["steady"]
    files = {"log": ("again.csv", sample_file("steady")), "anemometer": ("a.txt", sample_file("steady", "anemometer"))}
    r = lib_client.post("/api/flights", files=files, data={"name": "another name", "orientuv": "std"})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["duplicate"] is True and body["flight"]["id"] == steady and body["flight"]["name"] == "steady"
    assert r.headers["location"] == f"/api/flights/{steady}"
    assert set(body["summary"]) == {"flight", "forward", "airflow", "checks"}
    assert lib_client.get("/api/flights").json()["flights"] == before   # nothing added


def test_another_reading_of_the_same_files_is_a_new_flight(lib_client):
    log = sample_file("calm")
    first = lib_client.post("/api/flights", files={"log": ("calm-only.csv", log)})
    assert first.status_code == 201, first.text   # the sample has an anemometer log: not the same inputs
    again = lib_client.post("/api/flights", files={"log": ("calm-only.csv", log)})
    assert again.status_code == 200 and again.json()["flight"]["id"] == first.json()["flight"]["id"]
    stripped = lib_client.post("/api/flights", files={"log": ("calm-only.csv", log)}, data={"strip_location": "true"})
    assert stripped.status_code == 201, stripped.text
    row = stripped.json()["flight"]
    assert row["home"] is None and row["timezone"] is None and row["local_start"] is None and row["start_utc"] is None
    assert stripped.json()["duplicate"] is False   # only a 200 says true
    for fid in (first.json()["flight"]["id"], row["id"]):
        assert lib_client.delete(f"/api/flights/{fid}").status_code == 204


def test_the_airflow_option_is_a_reading_of_its_own(lib_client, realdata):
    """``airflow=attitude`` stores the wind from the attitude; the default (sent or not) is one reading."""
    log = (realdata / "cmu-m100-energy" / "flight_6.csv").read_bytes()
    files = {"log": ("flight_6.csv", log)}
    att = lib_client.post("/api/flights", files=files, data={"mapping": "cmu-m100", "airflow": "attitude"})
    assert att.status_code == 201, att.text
    assert att.json()["summary"]["airflow"]["source"] == "attitude"
    assert att.json()["flight"]["airflow_source"] == "attitude"
    auto = lib_client.post("/api/flights", files=files, data={"mapping": "cmu-m100", "airflow": "auto"})
    assert auto.status_code == 201, auto.text   # another reading of the same bytes: a new flight
    assert auto.json()["summary"]["airflow"]["source"] == "anemometer"
    again = lib_client.post("/api/flights", files=files, data={"mapping": "cmu-m100"})
    assert again.status_code == 200 and again.json()["flight"]["id"] == auto.json()["flight"]["id"]
    # the anemometer of a TriSonica file cannot be set aside: it would be uploaded for nothing
    r = lib_client.post("/api/flights", data={"airflow": "none"},
                        files={"log": ("s.csv", sample_file("steady")), "anemometer": ("a.txt", sample_file("steady", "anemometer"))})
    assert r.status_code == 422 and r.json()["error"]["field"] == "airflow"
    for fid in (att.json()["flight"]["id"], auto.json()["flight"]["id"]):
        assert lib_client.delete(f"/api/flights/{fid}").status_code == 204


def test_a_local_wall_clock_gets_its_zone_from_utc_offset_h(lib_client, realdata):
    """TXTlogToCSV logs local time without a zone: the warning asks for the offset, the upload takes it."""
    log = (realdata / "dji-txtlog2csv-p4p" / "test_drone_log.csv").read_bytes()
    plain = lib_client.post("/api/flights", files={"log": ("p4p.csv", log)})
    assert plain.status_code in (200, 201), plain.text
    assert plain.json()["flight"]["start_utc"] is None
    assert any("utc_offset_h" in w for w in plain.json()["summary"]["flight"]["warnings"])
    zoned = lib_client.post("/api/flights", files={"log": ("p4p.csv", log)}, data={"utc_offset_h": "-7"})
    assert zoned.status_code == 201, zoned.text   # another reading: its own flight
    row = zoned.json()["flight"]
    assert datetime.fromisoformat(row["start_utc"]) == datetime.fromisoformat("2018-07-04T16:19:31.403+00:00")
    assert not any("utc_offset_h" in w for w in zoned.json()["summary"]["flight"]["warnings"])
    for data, field in (({"utc_offset_h": "15"}, "utc_offset_h"), ({"utc_offset_h": "soon"}, "utc_offset_h"),
                        ({"utc_offset_h": "2", "mapping": "cmu-m100"}, "utc_offset_h")):
        r = lib_client.post("/api/flights", files={"log": ("p4p.csv", log)}, data=data)
        assert r.status_code == 422 and r.json()["error"]["field"] == field, (data, r.text)
    assert lib_client.delete(f"/api/flights/{row['id']}").status_code == 204


def test_the_upload_documents_both_answers(lib_client):
    op = lib_client.get("/openapi.json").json()["paths"]["/api/flights"]["post"]
    assert {"200", "201"} <= set(op["responses"])
    assert "duplicate" in op["description"].lower()


def test_an_old_library_is_migrated_at_open(sample_library, make_client):
    client = make_client(sample_library)
    data = client.app.state.homewind.settings.data_dir
    client.__exit__(None, None, None)
    # rows as an older Homewind wrote them: no home point, no time zone in the metadata
    with sqlite3.connect(data / "library.sqlite3") as conn:
        for fid, meta in conn.execute("SELECT id, meta FROM flights").fetchall():
            m = json.loads(meta)
            m.pop("home", None)
            m.pop("timezone", None)
            conn.execute("UPDATE flights SET meta = ? WHERE id = ?", (json.dumps(m), fid))
    with TestClient(create_app(Settings(data_dir=data, load_samples=False))) as again:
        rows = again.get("/api/flights").json()["flights"]
    assert rows and all(r["timezone"] == "Europe/Paris" and r["home"] for r in rows)


def test_config_and_policy_follow_the_tile_url(make_client):
    plain = make_client()
    assert plain.get("/api/config").json() == {"map": None}
    assert "127.0.0.1:8123" not in plain.get("/").headers["content-security-policy"]
    mapped = make_client(tile_url=TILES, tile_attribution="© test tiles")
    assert mapped.get("/api/config").json() == {
        "map": {"tile_url": TILES, "attribution": "© test tiles", "origin": "http://127.0.0.1:8123"}}
    csp = mapped.get("/").headers["content-security-policy"]
    assert "img-src 'self' data: blob: http://127.0.0.1:8123;" in csp
    assert "connect-src 'self' http://127.0.0.1:8123;" in csp
    # the report stays sealed and /docs unchanged
    assert "127.0.0.1:8123" not in mapped.get("/docs").headers["content-security-policy"]


@pytest.mark.parametrize("bad", ["ftp://x/{z}/{x}/{y}", "http://tiles.example/{z}/{x}.png", "tiles/{z}/{x}/{y}.png"])
def test_a_bad_tile_url_is_refused_at_start(bad):
    with pytest.raises(ValidationError):
        Settings(tile_url=bad)


def test_an_origin_cannot_inject_a_directive():
    with pytest.raises(ValueError):
        dashboard_csp("http://x; script-src *")
