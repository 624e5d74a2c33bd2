"""Loss-sweep panel in Chromium: landing error against the moment GNSS is lost.

The panel asks ``POST /loss-sweep`` once it scrolls into view, draws one line per method, marks
the page's loss time, and hands a clicked moment to the loss slider (URL, rescue, status line).
"""

from __future__ import annotations

import json

import pytest

from tests.conftest import SAMPLES
from tests.e2e.conftest import running_server
from tests.e2e.helpers import (
    ARTEFACTS,
    check_page,
    open_flight,
    open_loss_sweep,
    open_page,
    wait_idle,
    wait_loss_sweep,
)

pytestmark = pytest.mark.e2e

METHODS = ["replay", "triangle", "flow"]
# 30 draws asked for: the panel caps its own request at 20 (its caption says so)
QUERY = f"methods={','.join(METHODS)}&draws=30&seed=3"
# the panel's own bounds (frontend/js/views/flight.js): at most 20 draws, 60 moments
LOSS_MAX_DRAWS = 20
LOSS_INSTANTS = 60
# smallest plotting area [px] the sweep must keep at 390 px width (as for the 2D route)
MIN_PLOT_PX = 250
# rows of the calm sample kept for a flight that never leaves home: 18 s of take-off and
# climb, under 5 m from home (the loss sweep needs moments farther than 20 m)
HOVER_ROWS = 180


def _loss_requests(pg) -> list[dict]:
    """Record the body of every loss-sweep request the page sends from now on."""
    seen: list[dict] = []
    pg.on("request", lambda r: seen.append(json.loads(r.post_data)) if r.url.endswith("/loss-sweep") else None)
    return seen


def _marker_x(pg) -> float:
    return pg.evaluate("document.getElementById('loss-sweep').layout.shapes.find(s => s.name === 'loss-time').x0")


def test_loss_sweep_draws_a_line_per_method_and_marks_the_loss_time(page):
    server = page.server
    fid = server.sample("gusty")["id"]
    sent = _loss_requests(page)
    open_flight(page, fid, QUERY)
    # lazy: nothing is asked before the panel is near the screen
    assert page.locator("#loss-sweep[data-rendered=true]").count() == 0
    assert sent == []
    open_loss_sweep(page)

    request = json.loads(page.locator("#loss-sweep-status").get_attribute("data-request"))
    assert "loss_time_s" not in request          # the sweep covers every moment itself
    assert request["draws"] == LOSS_MAX_DRAWS and request["instants"] == LOSS_INSTANTS
    assert request["methods"] == METHODS and request["seed"] == 3
    assert len(sent) == 1

    traces = page.evaluate("document.getElementById('loss-sweep').data.map(t => ({meta: t.meta, color: t.line.color, n: t.x.length}))")
    method_traces = [t for t in traces if t["meta"] != "distance"]
    assert [t["meta"] for t in method_traces] == METHODS
    colours = page.evaluate("import('/js/util.js').then(m => Object.fromEntries(m.METHODS.map(x => [x.id, x.color])))")
    assert all(t["color"] == colours[t["meta"]] for t in method_traces)
    # every moment the server flew is on the x axis
    status, direct = server.json("POST", f"/api/flights/{fid}/loss-sweep", request)
    assert status == 200, direct
    assert all(t["n"] == len(direct["loss_sweep"]["instants"]) for t in traces)
    assert page.evaluate("document.getElementById('loss-sweep').layout.yaxis.type") == "log"

    # the marker sits at the flight's default loss time (the page's loss time is null)
    series = server.json("GET", f"/api/flights/{fid}/series?max_points=10")[1]
    assert _marker_x(page) == pytest.approx(series["loss_time_default_s"])
    # the table: one row per method, the server's figures
    rows = page.locator("#loss-sweep-table tbody tr")
    assert rows.count() == len(METHODS)
    summary = {r["method"]: r for r in direct["loss_sweep"]["summary"]}
    flow = page.locator("#loss-sweep-table tr[data-method=flow] td")
    assert float(flow.nth(1).inner_text()) == pytest.approx(summary["flow"]["e_over_d_median"], abs=5e-4)
    assert float(flow.nth(2).inner_text()) == pytest.approx(summary["flow"]["e_over_d_p90"], abs=5e-4)
    assert "at most 20 draws" in page.locator("#loss-sweep-panel").inner_text()
    ARTEFACTS.mkdir(exist_ok=True)
    page.locator("#loss-sweep-panel").screenshot(path=str(ARTEFACTS / "e2e-loss-sweep-desktop.png"))

    # moving the loss time moves the marker and asks nothing new of the sweep
    page.focus("#loss-time")
    for _ in range(40):
        page.keyboard.press("ArrowLeft")
    wait_idle(page)
    t0 = float(page.locator("#loss-time-value").inner_text())
    page.wait_for_function(f"() => document.getElementById('loss-sweep').layout.shapes.find(s => s.name === 'loss-time').x0 === {t0}")
    assert len(sent) == 1
    # any other request key does: a new seed is a new sweep
    page.fill("#seed", "4")
    page.press("#seed", "Tab")
    wait_loss_sweep(page)
    page.wait_for_function("() => JSON.parse(document.getElementById('loss-sweep-status').dataset.request).seed === 4")
    assert [r["seed"] for r in sent] == [3, 4]
    assert _marker_x(page) == t0                  # the redrawn plot keeps the page's loss time


