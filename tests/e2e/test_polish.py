"""Browser tests of the fixes found by using the dashboard on real logs as a new user would.

Each test is one thing that confused or misled: a refused request leaving the previous
result's routes and landing cloud on screen, a page stuck "busy" with no method ticked, a
heat map whose red meant "best", exports that silently ignore settings, simulation notes the
CLI prints but the page hid, the route plot squeezed by its legend at phone width, a merged
CSV refused without pointing at the mapping menu, and an unusable flight in an evaluation
(now skipped, with the engine's reason on the page).
"""

from __future__ import annotations

import json
from urllib.parse import parse_qs, urlsplit

import pytest

from tests.e2e.conftest import running_server
from tests.e2e.helpers import check_page, open_flight, open_page, screen_result, wait_idle, wait_ready

pytestmark = pytest.mark.e2e

FAST = "methods=replay,wpm&draws=10&seed=3"
# The Phantom 4 Pro log has no anemometer: the simulator must say what it assumed instead.
NO_AIRFLOW_LOG = "dji-txtlog2csv-p4p/test_drone_log.csv"
# A merged research CSV: refused without a column mapping.
MERGED_LOG = "nmt-m600p-trisonica/20230419-Flight0_merge.csv"
# Two rows of a Matrice 300 log: stored, but too short to cut GNSS in.
TWO_ROW_LOG = "flightreader-m300-excerpt/DJIFlightRecord_2023-11-01_14-04-35.head_excerpt.csv"
# Smallest plotting area [px] the 2D route must keep at 390 px width: below ~250 px the
# route is a thumbnail under its own legend (it was ~150 px before the fix).
MIN_ROUTE_PLOT_PX = 250


def _trace_names(page, plot: str) -> list[str]:
    return page.evaluate(f"(document.getElementById('{plot}').data || []).map(t => t.name)")


def _invalid_ids(page) -> list[str]:
    return page.evaluate("[...document.querySelectorAll('#controls [aria-invalid=true]')].map(e => e.id)")


def test_refused_rescue_takes_the_old_result_off_the_page(page):
    server = page.server
    fid = server.sample("steady")["id"]
    page.watch.allow_console("status of 422")
    open_flight(page, fid, f"preset=physical&{FAST}")
    assert "wpm return" in _trace_names(page, "route2d")
    assert page.locator("#export-bundle").is_enabled()

    # γ low above γ high: the server refuses (422, field overrides.gamma_hi)
    page.fill("#gamma-lo", "1.5")
    page.press("#gamma-lo", "Tab")
    page.wait_for_selector("#rescue-status.failed")
    wait_idle(page)
    assert "gamma_hi" in page.locator("#results [data-testid=error-message]").inner_text()
    # nothing of the previous result may stay up as if it answered these settings
    names = _trace_names(page, "route2d")
    assert not [n for n in names if n.endswith(" return")], names
    assert page.locator("#cloud .plot-empty").count() == 1
    assert page.locator("#verdict").inner_text().startswith("No result")
    assert not page.locator("#export-bundle").is_enabled()
    # the controls at fault are outlined and named in the message
    assert set(_invalid_ids(page)) == {"gamma-lo", "gamma-hi"}
    assert "γ low" in page.locator("#error-controls").inner_text()

    page.fill("#gamma-lo", "0.8")
    page.press("#gamma-lo", "Tab")
    page.wait_for_selector("#rescue-status:not(.failed):not(.busy)")
    wait_idle(page)
    assert "wpm return" in _trace_names(page, "route2d")
    assert page.locator("#cloud[data-rendered=true]").count() == 1
    assert page.locator("#cloud .plot-empty").count() == 0
    assert _invalid_ids(page) == []
    assert page.locator("#export-bundle").is_enabled()


