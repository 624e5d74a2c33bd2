"""Issue 12, item 1: the opt-in base map under the 2D route, from a tile server on 127.0.0.1.

``map_server`` runs with ``HOMEWIND_TILE_URL`` pointing at the suite's own tile server (PNG tiles
made by the test, tests/e2e/tileserver.py). Every request of the page is recorded: the tiles must
come from that server and nothing may go anywhere else (the page watch also fails the test on any
host but 127.0.0.1). Without the setting (the shared ``server``) the dashboard asks for no tile and
its policy names no other origin.
"""

from __future__ import annotations

import re

import pytest

from tests.conftest import SAMPLES
from tests.e2e.conftest import TILE_ATTRIBUTION
from tests.e2e.helpers import ARTEFACTS, check_page, hover_until, open_flight, open_page

pytestmark = pytest.mark.e2e

LISTEN = ("window.__violations = [];"
          "document.addEventListener('securitypolicyviolation',"
          " e => window.__violations.push(e.violatedDirective + ' ' + e.blockedURI));")
QUERY = "preset=paper&methods=replay,wpm,triangle&draws=20&seed=1"
TILE = re.compile(r"^/\d+/\d+/\d+\.png$")
MAP_TIMEOUT_MS = 60_000   # software WebGL on the shared machine


def _recorded(pg) -> list[str]:
    urls: list[str] = []
    pg.on("request", lambda r: urls.append(r.url))
    return urls


def _open_map(pg, server, query: str = QUERY) -> list[str]:
    urls = _recorded(pg)
    pg.add_init_script(LISTEN)
    open_flight(pg, server.sample("steady")["id"], query)
    pg.wait_for_selector("#route2d[data-map=true][data-rendered=true]", timeout=MAP_TIMEOUT_MS)
    pg.wait_for_function(f"() => performance.getEntriesByType('resource').some(e => e.name.startsWith({server.tiles.origin!r}))",
                         timeout=MAP_TIMEOUT_MS)
    return urls


def _check_requests(urls: list[str], server) -> None:
    tiles = server.tiles
    from_tiles = [u for u in urls if u.startswith(tiles.origin + "/")]
    assert from_tiles, "the map asked the tile server for nothing"
    assert all(TILE.match(u[len(tiles.origin):]) for u in from_tiles), from_tiles
    elsewhere = [u for u in urls if not u.startswith((server.base + "/", tiles.origin + "/", "data:", "blob:"))]
    assert elsewhere == [], elsewhere
    assert tiles.tiles_served(), "the tile server served no tile"