def test_clicking_a_moment_moves_the_loss_slider_url_and_result(page):
    server = page.server
    fid = server.sample("steady")["id"]
    open_flight(page, fid, QUERY)
    open_loss_sweep(page)
    page.locator("#loss-sweep").scroll_into_view_if_needed()
    before = page.locator("#loss-time").input_value()
    # the 15th moment of the flow line, in page pixels
    point = page.evaluate("""(() => {
        const el = document.getElementById('loss-sweep'), fl = el._fullLayout;
        const tr = el.data.find(t => t.meta === 'flow');
        const k = 15, r = el.getBoundingClientRect();
        return { t: tr.x[k], x: r.left + fl.xaxis._offset + fl.xaxis.c2p(tr.x[k]),
                 y: r.top + fl.yaxis._offset + fl.yaxis.c2p(tr.y[k]) }; })()""")
    page.mouse.move(point["x"], point["y"])
    page.locator("#loss-sweep .hoverlayer .legend").wait_for(state="attached")   # plotly clicks what it hovers
    page.mouse.click(point["x"], point["y"])
    t = round(point["t"], 1)

    page.wait_for_function(f"() => document.getElementById('loss-time-value').textContent === '{t:g}'")
    assert page.locator("#loss-time").input_value() == str(round(t)) != before
    assert f"loss_time_s={t:g}" in page.url
    wait_idle(page)
    shown = page.evaluate(f"({t}).toFixed(0)")   # the page's rounding, not Python's half-to-even
    assert f"t0 = {shown} s" in page.locator("#rescue-status").inner_text()
    assert json.loads(page.locator("#rescue-status").get_attribute("data-request"))["loss_time_s"] == t
    assert _marker_x(page) == t
    assert page.evaluate("document.getElementById('timeseries').layout.shapes.filter(s => s.name === 'loss-time')"
                         ".map(s => s.x0)") == [pytest.approx(t, abs=0.05)]


def test_loss_sweep_keeps_room_for_the_plot_at_phone_width(browser, server):
    pg = open_page(browser, server, viewport=(390, 844))
    fid = server.sample("gusty")["id"]
    open_flight(pg, fid, QUERY)
    open_loss_sweep(pg)
    height = pg.evaluate("document.getElementById('loss-sweep')._fullLayout._size.h")
    assert height >= MIN_PLOT_PX, f"loss-sweep plotting area only {height} px high at 390 px width"
    assert pg.evaluate("document.documentElement.scrollWidth") <= 390
    # the legend lays two methods per line at phone width instead of one
    rows = pg.evaluate("new Set([...document.querySelectorAll('#loss-sweep .legend .traces')]"
                       ".map(e => e.getAttribute('transform').match(/,\\s*([-\\d.]+)/)[1])).size")
    assert rows <= (len(METHODS) + 2) // 2, rows
    ARTEFACTS.mkdir(exist_ok=True)
    pg.locator("#loss-sweep-panel").screenshot(path=str(ARTEFACTS / "e2e-loss-sweep-390.png"))
    check_page(pg, "test_loss_sweep_keeps_room_for_the_plot_at_phone_width")


def test_flight_that_never_leaves_home_shows_the_refusal(browser, tmp_path):
    lines = (SAMPLES / "calm" / "flight.csv").read_text(encoding="utf-8").splitlines(True)
    hover = tmp_path / "hover.csv"
    hover.write_text("".join(lines[:HOVER_ROWS + 1]), encoding="utf-8")
    # own library: this flight must not reach the shared server's evaluate tests
    with running_server(tmp_path, "--no-samples") as srv:
        status, body = srv.upload(hover)
        assert status == 201, body
        fid = body["flight"]["id"]
        request = {"preset": "physical", "methods": ["replay"], "draws": 3, "seed": 1, "instants": LOSS_INSTANTS}
        status, refusal = srv.json("POST", f"/api/flights/{fid}/loss-sweep", request)
        assert status == 422 and refusal["error"]["field"] == "loss_sweep", refusal
        pg = open_page(browser, srv)
        pg.watch.allow_console("status of 422")
        open_flight(pg, fid, "methods=replay&draws=3&seed=1")
        assert pg.locator("#rescue-status").inner_text().startswith("Updated")   # the rescue itself runs
        open_loss_sweep(pg)
        assert pg.locator("#loss-sweep-status").inner_text() == "Loss sweep failed"
        assert pg.locator("#loss-sweep-results [data-testid=error-message]").inner_text() == refusal["error"]["message"]
        assert pg.locator("#loss-sweep").is_hidden()
        check_page(pg, "test_flight_that_never_leaves_home_shows_the_refusal")


def test_gnss_lost_label_is_not_under_the_mode_bar(page):
    """A late loss put the "GNSS lost at" label at the top right, under Plotly's mode bar."""
    server = page.server
    fid = server.sample("gusty")["id"]
    duration = server.json("GET", f"/api/flights/{fid}")[1]["flight"]["duration_s"]
    open_flight(page, fid, f"{QUERY}&loss_time_s={duration - 5:.0f}")
    open_loss_sweep(page)
    page.locator("#loss-sweep").hover()   # the mode bar shows on hover
    page.locator("#loss-sweep .modebar").wait_for(state="visible")
    boxes = page.evaluate("""() => {
        const plot = document.getElementById('loss-sweep');
        const label = [...plot.querySelectorAll('.annotation')].find((a) => a.textContent.startsWith('GNSS lost at'));
        const box = (el) => { const r = el.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
        return { label: box(label), modebar: box(plot.querySelector('.modebar')), plot: box(plot) };
    }""")
    lx0, ly0, lx1, ly1 = boxes["label"]
    mx0, my0, mx1, my1 = boxes["modebar"]
    assert lx1 > mx0, boxes           # the case of the report: the label under the bar's buttons, horizontally
    assert ly0 >= my1 or ly1 <= my0, boxes   # now below it
    assert boxes["plot"][1] <= ly0, boxes    # and still inside the plot's box