def test_no_method_ticked_is_not_left_busy(page):
    server = page.server
    fid = server.sample("calm")["id"]
    open_flight(page, fid, FAST)
    page.uncheck("#method-replay")
    page.uncheck("#method-wpm")
    page.wait_for_function("() => document.getElementById('rescue-status').textContent.includes('Choose at least one method')")
    assert page.locator("#rescue-status").get_attribute("data-busy") == "false"
    assert page.evaluate("document.getElementById('results').style.opacity") == "1"
    assert not [n for n in _trace_names(page, "route2d") if n.endswith(" return")]
    page.check("#method-wpm")
    page.wait_for_function("() => document.getElementById('rescue-status').textContent.startsWith('Updated')")
    assert "wpm return" in _trace_names(page, "route2d")


def _luminance(colour: str) -> float:
    """Relative brightness 0..1 of "#rrggbb" or "rgb(r, g, b)"."""
    if colour.startswith("#"):
        r, g, b = (int(colour[i:i + 2], 16) for i in (1, 3, 5))
    else:
        r, g, b = (float(x) for x in colour[colour.index("(") + 1:colour.index(")")].split(",")[:3])
    return (0.2126 * r + 0.7152 * g + 0.0722 * b) / 255


def test_heatmap_dark_red_means_large_error(page):
    server = page.server
    fid = server.sample("gusty")["id"]
    page.goto(f"{server.base}/#/flight/{fid}?preset=paper&methods=wpm&draws=4&seed=2")
    wait_ready(page, "flight")
    page.locator("#sweep-panel").scroll_into_view_if_needed()
    page.wait_for_selector("#heatmap[data-rendered=true]")
    # what plotly actually paints: the scale as resolved, after any reversal
    scale = page.evaluate("""(() => { const t = document.getElementById('heatmap')._fullData[0];
        const s = t.colorscale.map(c => c[1]); return t.reversescale ? s.reverse() : s; })()""")
    assert _luminance(scale[0]) > _luminance(scale[-1]), f"the smallest error is not the lightest colour: {scale}"
    assert "cells" in page.locator("#sweep-status").inner_text()


def test_exports_follow_every_setting_on_screen(page):
    """Issue 11: the export links carry the whole request (α/β included), not only preset, methods, t0, seed, draws."""
    server = page.server
    fid = server.sample("calm")["id"]
    open_flight(page, fid, FAST)
    page.focus("#alpha")
    page.keyboard.press("ArrowLeft")
    wait_idle(page)
    on_screen = json.loads(page.locator("#rescue-status").get_attribute("data-request"))
    for sel in ("#export-csv", "#export-report"):
        query = parse_qs(urlsplit(page.get_attribute(sel, "href")).query)
        assert json.loads(query["request"][0]) == on_screen, sel
    assert on_screen["draws"] == 10 and on_screen["alpha"] == 0.89
    assert "settings on screen" in page.locator("#export-note").inner_text()


def test_simulation_notes_of_a_log_without_airflow_are_shown(page, realdata):
    server = page.server
    status, body = server.upload(realdata / NO_AIRFLOW_LOG, name="no-airflow.csv")
    assert status in (200, 201), body   # 200: another test stored this log already (issue 12: no copy)
    fid = body["flight"]["id"]
    open_flight(page, fid, FAST)
    result = screen_result(page, fid)
    notes = result["scenario"]["notes"]
    assert notes, "expected the server to note the missing airflow"
    # the server's notes, after the lines the page writes itself (return wind, air speed)
    shown = page.locator("#scenario-notes li:not([data-testid])").all_inner_texts()
    assert shown == notes
    assert result["scenario"]["wind_source_reason"] in page.locator("[data-testid=note-wind]").inner_text()


def test_phone_width_keeps_room_for_the_route(browser, server):
    pg = open_page(browser, server, viewport=(390, 844))
    fid = server.sample("survey")["id"]
    open_flight(pg, fid, FAST)
    height = pg.evaluate("document.getElementById('route2d')._fullLayout._size.h")
    assert height >= MIN_ROUTE_PLOT_PX, f"2D route plotting area only {height} px high at 390 px width"
    assert pg.evaluate("document.documentElement.scrollWidth") <= 390
    # the settings sit below the plots on a phone: a link leads back up to the answer
    pg.locator("#to-result").scroll_into_view_if_needed()
    pg.click("#to-result")
    pg.wait_for_function("() => document.getElementById('rescue-status').getBoundingClientRect().top < 200")
    check_page(pg, "test_phone_width_keeps_room_for_the_route")


