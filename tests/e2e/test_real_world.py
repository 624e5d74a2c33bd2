"""Issue 10 in Chromium: the re-read offer, the JSON mapping field, raw records, Evaluate's checks.

A server of its own (no samples, a fresh library): these tests add flights that the checks
reject, which must not leak into the shared server's evaluations.
"""

from __future__ import annotations

import pytest

from tests.conftest import TEST_DATA
from tests.e2e.conftest import running_server
from tests.e2e.helpers import (
    check_page,
    open_page,
    shown_flight_id,
    upload_in_library,
    upload_refused,
    wait_ready,
)

pytestmark = pytest.mark.e2e

RW = TEST_DATA / "realworld"
MERGED = TEST_DATA / "dji" / "merged_m600p_layout.csv"
# the merged fixture's layout as a custom JSON mapping (what the nmt-m600p preset says, typed by hand)
MERGED_MAPPING = ('{"time": "Seconds", "v_north": "Vx", "v_east": "Vy", "v_up": "Vz", "yaw": "Yaw", '
                  '"lat": "Lat", "lon": "Lon", "airflow_right": "Um", "airflow_forward": "Vm"}')


@pytest.fixture(scope="module")
def rw_server(tmp_path_factory):
    with running_server(tmp_path_factory.mktemp("homewind-real-world"), "--no-samples") as srv:
        yield srv


@pytest.fixture()
def rw_page(browser, rw_server, request):
    pg = open_page(browser, rw_server)
    yield pg
    check_page(pg, request.node.name)


def _delete_all(server) -> None:
    for row in server.flights():
        server.json("DELETE", f"/api/flights/{row['id']}")


def _swapped_litchi(tmp_path):
    header, *rows = (RW / "litchi_imperial.csv").read_text().splitlines()
    header = header.replace("velocityX(mph)", "TMP").replace("velocityY(mph)", "velocityX(mph)").replace(
        "TMP", "velocityY(mph)")
    path = tmp_path / "litchi_swapped.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def test_reread_with_north_east_swapped_is_one_click(rw_page, tmp_path):
    page, server = rw_page, rw_page.server
    _delete_all(server)
    upload_in_library(page, _swapped_litchi(tmp_path))
    offer = page.locator("#reread-offer")
    offer.wait_for()
    assert "axis check" in offer.inner_text() and "x/y swapped" in offer.inner_text()
    assert page.locator("#reread-button").inner_text() == "Re-read with north/east swapped"
    page.click("#reread-button")
    page.wait_for_url("**/#/flight/**")
    wait_ready(page, "flight")
    rows = server.flights()
    assert len(rows) == 1 and rows[0]["dialect"] == "litchi"  # the as-logged twin is gone
    summary = server.json("GET", f"/api/flights/{rows[0]['id']}")[1]["summary"]
    assert summary["checks"]["axis"]["best"] == "as logged" and summary["checks"]["reread"] is None
    assert any("re-read as asked" in w for w in summary["flight"]["warnings"])


def test_open_as_logged_keeps_the_log_as_it_came(rw_page, tmp_path):
    page, server = rw_page, rw_page.server
    _delete_all(server)
    upload_in_library(page, _swapped_litchi(tmp_path))
    page.locator("#reread-offer").wait_for()
    page.click("#open-as-logged")
    page.wait_for_url("**/#/flight/**")
    wait_ready(page, "flight")
    rows = server.flights()
    assert len(rows) == 1
    assert server.json("GET", f"/api/flights/{rows[0]['id']}")[1]["summary"]["checks"]["verdict"] == "reject"


def test_custom_json_mapping_field(rw_page):
    page, server = rw_page, rw_page.server
    page.goto(server.base + "/#/library")
    wait_ready(page, "library")
    assert page.locator("#mapping-json-box").is_hidden()
    page.select_option("#mapping", "custom")
    assert page.locator("#mapping-json").is_visible()
    page.set_input_files("#log-file", str(MERGED))
    page.fill("#mapping-json", '{"time": "Seconds",')
    page.click("#upload-button")
    error = page.locator("#mapping-json-error")
    error.wait_for()
    assert "not valid JSON" in error.inner_text()
    assert page.locator("#mapping-json").get_attribute("aria-invalid") == "true"
    page.fill("#mapping-json", MERGED_MAPPING)
    # the fixture is 0.4 s long: the flight page's rescue is refused (422) and says so; not this test's matter
    page.watch.allow_console("status of 422")
    page.click("#upload-button")
    page.wait_for_url("**/#/flight/**")
    wait_ready(page, "flight")
    flight_id = shown_flight_id(page)
    row = server.json("GET", f"/api/flights/{flight_id}")[1]["flight"]
    assert row["dialect"] == "mapped" and row["has_airflow"] is True


def test_raw_record_opens_and_a_broken_one_names_its_byte(rw_page, tmp_path):
    page, server = rw_page, rw_page.server
    upload_in_library(page, RW / "raw_v8.txt")
    page.wait_for_url("**/#/flight/**")
    wait_ready(page, "flight")
    flight_id = shown_flight_id(page)
    summary = server.json("GET", f"/api/flights/{flight_id}")[1]["summary"]
    assert summary["flight"]["dialect"] == "dji-txt" and summary["flight"]["record_version"] == 8

    broken = tmp_path / "DJIFlightRecord_broken.txt"
    data = bytearray((RW / "raw_v8.txt").read_bytes())
    data[:8] = (50).to_bytes(8, "little")
    broken.write_bytes(bytes(data))
    status, body = server.upload(broken)
    assert status == 400
    message = upload_refused(page, broken)
    assert message.inner_text() == body["error"]["message"]
    assert page.locator("#upload-error [data-testid=error-offset]").inner_text() == "byte offset 0"


def test_evaluate_marks_warnings_and_leaves_rejected_flights_out(rw_page):
    page, server = rw_page, rw_page.server
    _delete_all(server)
    ids = {}
    for name in ("litchi_imperial.csv", "djiparsetxt.csv", "shifted_latitude.csv"):
        status, body = server.upload(RW / name)
        assert status == 201, body
        ids[name] = body["flight"]["id"]
    flights = ",".join(ids.values())
    page.goto(f"{server.base}/#/evaluate?flights={flights}&methods=replay,triangle&preset=paper&draws=2&seed=1")
    wait_ready(page, "evaluate")
    rejected = page.locator("#eval-flights [data-testid=eval-rejected]")
    assert rejected.count() == 1
    assert "scale check" in rejected.get_attribute("title")
    assert page.locator(f"label[for=ef-{ids['shifted_latitude.csv']}] [data-testid=eval-rejected]").count() == 1
    warned = page.locator(f"label[for=ef-{ids['djiparsetxt.csv']}] [data-testid=eval-warned]")
    assert warned.count() == 1 and "more fields than" in warned.get_attribute("title")

    page.click("#eval-run")
    page.locator("#pooled-table").wait_for()
    left_out = page.locator("#eval-left-out")
    assert "shifted_latitude.csv" in left_out.inner_text() and "scale check" in left_out.inner_text()
    assert page.locator(".flight-result").count() == 2

    page.check("#eval-include-rejected")
    assert "include_rejected=1" in page.url
    page.click("#eval-run")
    page.wait_for_function("() => document.querySelectorAll('.flight-result').length === 3")
    assert page.locator("#eval-left-out").count() == 0
