"""Library view in Chromium: upload a real third-party log, refuse a bad one verbatim."""

from __future__ import annotations

import json

import pytest

from tests.conftest import SAMPLES
from tests.e2e.helpers import (
    check_page,
    open_page,
    open_uploaded,
    shown_flight_id,
    upload_and_open,
    upload_refused,
    wait_idle,
    wait_ready,
)

pytestmark = pytest.mark.e2e

# A real Phantom 4 Pro log (TXTlogToCSV dialect, metric, 2 437 rows): big enough to be real,
# small enough (130 m path) to keep the seven-method rescue quick.
REAL_LOG = "dji-txtlog2csv-p4p/test_drone_log.csv"


def _routes(server, flight_id: str, request: dict) -> int:
    """How many methods of this request come back with a route (asked of the API directly)."""
    status, result = server.json("POST", f"/api/flights/{flight_id}/rescue", request)
    assert status == 200, result
    return sum(1 for r in result["results"] if r.get("route") and r["route"]["north"])


def test_upload_real_log_renders_2d_and_3d_routes(page, realdata):
    server = page.server
    page.goto(server.base + "/#/library")
    wait_ready(page, "library")
    page.set_input_files("#log-file", str(realdata / REAL_LOG))
    page.click("#upload-button")
    open_uploaded(page)   # test_attitude_wind may have stored this log already: then the page links to it
    wait_ready(page, "flight")
    wait_idle(page)
    assert page.locator("#flight-name").inner_text() == "test_drone_log.csv"

    flight_id = shown_flight_id(page)
    row = server.json("GET", f"/api/flights/{flight_id}")[1]["flight"]
    request = json.loads(page.locator("#rescue-status").get_attribute("data-request"))
    n = _routes(server, flight_id, request)
    assert n >= 1, "no method produced a route on a real log"
    gnss = 1 if row["has_gnss"] else 0
    # 2D: GNSS? + dead reckoning + home + loss point + (route + landing) per method
    traces_2d = page.evaluate("document.getElementById('route2d').data.map(t => t.name)")
    assert len(traces_2d) == gnss + 3 + 2 * n, traces_2d
    assert "Dead-reckoned track" in traces_2d
    assert ("GNSS track (truth)" in traces_2d) == bool(gnss)
    # 3D (drawn when its tab is opened): dead reckoning + home + loss point + a route per method
    page.click("#tab-3d")
    page.wait_for_selector("#route3d[data-rendered=true]")
    assert "route=3d" in page.url
    traces_3d = page.evaluate("document.getElementById('route3d').data.length")
    assert traces_3d == 3 + n
    assert page.locator("#route3d .gl-container canvas, #route3d canvas").count() >= 1
    # one table row per requested method, and the summary cards filled from the server
    assert page.locator("#results-table tbody tr[data-method]").count() == len(request["methods"])
    assert "m" in page.locator("[data-testid=card-path] .value").inner_text()


def test_bad_file_shows_the_server_message_and_page_stays_usable(page):
    server = page.server
    bad = SAMPLES / "bad" / "non-numeric.csv"
    status, body = server.upload(bad)   # what the server says about this file, asked directly
    assert status == 400, body
    expected = body["error"]
    message = upload_refused(page, bad)
    assert message.inner_text() == expected["message"]   # verbatim
    # a file refused at a line and column: the title says so
    assert page.locator("#upload-error .note.error > strong").inner_text() == "This file could not be read"
    where = page.locator("#upload-error [data-testid=error-where]").inner_text()
    assert f"line {expected['line']}" in where
    assert expected["column"] in where
    assert page.url.endswith("#/library")

    # still usable: the same form takes a good file and opens its flight
    page.set_input_files("#log-file", str(SAMPLES / "calm" / "flight.csv"))
    page.click("#upload-button")
    page.wait_for_url("**/#/flight/**")
    wait_ready(page, "flight")
    assert page.locator("#upload-error").count() == 0


def test_raw_dji_record_is_refused_with_export_advice(page, realdata):
    server = page.server
    raw = realdata / "airdata-robbrennan" / "mini-2-DJIFlightRecord_2021-09-05_19-23-47.txt"
    status, body = server.upload(raw)
    assert status == 400, body
    message = upload_refused(page, raw)
    assert message.inner_text() == body["error"]["message"]
    assert "CSV" in message.inner_text()
    # the progress bar reached the end before the server answered
    assert page.locator("#upload-progress").evaluate("p => p.value") == 1


