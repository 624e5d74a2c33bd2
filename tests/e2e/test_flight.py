"""Flight view in Chromium: controls drive the result, presets differ, URLs restore state."""

from __future__ import annotations

import csv
import io
import json
import re
from urllib.parse import parse_qs, urlsplit

import pytest
from lxml import etree

from tests.e2e.helpers import check_page, open_flight, open_page, screen_result, wait_idle, wait_ready

pytestmark = pytest.mark.e2e

# Few draws keep each rescue quick on the shared machine; the draws are seeded, so a
# result is reproducible whatever their number.
FAST = "methods=replay,wpm&draws=10&seed=3"
ROUTE_STEP_M = 1e-3  # [m] routes are rounded to the millimetre, in the result and in the CSV


def _median(page, method: str) -> float:
    return float(page.locator(f"#results-table tr[data-method={method}] td:nth-child(2)").inner_text())


def _trace(page, name: str) -> list[float]:
    return page.evaluate(f"document.getElementById('route2d').data.find(t => t.name === {json.dumps(name)}).x")


def test_alpha_beta_change_the_table_and_the_routes(page):
    server = page.server
    fid = server.sample("gusty")["id"]
    open_flight(page, fid, f"preset=paper&{FAST}")
    before_median = _median(page, "wpm")
    before_route = _trace(page, "wpm return")
    replay_before = _median(page, "replay")
    seq = page.locator("#rescue-status").get_attribute("data-seq")

    # keyboard only: focus α and step it down 20 × 0.01, then β up 5 × 0.01
    page.focus("#alpha")
    for _ in range(20):
        page.keyboard.press("ArrowLeft")
    page.focus("#beta")
    for _ in range(5):
        page.keyboard.press("ArrowRight")
    wait_idle(page)
    assert page.locator("#rescue-status").get_attribute("data-seq") != seq
    assert page.locator("#alpha-value").inner_text() == "0.7"
    assert page.locator("#beta-value").inner_text() == "0.15"
    assert "alpha=0.7" in page.url and "beta=0.15" in page.url
    after_median = _median(page, "wpm")
    after_route = _trace(page, "wpm return")
    assert after_median != before_median
    assert after_route != before_route
    # replay ignores α and β: same draws, same answer
    assert _median(page, "replay") == replay_before
    request = json.loads(page.locator("#rescue-status").get_attribute("data-request"))
    assert (request["alpha"], request["beta"]) == (0.7, 0.15)


def test_paper_to_physical_makes_replay_worse_in_wind(page):
    server = page.server
    fid = server.sample("gusty")["id"]   # 8 m/s mean wind with gusts
    open_flight(page, fid, f"preset=paper&{FAST}")
    assert "paper" in page.locator("#active-preset").inner_text()
    paper = _median(page, "replay")
    page.select_option("#preset", "physical")
    wait_idle(page)
    assert "physical" in page.locator("#active-preset").inner_text()
    assert "preset=physical" in page.url
    physical = _median(page, "replay")
    # With κ = 1 an 8 m/s wind pushes replay (no wind correction) for the whole return
    # (~100 s): hundreds of metres. The paper preset lets wind move nothing. 10 m is a
    # floor far below the expected gap, so the test checks the direction, not a value.
    assert physical > paper + 10.0, (paper, physical)


def test_copied_url_restores_the_same_state(page, browser):
    server = page.server
    fid = server.sample("steady")["id"]
    open_flight(page, fid)
    page.select_option("#preset", "paper")
    page.fill("#draws", "12")
    page.press("#draws", "Tab")
    for m in ("lasso", "bearing", "triangle_retrace"):
        page.uncheck(f"#method-{m}")
    page.focus("#beta")
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowRight")
    page.fill("#gamma-hi", "1.3")
    page.press("#gamma-hi", "Tab")
    wait_idle(page)
    url = page.url
    table = page.locator("#results-table").inner_text()
    controls = {sel: page.locator(sel).input_value() for sel in ("#preset", "#alpha", "#beta", "#draws", "#seed", "#gamma-hi")}
    assert controls["#beta"] == "0.12" and controls["#gamma-hi"] == "1.3"

    other = open_page(browser, server)
    try:
        other.goto(url)
        wait_ready(other, "flight")
        wait_idle(other)
        assert {sel: other.locator(sel).input_value() for sel in controls} == controls
        for m in ("replay", "wpm", "triangle"):
            assert other.locator(f"#method-{m}").is_checked()
        for m in ("lasso", "bearing", "triangle_retrace"):
            assert not other.locator(f"#method-{m}").is_checked()
        assert other.locator("#results-table").inner_text() == table
        assert other.url == url
    finally:
        check_page(other, "copied-url-restored")


