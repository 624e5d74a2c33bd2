"""Issue 12, items 2 and 6: one time cursor through every plot, and the GNSS-loss line as a handle.

* hovering the time series marks the drone's position at that time on the 2D route (and in 3D);
* hovering the route marks its time in the time series (and on the loss-sweep plot);
* dragging the red loss line in the time series moves the loss time: the slider, the URL and the
  next result follow (the same state as the slider).

Positions are checked against ``GET /series`` itself, so the test knows nothing of the drawing.
"""

from __future__ import annotations

import json
import math
from urllib.parse import parse_qs, urlsplit

import pytest

from tests.e2e.helpers import hover_until, open_flight, open_loss_sweep, wait_idle

pytestmark = pytest.mark.e2e

QUERY = "preset=paper&methods=replay,wpm&draws=5&seed=2"
SERIES_POINTS = 2000   # what the flight view asks for (views/flight.js)


def _series(server, fid: str) -> dict:
    return server.json("GET", f"/api/flights/{fid}/series?max_points={SERIES_POINTS}")[1]


def _at(series: dict, t: float) -> int:
    """Index of the last sample at or before t (what the cursor marks)."""
    return max(i for i, ti in enumerate(series["t"]) if ti <= t + 1e-9)


def _xy_of_time(pg, plot: str, t: float, dy: float = 30) -> tuple[float, float]:
    """Page pixel of time t on the x axis of ``plot`` (a cartesian Plotly figure), dy below its top."""
    return tuple(pg.evaluate(
        """([id, t, dy]) => { const el = document.getElementById(id); const xa = el._fullLayout.xaxis;
             const r = el.getBoundingClientRect();
             return [r.left + xa._offset + xa.l2p(t), r.top + el._fullLayout._size.t + dy]; }""", [plot, t, dy]))


def _wait(pg, expression: str, arg=None) -> None:
    # polled on a timer: the default (animation frames) can stall in headless Chromium when nothing repaints
    pg.wait_for_function(expression, arg=arg, polling=100)


def _scroll_to(pg, selector: str) -> None:
    # the loss-sweep panel above the time series computes when it comes into view and then grows:
    # let it settle first, so nothing moves under the mouse afterwards
    open_loss_sweep(pg)
    pg.locator(selector).scroll_into_view_if_needed()


def test_hovering_the_time_series_marks_the_position_on_the_routes(page):
    server = page.server
    fid = server.sample("steady")["id"]
    open_flight(page, fid, QUERY)
    series = _series(server, fid)
    _scroll_to(page, "#timeseries")
    x, y = _xy_of_time(page, "timeseries", 120.0)
    hover_until(page, x, y, "() => document.getElementById('route2d').dataset.cursorTime")
    t = float(page.locator("#route2d").get_attribute("data-cursor-time"))
    assert abs(t - 120.0) < 2.0, t   # the sample under the mouse
    i = _at(series, t)
    mark = page.evaluate("document.getElementById('route2d').layout.shapes.find(s => s.name === 'time-cursor')")
    assert mark["visible"] is True
    assert mark["xanchor"] == pytest.approx(series["gnss_east"][i], abs=1e-6)
    assert mark["yanchor"] == pytest.approx(series["gnss_north"][i], abs=1e-6)
    # a later moment moves it
    x2, _ = _xy_of_time(page, "timeseries", 200.0)
    hover_until(page, x2, y, "(t) => Number(document.getElementById('route2d').dataset.cursorTime) > t + 50", t)
    # the 3D route, opened afterwards, shows the same moment
    _scroll_to(page, "#route-panel")
    page.click("#tab-3d")
    page.wait_for_selector("#route3d[data-rendered=true]")
    cursor = page.evaluate("document.getElementById('route3d').data.find(d => d.name === 'time cursor')")
    t2 = float(page.locator("#route2d").get_attribute("data-cursor-time"))
    j = _at(series, t2)
    assert cursor["x"][0] == pytest.approx(series["gnss_east"][j], abs=1e-6)
    assert cursor["z"][0] == pytest.approx(series["up"][j], abs=1e-6)