def test_merged_csv_without_mapping_points_at_the_mapping_menu(page, realdata):
    page.watch.allow_console("status of 400")
    page.goto(page.server.base + "/#/library")
    wait_ready(page, "library")
    page.set_input_files("#log-file", str(realdata / MERGED_LOG))
    page.click("#upload-button")
    page.locator("#upload-error [data-testid=error-message]").wait_for()
    assert "mapping" in page.locator("#upload-error [data-testid=error-message]").inner_text()
    assert page.get_attribute("#mapping", "aria-invalid") == "true"
    assert page.locator("#mapping-hint").is_visible()
    # choosing the preset takes the stale refusal away, and the upload then works
    page.select_option("#mapping", "nmt-m600p")
    assert page.locator("#upload-error .note").count() == 0
    assert page.get_attribute("#mapping", "aria-invalid") is None
    page.click("#upload-button")
    page.wait_for_url("**/#/flight/**")
    wait_ready(page, "flight")
    assert page.locator("#flight-name").inner_text() == "20230419-Flight0_merge.csv"


def test_evaluation_skips_an_unusable_flight_and_says_why(browser, tmp_path, realdata):
    # own library: the two-row flight must not reach the shared server's evaluate tests
    with running_server(tmp_path, "--no-samples") as srv:
        for rel in (NO_AIRFLOW_LOG, TWO_ROW_LOG):
            status, body = srv.upload(realdata / rel)
            assert status == 201, body
        pg = open_page(browser, srv)
        pg.goto(srv.base + "/#/evaluate?methods=replay,bearing&draws=2")
        wait_ready(pg, "evaluate")
        pg.click("#eval-run")
        pg.wait_for_selector("#pooled-table")
        # the usable flight is scored, the two-row one is skipped with the engine's reason
        assert pg.locator("#pooled-table tbody tr").count() == 2
        skipped = pg.locator("[data-testid=eval-skipped]")
        assert skipped.count() == 1
        assert "never more than 0.0 m from its takeoff point" in skipped.inner_text()
        check_page(pg, "test_evaluation_skips_an_unusable_flight_and_says_why")


def test_anemometer_lines_without_timestamps_can_be_given_a_rate(page, tmp_path):
    from tests.conftest import SAMPLES

    # the bundled gusty sample's anemometer log with its logger timestamps cut off: bare
    # TriSonica lines, as a sensor writes them to a serial logger without a clock
    src = SAMPLES / "gusty"
    bare = tmp_path / "bare-lines.txt"
    bare.write_text("".join(line.split(" ", 1)[1] for line in (src / "anemometer.txt").read_text().splitlines(True)))
    log = tmp_path / "gusty-bare.csv"
    log.write_bytes((src / "flight.csv").read_bytes())
    rate_hz = json.loads((src / "truth.json").read_text())["anemometer"]["rate_hz"]

    page.watch.allow_console("status of 400")
    page.goto(page.server.base + "/#/library")
    wait_ready(page, "library")
    page.set_input_files("#log-file", str(log))
    page.set_input_files("#anemometer-file", str(bare))
    page.click("#upload-button")
    page.locator("#upload-error [data-testid=error-message]").wait_for()
    assert "timestamp" in page.locator("#upload-error [data-testid=error-message]").inner_text()
    assert page.get_attribute("#anemometer-rate", "aria-invalid") == "true"
    assert page.locator("#rate-hint").is_visible()

    page.fill("#anemometer-rate", str(rate_hz))
    assert page.locator("#upload-error .note").count() == 0
    page.click("#upload-button")
    page.wait_for_url("**/#/flight/**")
    wait_ready(page, "flight")
    assert "airflow yes" in page.get_by_text("GNSS yes").inner_text()