def _request_of(href: str) -> dict:
    """The rescue request a GET export/report link carries (``request=<JSON>``)."""
    return json.loads(parse_qs(urlsplit(href).query)["request"][0])


def test_exports_and_bundle(page):
    server = page.server
    fid = server.sample("steady")["id"]
    open_flight(page, fid, f"preset=physical&{FAST}")
    with page.expect_download() as dl:
        page.click("#export-bundle")
    bundle = json.loads(open(dl.value.path(), encoding="utf-8").read())
    assert bundle["kind"] == "rescue"
    assert bundle["request"]["draws"] == 10 and bundle["request"]["seed"] == 3
    on_screen = json.loads(page.locator("#rescue-status").get_attribute("data-request"))
    for sel in ("#export-geojson", "#export-kml", "#export-csv", "#export-report"):
        href = page.locator(sel).get_attribute("href")
        assert _request_of(href) == on_screen, sel
        resp = page.request.get(server.base + href if href.startswith("/") else href)
        assert resp.status == 200, (sel, resp.status, resp.text()[:300])


def test_files_hold_what_the_screen_shows_after_alpha_beta_change(page):
    """Move α and β, export every format and the report: each holds the numbers on screen; the bundle replays."""
    server = page.server
    fid = server.sample("gusty")["id"]
    open_flight(page, fid, f"preset=paper&{FAST}")
    page.focus("#alpha")
    for _ in range(30):
        page.keyboard.press("ArrowLeft")   # α 0.9 -> 0.6
    page.focus("#beta")
    for _ in range(30):
        page.keyboard.press("ArrowRight")  # β 0.1 -> 0.4
    wait_idle(page)
    screen = json.loads(page.locator("#rescue-status").get_attribute("data-request"))
    assert (screen["alpha"], screen["beta"]) == (0.6, 0.4)
    shown = {m: page.locator(f"#results-table tr[data-method={m}] td:nth-child(2)").inner_text() for m in ("replay", "wpm")}
    east, north = _trace(page, "wpm return"), page.evaluate(
        "document.getElementById('route2d').data.find(t => t.name === 'wpm return').y")

    def fetch(sel: str):
        href = page.locator(sel).get_attribute("href")
        assert _request_of(href) == screen, sel
        resp = page.request.get(server.base + href)
        assert resp.status == 200, (sel, resp.text()[:300])
        return resp

    rows = list(csv.DictReader(io.StringIO(fetch("#export-csv").text())))
    wpm_rows = [r for r in rows if r["route"] == "return" and r["method"] == "wpm"]
    assert [float(r["east_m"]) for r in wpm_rows] == pytest.approx(east, abs=ROUTE_STEP_M)
    assert [float(r["north_m"]) for r in wpm_rows] == pytest.approx(north, abs=ROUTE_STEP_M)

    gj = fetch("#export-geojson").json()
    props = {f["properties"]["method"]: f["properties"] for f in gj["features"] if f["properties"].get("route") == "return"}
    for m, text in shown.items():
        assert f"{props[m]['landing_error_m']['median']:.1f}" == text, m
    assert props["wpm"]["params"]["alpha"] == 0.6 and gj["homewind"]["request"] == screen

    kml = etree.fromstring(fetch("#export-kml").body())
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    names = kml.xpath("//k:Placemark/k:name/text()", namespaces=ns)
    assert {"return: replay", "return: wpm", "GNSS track"} <= set(names)

    report = fetch("#export-report").text()
    for m, text in shown.items():
        cell = re.search(rf"<td>{m}</td><td>([0-9.]+)</td>", report)
        assert cell and f"{float(cell.group(1)):.1f}" == text, m
    assert "<td>alpha</td><td>0.6</td>" in report and "<td>beta</td><td>0.4</td>" in report

    with page.expect_download() as dl:
        page.click("#export-bundle")
    bundle = json.loads(open(dl.value.path(), encoding="utf-8").read())
    assert bundle["request"] == screen and bundle["result"]["results"][1]["params"]["beta"] == 0.4
    status, report = server.json("POST", "/api/replay", bundle)
    assert status == 200 and report["match"] is True, report


