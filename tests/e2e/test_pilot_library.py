"""Issue 12, items 3–5: a library you can recognise, units for people, the small things.

* each row: date and local time (or "time unknown"), aircraft, duration, max distance, anemometer
  yes/no, airflow source; the columns sort, a text box filters;
* a file already in the library is not added again: the page says so and links to the stored flight;
* the anemometer choice can be cleared after a refused upload;
* metric / imperial for everything shown, kept in the URL, round trip;
* the flight header's plain-words verdict.
"""

from __future__ import annotations

import re
from urllib.parse import parse_qs, urlsplit

import pytest

from tests.api.conftest import sample_variant
from tests.conftest import SAMPLES
from tests.e2e.helpers import open_flight, wait_idle, wait_ready

pytestmark = pytest.mark.e2e

FT = 0.3048
QUERY = "preset=paper&methods=replay,wpm,triangle&draws=5&seed=4"


def _variant(sample: str) -> bytes:
    """A sample's log with CRLF line ends: the same flight, other bytes (no other test uploads these)."""
    return sample_variant(sample)


def _uploads(server) -> dict[str, dict]:
    """Three flights of our own: two logs without their anemometer, one stored without its location."""
    out = {}
    for name, sample, fields in (("alpha calm.csv", "calm", None), ("bravo gusty.csv", "gusty", None),
                                 ("charlie hidden.csv", "survey", {"strip_location": "true"})):
        status, body = server.upload(SAMPLES / sample / "flight.csv", name=name, fields=fields, payload=_variant(sample))
        assert status in (200, 201), body   # 200: an earlier test of this file stored it in this session
        out[name] = body["flight"]
    return out


def _rows(pg) -> list[str]:
    return pg.locator("#flights-table tbody tr td:first-child").all_inner_texts()


def test_rows_show_when_what_and_how_far_and_sort_and_filter(page):
    server = page.server
    mine = _uploads(server)
    page.goto(server.base + "/#/library")
    wait_ready(page, "library")
    alpha = page.locator(f"#flights tr[data-flight-id='{mine['alpha calm.csv']['id']}']")
    assert re.fullmatch(r"\w{3}, \d{1,2} \w{3} \d{4}, \d{2}:\d{2} \(Europe/Paris\)", alpha.locator("[data-col=when]").inner_text())
    assert alpha.locator("[data-col=anemometer]").inner_text() == "no"
    assert alpha.locator("[data-col=distance]").inner_text().endswith(" m")
    hidden = page.locator(f"#flights tr[data-flight-id='{mine['charlie hidden.csv']['id']}']")
    assert hidden.locator("[data-col=when]").inner_text() == "time unknown"   # strip_location keeps no clock

    # filter: every word must match something the row shows
    page.fill("#flight-filter", "bravo")
    assert _rows(page) == ["bravo gusty.csv"]
    page.fill("#flight-filter", "unknown")
    assert "charlie hidden.csv" in _rows(page) and "alpha calm.csv" not in _rows(page)
    page.fill("#flight-filter", "no such flight")
    assert _rows(page) == [] and "No flight matches" in page.locator("#no-match").inner_text()
    page.fill("#flight-filter", ".csv")

    # sort by max distance, both ways, against the API's figures
    page.click("button[data-sort=distance]")
    order = page.locator("#flights-table tbody tr [data-col=distance]").evaluate_all(
        "cells => cells.map(c => c.dataset.value === '' ? null : Number(c.dataset.value))")
    known = [v for v in order if v is not None]
    assert known == sorted(known, reverse=True) and len(known) >= 3
    assert page.locator("th:has(button[data-sort=distance])").get_attribute("aria-sort") == "descending"
    page.click("button[data-sort=distance]")
    order = page.locator("#flights-table tbody tr [data-col=distance]").evaluate_all(
        "cells => cells.map(c => c.dataset.value === '' ? null : Number(c.dataset.value))")
    known = [v for v in order if v is not None]
    assert known == sorted(known)
    page.click("button[data-sort=name]")
    names = _rows(page)
    assert names == sorted(names, key=str.lower)

    # the sort and the filter live in the URL: a reload, a copied link and Back restore them
    page.click("button[data-sort=distance]")
    page.click("button[data-sort=distance]")   # ascending
    page.fill("#flight-filter", "a")
    # the page's own location (page.url follows history.replaceState a moment later)
    params = parse_qs(urlsplit(page.evaluate("location.hash").replace("#/library", "")).query)
    assert params["sort"] == ["distance"] and params["dir"] == ["asc"] and params["q"] == ["a"]
    shown = _rows(page)
    page.reload()
    wait_ready(page, "library")
    assert page.locator("#flight-filter").input_value() == "a" and _rows(page) == shown
    assert page.locator("th:has(button[data-sort=distance])").get_attribute("aria-sort") == "ascending"
    page.click(f"#flights tr[data-flight-id='{mine['alpha calm.csv']['id']}'] [data-col=name] a")
    wait_ready(page, "flight")
    page.go_back()
    wait_ready(page, "library")
    assert _rows(page) == shown and "q=a" in page.evaluate("location.hash")