def test_hovering_the_route_marks_the_time_in_the_series_and_the_loss_sweep(page):
    server = page.server
    fid = server.sample("survey")["id"]
    open_flight(page, fid, QUERY)
    open_loss_sweep(page)   # drawn, so it takes the cursor too
    series = _series(server, fid)
    _scroll_to(page, "#route2d")
    # a point flown after the loss moment: before it, the returns retrace the track and win the hover
    t0 = series["loss_time_default_s"]
    late = [i for i, ti in enumerate(series["t"]) if ti > t0 and series["gnss_east"][i] is not None]
    k = late[len(late) // 2]
    x, y = page.evaluate(
        """(k) => { const el = document.getElementById('route2d'); const tr = el.data.find(d => d.name === 'GNSS track (truth)');
             const xa = el._fullLayout.xaxis, ya = el._fullLayout.yaxis, r = el.getBoundingClientRect();
             return [r.left + xa._offset + xa.l2p(tr.x[k]), r.top + ya._offset + ya.l2p(tr.y[k])]; }""", k)
    hover_until(page, x, y, "() => document.getElementById('timeseries').dataset.cursorTime")
    t = float(page.locator("#timeseries").get_attribute("data-cursor-time"))
    # the moment marked is one where the drone was where the mouse is (within a few metres)
    i = _at(series, t)
    gap = math.hypot(series["gnss_east"][i] - series["gnss_east"][k], series["gnss_north"][i] - series["gnss_north"][k])
    assert gap < 15.0, (t, series["t"][k], gap)
    line = page.evaluate("document.getElementById('timeseries').layout.shapes.find(s => s.name === 'time-cursor')")
    assert line["visible"] is True and line["x0"] == pytest.approx(t)
    sweep = page.evaluate("document.getElementById('loss-sweep').layout.shapes.find(s => s.name === 'time-cursor')")
    assert sweep["visible"] is True and sweep["x0"] == pytest.approx(t)


def test_dragging_the_loss_line_moves_the_loss_time(page):
    server = page.server
    fid = server.sample("steady")["id"]
    open_flight(page, fid, QUERY)
    _scroll_to(page, "#timeseries")
    before = float(page.locator("#timeseries").get_attribute("data-loss-time"))
    handle = page.locator("#loss-handle")
    box = handle.bounding_box()
    x0, y0 = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    target = before - 60.0
    tx, _ = _xy_of_time(page, "timeseries", target)
    page.mouse.move(x0, y0)
    page.mouse.down()
    for step in range(1, 6):
        page.mouse.move(x0 + (tx - x0) * step / 5, y0)
    page.mouse.up()
    page.evaluate("() => new Promise(requestAnimationFrame)")   # the drop handled before we poll
    _wait(page, "(t) => Math.abs(Number(document.getElementById('timeseries').dataset.lossTime) - t) < 2", target)
    wait_idle(page)
    params = parse_qs(urlsplit(page.url).fragment.split("?", 1)[1])
    moved = float(params["loss_time_s"][0])
    assert abs(moved - target) < 2.0, (moved, target)
    assert page.locator("#loss-time").input_value() == str(round(moved))     # the slider
    assert page.locator("#loss-time-value").inner_text() == str(moved)
    request = json.loads(page.locator("#rescue-status").get_attribute("data-request"))
    assert request["loss_time_s"] == moved                                    # the result
    assert f"t0 = {round(moved)} s" in page.locator("#rescue-status").inner_text() or \
        f"t0 = {moved:.0f} s" in page.locator("#rescue-status").inner_text()
    line = page.evaluate("document.getElementById('timeseries').layout.shapes.find(s => s.name === 'loss-time')")
    assert line["x0"] == pytest.approx(moved, abs=0.3)   # the redraw snaps it to the 0.2 s grid
    # the keyboard works on the handle too
    handle.focus()
    page.keyboard.press("ArrowRight")
    wait_idle(page)
    params = parse_qs(urlsplit(page.url).fragment.split("?", 1)[1])
    assert float(params["loss_time_s"][0]) == pytest.approx(moved + 1, abs=0.3)