def _assert_no_plotly_links(pg) -> None:
    """Plotted, with a mode bar, and nothing in it linking out: no Plotly logo, no cloud / Chart Studio button."""
    assert pg.locator(".js-plotly-plot .modebar").count() >= 1
    assert pg.locator(".modebar-btn--logo, .modebar a[href]").count() == 0
    titles = " ".join(pg.locator(".modebar-btn").evaluate_all("els => els.map(e => e.getAttribute('data-title'))"))
    assert "Cloud" not in titles and "Chart Studio" not in titles and "Plotly" not in titles, titles
    assert pg.locator("a[href*='plotly.com'], a[href*='plot.ly']").count() == 0


def test_no_third_party_links_in_the_dashboard_or_the_report(page, browser):
    server = page.server
    fid = server.sample("calm")["id"]
    open_flight(page, fid, f"preset=paper&{FAST}")
    page.hover("#route2d")
    _assert_no_plotly_links(page)
    href = page.locator("#export-report").get_attribute("href")
    report = open_page(browser, server)
    try:
        report.goto(server.base + href)
        report.wait_for_function("() => document.querySelectorAll('.js-plotly-plot .main-svg').length >= 3")
        report.hover(".js-plotly-plot")
        _assert_no_plotly_links(report)
    finally:
        check_page(report, "report-no-links")


def test_narrow_screen_has_no_sideways_scroll(browser, server):
    fid = server.sample("calm")["id"]
    pg = open_page(browser, server, viewport=(390, 844))
    try:
        open_flight(pg, fid, f"preset=paper&{FAST}")
        width = pg.evaluate("document.documentElement.scrollWidth")
        assert width <= 390, f"page is {width} px wide on a 390 px screen"
        assert pg.locator("#route2d .main-svg").count() >= 1
    finally:
        check_page(pg, "narrow-flight")


def test_sweep_heatmap_marks_the_paper_settings(page):
    server = page.server
    fid = server.sample("gusty")["id"]
    open_flight(page, fid, "preset=paper&methods=wpm&draws=4&seed=2")
    # the sweep starts when its panel scrolls into view
    assert page.locator("#heatmap[data-rendered=true]").count() == 0
    page.locator("#sweep-panel").scroll_into_view_if_needed()
    page.wait_for_selector("#heatmap[data-rendered=true]")
    page.wait_for_selector("#sweep-line[data-rendered=true]")
    names = page.evaluate("document.getElementById('heatmap').data.map(t => t.name || t.type)")
    assert names == ["heatmap", "paper's settings", "your α, β"], names
    settings = page.evaluate("document.getElementById('heatmap').data[1]")
    assert sorted(zip(settings["y"], settings["x"], strict=True)) == [(0.85, 0.15), (0.9, 0.1), (0.95, 0.05), (1.0, 0.0)]
    z = page.evaluate("document.getElementById('heatmap').data[0].z")
    assert len(z) == len(page.evaluate("document.getElementById('heatmap').data[0].y"))
    # moving β moves the × without a new sweep (the grid already covers every β)
    page.focus("#beta")
    page.keyboard.press("ArrowRight")
    page.wait_for_function("() => document.getElementById('heatmap').data[2].x[0] === 0.11")


def test_custom_preset_field_changes_the_result(page):
    server = page.server
    fid = server.sample("gusty")["id"]
    open_flight(page, fid, f"preset=custom&base=paper&{FAST}")
    assert "custom (from paper)" in page.locator("#active-preset").inner_text()
    assert page.locator("#field-kappa").input_value() == "0"   # the paper's default, from /api/presets
    calm = _median(page, "replay")
    page.fill("#field-kappa", "1")
    page.press("#field-kappa", "Tab")
    wait_idle(page)
    assert "o.kappa=1" in page.url
    assert "1 override" in page.locator("#active-preset").inner_text()
    # κ = 1 lets the 8 m/s wind push replay; same floor as the paper -> physical test
    assert _median(page, "replay") > calm + 10.0