def test_delete_a_flight_from_the_list(page):
    server = page.server
    status, body = server.upload(SAMPLES / "steady" / "flight.csv", name="to-delete.csv")
    assert status == 201, body
    fid = body["flight"]["id"]
    page.goto(server.base + "/#/library")
    wait_ready(page, "library")
    row = page.locator(f"#flights tr[data-flight-id='{fid}']")
    assert row.locator("td").first.inner_text() == "to-delete.csv"
    row.get_by_role("button").click()        # first click arms it, so a slip deletes nothing
    assert row.get_by_role("button").inner_text() == "Really delete?"
    row.get_by_role("button").click()
    page.locator(f"#flights tr[data-flight-id='{fid}']").wait_for(state="detached")
    assert fid not in [r["id"] for r in server.flights()]


def test_token_server_asks_for_the_token(browser, token_server):
    pg = open_page(browser, token_server)
    try:
        pg.watch.allow_console("status of 401")
        pg.goto(token_server.base + "/#/library")
        wait_ready(pg, "library")
        pg.locator("#token-bar").wait_for()
        good = SAMPLES / "calm" / "flight.csv"
        pg.set_input_files("#log-file", str(good))
        pg.click("#upload-button")
        message = pg.locator("#upload-error [data-testid=error-message]")
        message.wait_for()
        assert "Bearer" in message.inner_text()      # the server's own words
        pg.fill("#api-token", token_server.token)
        pg.click("#token-bar button")
        wait_ready(pg, "library")
        pg.set_input_files("#log-file", str(good))
        pg.click("#upload-button")
        pg.wait_for_url("**/#/flight/**")
        wait_ready(pg, "flight")
        assert pg.locator("#results-table").count() == 1   # the rescue POST carried the token too
    finally:
        check_page(pg, "token-server")


def test_drop_a_file_on_the_drop_zone(page):
    server = page.server
    text = (SAMPLES / "steady" / "flight.csv").read_text(encoding="utf-8")
    page.goto(server.base + "/#/library")
    wait_ready(page, "library")
    page.evaluate(
        """(text) => {
             const dt = new DataTransfer();
             dt.items.add(new File([text], "dropped.csv", { type: "text/csv" }));
             const zone = document.querySelector("#log-file").closest(".dropzone");
             zone.dispatchEvent(new DragEvent("dragover", { dataTransfer: dt, bubbles: true, cancelable: true }));
             zone.dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true, cancelable: true }));
           }""",
        text,
    )
    assert page.locator("[data-testid=log-file-name]").inner_text().startswith("dropped.csv")
    page.click("#upload-button")
    page.wait_for_url("**/#/flight/**")
    wait_ready(page, "flight")
    assert page.locator("#flight-name").inner_text() == "dropped.csv"


def test_airflow_choice_reaches_the_server_and_its_refusal_points_at_it(page, realdata):
    """The upload form's Airflow menu: the wind from the attitude for a CMU flight that carries an anemometer."""
    server = page.server
    page.goto(server.base + "/#/library")
    wait_ready(page, "library")
    # a TriSonica file cannot be set aside: the refusal names the menu
    page.watch.allow_console("status of 422")
    page.set_input_files("#log-file", str(SAMPLES / "steady" / "flight.csv"))
    page.set_input_files("#anemometer-file", str(SAMPLES / "steady" / "anemometer.txt"))
    page.select_option("#airflow", "none")
    page.click("#upload-button")
    page.wait_for_selector("#upload-error [data-testid=error-message]")
    assert "airflow" in page.locator("#upload-error").inner_text()
    assert page.locator("#airflow").get_attribute("aria-invalid") == "true"
    # refused for the setting, not the file: the title names the setting, the message stays the server's
    assert page.locator("#upload-error .note.error > strong").inner_text() == "This setting was refused: Airflow"
    assert page.locator("#upload-error [data-testid=error-message]").inner_text().startswith(
        "airflow: airflow=none does not use an anemometer log")
    page.click("#anemometer-file-clear")
    page.set_input_files("#log-file", str(realdata / "cmu-m100-energy" / "flight_16.csv"))
    page.select_option("#mapping", "cmu-m100")
    page.select_option("#airflow", "attitude")
    assert page.locator("#airflow").get_attribute("aria-invalid") is None   # a new choice clears the mark
    assert upload_and_open(page)["airflow_source"] == "attitude"