def test_a_file_already_in_the_library_links_to_it(page, tmp_path):
    server = page.server
    mine = _uploads(server)
    before = len(server.flights())
    page.goto(server.base + "/#/library")
    wait_ready(page, "library")
    again = tmp_path / "gusty again.csv"
    again.write_bytes(_variant("gusty"))
    page.set_input_files("#log-file", str(again))
    page.click("#upload-button")
    note = page.locator("#duplicate-note")
    note.wait_for()
    assert "Already in the library" in note.inner_text() and "bravo gusty.csv" in note.inner_text()
    assert len(server.flights()) == before   # no copy
    assert page.url.endswith("#/library")
    page.click("#duplicate-link")
    page.wait_for_url(f"**/#/flight/{mine['bravo gusty.csv']['id']}**")
    wait_ready(page, "flight")


def test_the_anemometer_choice_can_be_cleared_after_a_refused_upload(page, tmp_path):
    server = page.server
    _uploads(server)
    page.watch.allow_console("status of 400")
    page.goto(server.base + "/#/library")
    wait_ready(page, "library")
    log = tmp_path / "calm again.csv"
    log.write_bytes(_variant("calm"))
    page.set_input_files("#log-file", str(log))
    page.set_input_files("#anemometer-file", str(SAMPLES / "bad" / "non-numeric.csv"))
    page.click("#upload-button")
    page.locator("#upload-error [data-testid=error-message]").wait_for()
    page.click("#anemometer-file-clear")
    assert page.locator("[data-testid=anemometer-file-name]").inner_text() == "No file chosen"
    assert page.locator("#upload-error [data-testid=error-message]").count() == 0   # the refusal is stale
    assert page.locator("#anemometer-file-clear").is_hidden()
    page.click("#upload-button")   # the log alone: stored already, as "alpha calm.csv"
    page.locator("#duplicate-note").wait_for()
    assert "alpha calm.csv" in page.locator("#duplicate-note").inner_text()


def _medians(pg) -> dict[str, float]:
    cells = pg.locator("#results-table tbody tr[data-method]").evaluate_all(
        "rows => rows.map(r => [r.dataset.method, r.children[1].innerText])")
    return {m: float(v) for m, v in cells if v not in ("—", "infeasible")}


def test_units_switch_round_trip(page):
    server = page.server
    fid = server.sample("gusty")["id"]
    open_flight(page, fid, QUERY)
    metric = _medians(page)
    assert page.locator("#results-table th").nth(1).inner_text() == "Median [m]"
    page.select_option("#units", "imperial")
    wait_ready(page, "flight")
    wait_idle(page)
    assert "units=imperial" in page.url
    assert page.locator("#results-table th").nth(1).inner_text() == "Median [ft]"
    imperial = _medians(page)
    for m, v in metric.items():
        assert imperial[m] == pytest.approx(v / FT, abs=0.06 / FT + 0.05), m
    assert page.evaluate("document.getElementById('route2d').layout.xaxis.title.text") == "east [ft]"
    assert page.evaluate("document.getElementById('timeseries').layout.yaxis.title.text") == "ground velocity [mph]"
    assert page.locator("[data-testid=card-distance] .value").inner_text().endswith(("ft", "mi"))
    assert "ft" in page.locator("#verdict").inner_text()
    # the choice survives a change of view (links inside the app carry no units=)
    page.click("a[href='#/library']")
    wait_ready(page, "library")
    assert "units=imperial" in page.url
    page.goto(f"{server.base}/#/flight/{fid}?{QUERY}&units=imperial")
    wait_ready(page, "flight")
    wait_idle(page)
    assert _medians(page) == imperial   # a copied link gives the same figures
    page.select_option("#units", "metric")
    wait_ready(page, "flight")
    wait_idle(page)
    assert "units=metric" in page.url
    assert _medians(page) == metric
    assert page.locator("#results-table th").nth(1).inner_text() == "Median [m]"


def test_the_header_says_the_verdict_in_plain_words(page):
    server = page.server
    open_flight(page, server.sample("steady")["id"], "preset=physical&methods=replay,triangle&draws=5&seed=1")
    plain = page.locator("#verdict-plain").inner_text()
    assert plain.startswith("Losing GNSS ") and " from home, the drone would most likely come back to within about " in plain
    assert "crabbing into the wind" in plain or "backwards" in plain   # the method in words, not its id
    assert page.locator("#verdict").inner_text().startswith("If GNSS had been jammed")   # today's line stays