def test_loss_time_slider_moves_the_loss_point(page):
    server = page.server
    fid = server.sample("calm")["id"]
    open_flight(page, fid, "preset=paper&methods=replay&draws=3&seed=1")
    default_t0 = json.loads(page.locator("#rescue-status").get_attribute("data-request"))["loss_time_s"]
    assert default_t0 is None          # null = the farthest point, decided by the server
    page.focus("#loss-time")
    for _ in range(30):                 # 30 × 1 s earlier, by keyboard
        page.keyboard.press("ArrowLeft")
    wait_idle(page)
    t0 = float(page.locator("#loss-time-value").inner_text())
    assert f"loss_time_s={t0:g}" in page.url
    # the red line follows the loss time (the other shape is the time cursor, hidden until a hover)
    shapes = page.evaluate("document.getElementById('timeseries').layout.shapes.filter(s => s.name === 'loss-time').map(s => s.x0)")
    assert shapes == [t0]
    assert f"t0 = {t0:.0f} s" in page.locator("#rescue-status").inner_text()
    page.click("#loss-reset")
    wait_idle(page)
    assert "loss_time_s" not in page.url


def test_stress_preset_is_selectable_and_changes_the_result(page):
    server = page.server
    fid = server.sample("steady")["id"]
    open_flight(page, fid, "methods=triangle,flow&draws=10&seed=3")
    assert "physical" in page.locator("#active-preset").inner_text()
    physical = {m: _median(page, m) for m in ("triangle", "flow")}
    assert "recorded" in page.locator("[data-testid=note-wind]").inner_text()
    page.select_option("#preset", "stress")
    wait_idle(page)
    assert "stress" in page.locator("#active-preset").inner_text()
    assert "what if" in page.locator("#preset-banner").inner_text().lower()
    assert "preset=stress" in page.url
    assert json.loads(page.locator("#rescue-status").get_attribute("data-request"))["preset"] == "stress"
    stress = {m: _median(page, m) for m in ("triangle", "flow")}
    # stress invents a wind change (mirror × γ, θ) where physical flies the recorded wind
    assert stress != physical, (physical, stress)
    assert "mirror" in page.locator("[data-testid=note-wind]").inner_text()
    # it is a base of the custom preset too, and a link carries it
    page.select_option("#preset", "custom")
    page.select_option("#preset-base", "stress")
    wait_idle(page)
    assert "custom (from stress)" in page.locator("#active-preset").inner_text()
    assert page.locator("#field-wind_source").input_value() == "mirror"   # stress's own default
    assert "base=stress" in page.url


def test_flow_is_in_the_table_with_its_safety_note(page):
    server = page.server
    fid = server.sample("gusty")["id"]
    open_flight(page, fid, "methods=replay,flow&draws=10&seed=3")
    assert page.locator("#results-table tr[data-method=flow]").count() == 1
    # the server's note carries the terrain caveat, and the tooltips say it before any result
    assert "terrain" in page.locator("#results-table tr[data-note-for=flow]").inner_text()
    assert "terrain" in page.get_attribute("#results-table tr[data-method=flow] abbr", "title")
    assert "terrain" in page.get_attribute("label[for=method-flow]", "title")
    assert "flow return" in page.evaluate("document.getElementById('route2d').data.map(t => t.name)")
    assert "flow" in page.evaluate("document.getElementById('cloud').data.map(t => t.name)")
    # "Finished" replaced "arrived": filled from finished_rate, and explained
    header = page.locator("#results-table th", has_text="Finished")
    assert "retrace" in header.get_attribute("title")
    col = page.locator("#results-table th").all_inner_texts().index("Finished") + 1
    status, result = server.json("POST", f"/api/flights/{fid}/rescue",
                                 json.loads(page.locator("#rescue-status").get_attribute("data-request")))
    assert status == 200, result
    expected = {r["method"]: f"{r['finished_rate'] * 100:.0f} %" for r in result["results"]}
    for m in ("replay", "flow"):
        assert page.locator(f"#results-table tr[data-method={m}] td:nth-child({col})").inner_text() == expected[m]


def test_notes_say_which_return_wind_and_air_speed_were_assumed(page):
    server = page.server
    fid = server.sample("gusty")["id"]
    open_flight(page, fid, "methods=triangle&draws=5&seed=2")
    result = screen_result(page, fid)
    scenario = result["scenario"]
    assert scenario["wind_source_reason"] in page.locator("[data-testid=note-wind]").inner_text()
    umax = page.locator("[data-testid=note-umax]").inner_text()
    assert f"{scenario['u_max']:.1f} m/s" in umax and scenario["u_max_source"] in umax
    fraction = result["loss"]["recorded_fraction"]
    assert fraction is not None, "the gusty sample has recorded wind after its farthest point"
    assert f"{fraction * 100:.0f} %" in page.locator("[data-testid=note-recorded]").inner_text()
    # paper: the mirrored wind, no recorded part, so no such line
    page.select_option("#preset", "paper")
    wait_idle(page)
    assert "mirror" in page.locator("[data-testid=note-wind]").inner_text()
    assert page.locator("[data-testid=note-recorded]").count() == 0