def test_the_route_is_drawn_on_tiles_from_the_local_tile_server(browser, map_server):
    tiles = map_server.tiles
    pg = open_page(browser, map_server)
    try:
        urls = _open_map(pg, map_server)
        # the policy admits the tile server's origin for images and fetches, and nothing else new
        csp = pg.evaluate("fetch('/').then(r => r.headers.get('content-security-policy'))")
        assert f"img-src 'self' data: blob: {tiles.origin};" in csp
        assert f"connect-src 'self' {tiles.origin};" in csp
        config = map_server.json("GET", "/api/config")[1]
        assert config["map"] == {"tile_url": tiles.template, "attribution": TILE_ATTRIBUTION, "origin": tiles.origin}

        data = pg.evaluate("document.getElementById('route2d').data.map(t => [t.type, t.name, (t.lat || []).length])")
        names = [n for _, n, _ in data]
        assert {t for t, _, _ in data} == {"scattermap"}
        for name in ("GNSS track (truth)", "Dead-reckoned track", "Home (takeoff)", "replay return", "triangle return"):
            assert name in names, names
        # the landing cloud: every draw, and the CEP50 ring of each method (in metres, see the hover)
        clouds = {n: k for _, n, k in data if n.endswith(" landings")}
        assert clouds and all(k == 20 for k in clouds.values()), clouds
        assert any(n.endswith(" CEP50") for n in names)
        hover = pg.evaluate("document.getElementById('route2d').data.find(t => t.name.endsWith(' CEP50')).hovertemplate")
        assert re.search(r"within \d+\.\d m of home", hover), hover
        # a scale bar in metres, and the provider's credit line
        assert re.fullmatch(r"\d+ (m|km)", pg.locator("#route2d").get_attribute("data-scale"))
        assert TILE_ATTRIBUTION in pg.locator("#caption-2d").inner_text()
        assert pg.locator("#route2d canvas").count() >= 1   # MapLibre's WebGL canvas
        # the time cursor on the map: hover the time series, the drone's position is marked
        pg.locator("#timeseries").scroll_into_view_if_needed()
        x, y = pg.evaluate("""() => { const el = document.getElementById('timeseries'); const xa = el._fullLayout.xaxis;
            const r = el.getBoundingClientRect(); return [r.left + xa._offset + xa.l2p(150), r.top + el._fullLayout._size.t + 30]; }""")
        hover_until(pg, x, y, "() => document.getElementById('route2d').dataset.cursorTime")
        marked = pg.evaluate("""() => { const m = document.getElementById('route2d')._fullLayout.map._subplot.map;
            const d = m.getSource('homewind-time-cursor').serialize().data;
            return m.getLayer('homewind-time-cursor') ? (d.features || d.geojson?.features || []).length : -1; }""")
        assert marked == 1
        _check_requests(urls, map_server)
        assert pg.evaluate("window.__violations") == []
        pg.locator("#route-panel").scroll_into_view_if_needed()
        pg.screenshot(path=str(ARTEFACTS / "pilot-map-1280-route.png"))
    finally:
        check_page(pg, "pilot-map-1280")


def test_the_map_at_phone_width(browser, map_server):
    pg = open_page(browser, map_server, viewport=(390, 844))
    try:
        urls = _open_map(pg, map_server)
        box = pg.locator("#route2d").bounding_box()
        assert box["width"] <= 390 and box["height"] >= 300
        _check_requests(urls, map_server)
        pg.locator("#route-panel").scroll_into_view_if_needed()
        pg.screenshot(path=str(ARTEFACTS / "pilot-map-390-route.png"))
        pg.locator("#verdict").scroll_into_view_if_needed()
        pg.screenshot(path=str(ARTEFACTS / "pilot-map-390-top.png"))
    finally:
        check_page(pg, "pilot-map-390")


def test_a_flight_stored_without_its_location_has_no_map_and_says_why(browser, map_server):
    status, body = map_server.upload(SAMPLES / "steady" / "flight.csv", name="no-location.csv",
                                     fields={"strip_location": "true"})
    assert status == 201, body   # a different reading of the sample (stripped): a flight of its own
    assert body["flight"]["home"] is None and body["flight"]["local_start"] is None
    pg = open_page(browser, map_server)
    try:
        urls = _recorded(pg)
        open_flight(pg, body["flight"]["id"], QUERY)
        assert "strip_location" in pg.locator("#no-map").inner_text()
        assert pg.locator("#route2d").get_attribute("data-map") is None
        types = pg.evaluate("[...new Set(document.getElementById('route2d').data.map(t => t.type))]")
        assert types == ["scatter"]
        assert not [u for u in urls if u.startswith(map_server.tiles.origin)]
    finally:
        check_page(pg, "pilot-map-stripped")


def test_without_a_tile_url_there_is_no_map_and_no_other_origin(page):
    server = page.server
    assert server.json("GET", "/api/config")[1] == {"map": None}
    response = page.goto(server.base + "/")
    csp = response.headers["content-security-policy"]
    assert "img-src 'self' data: blob:;" in csp and "connect-src 'self';" in csp
    open_flight(page, server.sample("steady")["id"], QUERY)
    assert page.locator("#route2d").get_attribute("data-map") is None
    assert page.locator("#no-map").count() == 0