def test_wind_card_says_where_the_wind_blows_from(page):
    from tests.conftest import SAMPLES

    server = page.server
    fid = server.sample("steady")["id"]
    truth = json.loads((SAMPLES / "steady" / "truth.json").read_text())["wind"]
    page.goto(f"{server.base}/#/flight/{fid}?{FAST}")
    wait_ready(page, "flight")
    text = page.locator("[data-testid=card-airflow] .value").inner_text()   # e.g. "5.0 m/s from 240°"
    speed, from_deg = float(text.split(" m/s")[0]), float(text.split("from ")[1].rstrip("°"))
    # tolerances: the forward-phase estimate of a steady synthetic wind with 0.1 m/s sensor
    # noise (truth.json) is within a few tenths of a m/s and a few degrees of the truth
    assert abs(speed - truth["speed_mps"]) < 0.5, text
    assert abs((from_deg - truth["from_deg"] + 180) % 360 - 180) < 5, text


def test_garbled_link_falls_back_to_defaults(page):
    server = page.server
    fid = server.sample("calm")["id"]
    open_flight(page, fid, "methods=wpm&draws=abc&alpha=xyz&seed=3")
    assert page.locator("#rescue-status").inner_text().startswith("Updated")
    request = json.loads(page.locator("#rescue-status").get_attribute("data-request"))
    defaults = page.evaluate("import('/js/controls.js').then(m => m.DEFAULTS)")
    assert (request["draws"], request["alpha"], request["seed"]) == (defaults["draws"], defaults["alpha"], 3)
    assert page.input_value("#alpha") == str(defaults["alpha"])
    assert "NaN" not in page.url


def test_bare_anemometer_lines_placed_by_rate_and_start_time(page, tmp_path):
    """Rate + the first line's UTC time place bare lines by absolute time, not by xcorr alone."""
    from tests.conftest import SAMPLES

    src = SAMPLES / "gusty"
    lines = (src / "anemometer.txt").read_text().splitlines(True)
    first_stamp = lines[0].split(" ", 1)[0]
    bare = tmp_path / "bare-with-start.txt"
    bare.write_text("".join(line.split(" ", 1)[1] for line in lines))
    log = tmp_path / "gusty-start.csv"
    log.write_bytes((src / "flight.csv").read_bytes())
    rate_hz = json.loads((src / "truth.json").read_text())["anemometer"]["rate_hz"]

    page.goto(page.server.base + "/#/library")
    wait_ready(page, "library")
    page.set_input_files("#log-file", str(log))
    page.set_input_files("#anemometer-file", str(bare))
    page.fill("#anemometer-rate", str(rate_hz))
    page.fill("#anemometer-start", first_stamp)
    page.click("#upload-button")
    page.wait_for_url("**/#/flight/**")
    wait_ready(page, "flight")
    flight_id = page.url.split("/flight/")[1].split("?")[0]
    summary = page.request.get(f"{page.server.base}/api/flights/{flight_id}").json()["summary"]
    assert not any("cross-correlation alone" in w for w in summary["flight"]["warnings"]), summary["flight"]["warnings"]
    assert abs(summary["airflow"]["lag_s"]) < 0.2  # as with the stamped log (0.12 s, samples/README.md)


def test_landing_cloud_at_home_keeps_a_readable_scale(page):
    """Under `paper` at γ = 1, replay lands exactly home: the cloud is drawn at ±1 m, not ±1e-16 m."""
    fid = page.server.sample("gusty")["id"]
    open_flight(page, fid, "preset=paper&methods=replay&draws=4&seed=2")
    page.wait_for_function("() => document.getElementById('cloud')?.dataset.rendered === 'true'")
    x_range = page.evaluate("document.getElementById('cloud').layout.xaxis.range")
    assert x_range == [-1, 1]