# a number with a metric length or speed unit: what the imperial page must no longer show
METRIC_AMOUNT = re.compile(r"\d\s?(m/s|km|m)(?![\w²/])")


def test_imperial_converts_the_server_sentences(page):
    """The units switch converts the notes the server writes (scenario notes, a method's note),
    not only the figures the page formats: no sentence mixes mph and m/s any more."""
    server = page.server
    fid = server.sample("gusty")["id"]
    open_flight(page, fid, "preset=physical&methods=replay,flow&draws=10&seed=3")
    result = screen_result(page, fid)
    scenario = result["scenario"]
    flow_note = next(r["note"] for r in result["results"] if r["method"] == "flow")
    # metric: the server's words as they are
    assert scenario["u_max_source"] in page.locator("[data-testid=note-umax]").inner_text()
    assert scenario["vertical_rates_source"] in page.locator("[data-testid=note-vertical]").inner_text()
    assert flow_note in page.locator("#results-table tr[data-note-for=flow]").inner_text()
    assert METRIC_AMOUNT.search(flow_note) and METRIC_AMOUNT.search(scenario["u_max_source"])

    page.select_option("#units", "imperial")
    wait_ready(page, "flight")
    wait_idle(page)
    notes = page.locator("#scenario-notes").inner_text()
    note_row = page.locator("#results-table tr[data-note-for=flow]").inner_text()
    # the page's own sentences around them follow too
    assert "the ≤ 16 / 33 / 66 ft columns measure arriving" in page.locator("#results-panel").inner_text()
    for text in (notes, note_row, page.locator("#loss-sweep-panel").inner_text()):
        assert not METRIC_AMOUNT.search(text), METRIC_AMOUNT.search(text)
    # "flies home at 20 m above takeoff … (σ 0.05 m/s + 2 % of the speed)": 20 m = 66 ft, 0.05 m/s = 0.11 mph
    assert "flies home at 66 ft above takeoff" in note_row and "(σ 0.11 mph + 2 % of the speed)" in note_row
    # "climb 3.0 m/s (default), descent 2.0 m/s (default)": 6.7 and 4.5 mph, the rest unchanged
    vertical = page.locator("[data-testid=note-vertical]").inner_text()
    assert "climb 6.7 mph" in vertical and "descent 4.5 mph" in vertical and "(default)" in vertical
    # the p99 in the air-speed sentence matches the figure the page formats itself ("29.1 mph — … p99 29.1 mph")
    umax = page.locator("[data-testid=note-umax]").inner_text()
    demo = re.search(r"p99 (\d+\.\d) m/s", scenario["u_max_source"])
    assert demo, scenario["u_max_source"]
    assert f"p99 {float(demo.group(1)) / 0.44704:.1f} mph" in umax
    # seconds, k and plain numbers are left alone: the wind sentence ("39 s of it, k_true 0.724,
    # … its last 30 s") has no length or speed, so it reads as the server wrote it
    assert not METRIC_AMOUNT.search(scenario["wind_source_reason"])
    assert scenario["wind_source_reason"] in notes

    # the one helper, on the cases it must leave alone or convert
    cases = page.evaluate("""() => import('/js/units.js').then((u) => [
        '5 km/h and 3 m/s² in 10 ms over 2 min', 'constant: (3, -2.5) m/s', '1.2 km from home', 'RMS 3.2 m).',
        'mph read as m/s', 'p99 13.0 m/s', '30 s, 40 %, 12°'].map(u.unitsText))""")
    assert cases == ["5 km/h and 3 m/s² in 10 ms over 2 min", "constant: (7, -5.6) mph", "0.75 mi from home",
                     "RMS 10.5 ft).", "mph read as m/s", "p99 29.1 mph", "30 s, 40 %, 12°"]