def test_refused_options_are_titled_by_the_setting_not_the_file(page, tmp_path):
    """A 422 about the form's settings (a clock that puts the anemometer log nowhere near the
    flight, an anemometer log given with a merged log that already carries airflow) is not
    "This file could not be read": the title names the setting, the server's message is verbatim."""
    page.goto(page.server.base + "/#/library")
    wait_ready(page, "library")
    page.watch.allow_console("status of 422")
    title = page.locator("#upload-error .note.error > strong")
    message = page.locator("#upload-error [data-testid=error-message]")

    page.set_input_files("#log-file", str(SAMPLES / "gusty" / "flight.csv"))
    page.set_input_files("#anemometer-file", str(SAMPLES / "gusty" / "anemometer.txt"))
    page.fill("#clock-offset", "90000")   # a day off: no overlap with the flight
    page.click("#upload-button")
    message.wait_for()
    assert title.inner_text() == "This setting was refused: Anemometer clock offset [s]"
    assert message.inner_text().startswith("clock_offset_s: the anemometer log does not overlap the flight")
    assert page.locator("#upload-error [data-testid=error-where]").count() == 0   # no file, line or column

    # a merged log that carries its own airflow, plus an anemometer log
    merged = tmp_path / "merged-airflow.csv"
    merged.write_text("Seconds,Vx,Vy,Vz,Yaw,U,V\n" + "".join(
        f"{0.2 * i:.1f},1.0,0.5,0.0,10,0.3,1.1\n" for i in range(200)))
    page.set_input_files("#log-file", str(merged))
    page.select_option("#mapping", "custom")
    page.fill("#mapping-json", json.dumps({"time": "Seconds", "v_north": "Vx", "v_east": "Vy", "v_up": "Vz",
                                           "yaw": "Yaw", "airflow_right": "U", "airflow_forward": "V"}))
    page.fill("#clock-offset", "0")
    page.click("#upload-button")
    page.locator("#upload-error [data-testid=error-message]:has-text('already carries airflow')").wait_for()
    assert title.inner_text() == "This setting was refused: Anemometer log"
    assert message.inner_text() == ("anemometer: merged-airflow.csv already carries airflow (a merged log); "
                                    "give no separate anemometer log")


def test_flights_table_fits_its_panel_at_1400_px(browser, server):
    """A long file name and a long zone name used to push the table past its panel at a 1400 px
    window (the Log column cut off behind a scroll bar): the name and the date wrap instead."""
    name = "DJIFlightRecord_2024-05-14_[11-30-12]_Mavic-3-Enterprise_north-field-survey.csv"
    payload = (SAMPLES / "gusty" / "flight.csv").read_bytes() + b"\n"   # not the sample's bytes
    status, body = server.upload(SAMPLES / "gusty" / "flight.csv", name=name, payload=payload)
    assert status in (200, 201), body
    pg = open_page(browser, server, viewport=(1400, 900))
    try:
        pg.goto(server.base + "/#/library")
        wait_ready(pg, "library")
        pg.locator("#flights-table").wait_for()
        box = pg.evaluate("""() => {
            const wrap = document.querySelector('#flights .table-wrap');
            const panel = document.getElementById('flights').getBoundingClientRect();
            const log = document.querySelector('#flights-table button[data-sort=dialect]').getBoundingClientRect();
            const cells = [...document.querySelectorAll('#flights-table tbody tr:first-child td')];
            return { scroll: wrap.scrollWidth, client: wrap.clientWidth, panelRight: panel.right, logRight: log.right,
                     lastRight: Math.max(...cells.map((c) => c.getBoundingClientRect().right)) };
        }""")
        assert box["scroll"] <= box["client"], box          # nothing to scroll to
        assert box["logRight"] <= box["panelRight"], box    # the Log column inside the panel
        assert box["lastRight"] <= box["panelRight"], box   # and the Delete column too
        assert pg.locator(f"#flights-table a:text-is('{name}')").count() == 1
    finally:
        check_page(pg, "library-table-1400")


def test_a_local_clock_gets_its_zone_from_the_form(page, realdata):
    """TXTlogToCSV logs local time without a zone: the form's zone field reaches the server (the row then
    has a UTC start), and an impossible zone is refused under that field's name."""
    server = page.server
    page.goto(server.base + "/#/library")
    wait_ready(page, "library")
    page.watch.allow_console("status of 422")
    log = realdata / "dji-txtlog2csv-p4p" / "test_drone_log.csv"
    page.set_input_files("#log-file", str(log))
    page.fill("#utc-offset", "15")
    page.click("#upload-button")
    page.locator("#upload-error [data-testid=error-message]").wait_for()
    assert page.locator("#upload-error .note.error > strong").inner_text() == \
        "This setting was refused: Flight log's clock zone [h from UTC]"
    assert page.locator("#utc-offset").get_attribute("aria-invalid") == "true"
    page.fill("#utc-offset", "-7")
    assert page.locator("#utc-offset").get_attribute("aria-invalid") is None   # a new value clears the mark
    assert upload_and_open(page)["start_utc"].startswith("2018-07-04T16:19:31")