def _sweep_ticks(pg) -> list[str]:
    pg.locator("#sweep-panel").scroll_into_view_if_needed()
    pg.wait_for_function("() => document.getElementById('sweep-line').dataset.rendered === 'true'"
                         " && !document.getElementById('sweep-status').classList.contains('busy')", timeout=60_000)
    return _svg_texts(pg, "#sweep-line .ytick text")


def _svg_texts(pg, selector: str) -> list[str]:
    return pg.evaluate("(sel) => [...document.querySelectorAll(sel)].map((t) => t.textContent)", selector)


def test_paper_alpha_beta_line_has_readable_ticks_in_metres_and_feet(page):
    """Under paper wpm lands exactly home along α + β = 1 (medians ~1e-14 m): the y axis read
    "10f … 70f" (femto). Plain numbers now, from 0, in metres and in feet."""
    server = page.server
    fid = server.sample("gusty")["id"]
    for units in ("metric", "imperial"):
        open_flight(page, fid, f"preset=paper&{FAST}&units={units}")
        ticks = _sweep_ticks(page)
        line = page.evaluate("document.getElementById('sweep-line').data[0].y")
        assert max(line) < 0.01, line   # the case of the report: floating-point zero
        assert len(ticks) >= 3, ticks
        assert all(re.fullmatch(r"\d+(\.\d+)?", t) for t in ticks), (units, ticks)
        assert ticks[0] == "0"
        assert float(ticks[-1]) >= (1 if units == "metric" else 3), ticks   # spans 1 m / 3.3 ft
        # the colour bar of the heat map: no SI prefixes either
        bar = _svg_texts(page, "#heatmap .colorbar .cbaxis text")
        assert bar and all(re.fullmatch(r"[\d.,]+", t) for t in bar), bar


def test_3d_up_axis_labels_do_not_crowd_in_feet(page):
    """In feet the up axis of the 3D route had a label every 20 ft (0 … 160), piled on each other."""
    server = page.server
    fid = server.sample("gusty")["id"]
    for units in ("imperial", "metric"):
        open_flight(page, fid, f"{FAST}&route=3d&units={units}")
        page.wait_for_selector("#route3d[data-rendered=true]")
        labels = page.evaluate("document.getElementById('route3d')._fullLayout.scene._scene.axesOptions.ticks[2].map(t => t.text)")
        assert 2 <= len(labels) <= 5, (units, labels)
        title = page.evaluate("document.getElementById('route3d').layout.scene.zaxis.title.text")
        assert title == ("up [ft]" if units == "imperial" else "up [m]")


def test_ready_flag_drops_while_a_change_is_recomputed(page):
    """`#app[data-ready]` stayed "true" under "Settings changed; recomputing…": a script reading
    the verdict right after switching to paper got the physical figures."""
    server = page.server
    fid = server.sample("gusty")["id"]
    open_flight(page, fid, f"preset=physical&{FAST}")
    physical = page.locator("#verdict").inner_text()
    # every time the flag goes up, note which preset produced the result on screen
    page.evaluate("""() => {
        window.__readyLog = [];
        const app = document.getElementById('app');
        new MutationObserver(() => {
            const req = document.getElementById('rescue-status').dataset.request;
            window.__readyLog.push([app.dataset.ready, req ? JSON.parse(req).preset : null,
                                    document.getElementById('verdict').textContent]);
        }).observe(app, { attributes: true, attributeFilter: ['data-ready'] });
    }""")
    page.select_option("#preset", "paper")
    assert page.evaluate("document.getElementById('app').dataset.ready") == "false"   # at once, not after the debounce
    assert "recomputing" in page.locator("#rescue-status").inner_text()
    wait_ready(page, "flight")
    log = page.evaluate("window.__readyLog")
    assert log[0][0] == "false" and log[-1][0] == "true", log
    ups = [entry for entry in log if entry[0] == "true"]
    assert all(preset == "paper" for _, preset, _ in ups), log   # never up with the physical result
    assert page.locator("#verdict").inner_text() != physical
    # a change of a change: two quick steps, the flag comes up once, with the last one
    page.evaluate("window.__readyLog = []")
    page.focus("#alpha")
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("ArrowLeft")
    wait_ready(page, "flight")
    wait_idle(page)
    request = json.loads(page.locator("#rescue-status").get_attribute("data-request"))
    assert request["alpha"] == pytest.approx(0.88)
    ups = [entry for entry in page.evaluate("window.__readyLog") if entry[0] == "true"]
    assert len(ups) == 1, ups
