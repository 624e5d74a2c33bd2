"""Exports and the report: valid files (RFC 7946 GeoJSON, OGC KML 2.2), the request on screen travels, same numbers.

Validators: ``geojson_validator`` (structure, as geojsonhint does, and geometry validity)
plus the RFC 7946 rules it does not look at (§3.1.4 a LineString has two positions or
more, §7.1 a FeatureCollection carries no ``properties``), and the OGC KML 2.2 XML schema
shipped with ``fastkml`` (through lxml) plus ``fastkml``'s own parser.
"""

from __future__ import annotations

import csv
import io
import json
import re

import numpy as np
import pytest
from fastkml import KML, validator
from lxml import etree

from homewind.core.geo import latlon_to_north_east
from tests.api.conftest import sample_file, sample_ids

# The screen's request after a pilot moved α and β (and a simulator field): what must travel.
SCREEN = {"preset": "physical", "methods": ["replay", "wpm", "lasso", "triangle", "flow"], "alpha": 0.6, "beta": 0.4,
          "lasso_lambda": 0.05, "draws": 6, "seed": 11, "overrides": {"sigma_a": 0.3}}
LATLON_STEP_DEG = 1e-8  # the exports round lat/lon to 8 decimals
ROUTE_STEP_M = 1e-3  # routes are rounded to the millimetre (service/rescue.py)
# [m] projecting a [lon, lat] rounded to 1e-8° back to north/east: 1e-8° ≈ 1.1 mm, plus the route's own 1 mm
ROUND_TRIP_M = 0.003


def without_attitude(log: bytes) -> bytes:
    """The Airdata CSV without its pitch/roll columns: a log with no airflow at all (lasso cannot fly)."""
    rows = list(csv.reader(io.StringIO(log.decode())))
    keep = [i for i, name in enumerate(rows[0]) if name.strip() not in ("pitch(degrees)", "roll(degrees)")]
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows([[r[i] for i in keep] for r in rows if r])
    return out.getvalue().encode()


@pytest.fixture(scope="module")
def no_airflow(lib_client):
    r = lib_client.post("/api/flights", files={"log": ("bare.csv", without_attitude(sample_file("calm")))},
                        data={"name": "no airflow"})
    assert r.status_code == 201, r.text
    assert r.json()["flight"]["has_airflow"] is False
    return r.json()["flight"]["id"]


def rfc7946_problems(gj: dict) -> list[str]:
    """Rules of RFC 7946 that geojson_validator does not check."""
    problems = [f"FeatureCollection member {k!r} (§7.1)" for k in ("properties", "geometry", "coordinates") if k in gj]
    for i, f in enumerate(gj["features"]):
        if set(f) < {"type", "properties", "geometry"}:
            problems.append(f"feature {i}: a Feature has type, properties and geometry members (§3.2)")
        g = f["geometry"]
        if g is None:
            continue
        positions = g["coordinates"] if g["type"] == "LineString" else [g["coordinates"]]
        if g["type"] == "LineString" and len(positions) < 2:
            problems.append(f"feature {i}: a LineString needs two or more positions (§3.1.4)")
        for p in positions:
            if len(p) not in (2, 3) or not all(isinstance(x, int | float) and np.isfinite(x) for x in p):
                problems.append(f"feature {i}: position {p} is not 2-3 finite numbers (§3.1.1)")
            elif not (-180 <= p[0] <= 180 and -90 <= p[1] <= 90):
                problems.append(f"feature {i}: position {p} is not [lon, lat] in range (§4)")
    return problems


def assert_valid_geojson(gj: dict) -> None:
    import geojson_validator

    assert geojson_validator.validate_structure(gj) == {}
    geometry = geojson_validator.validate_geometries(
        gj, criteria_problematic=["3d_coordinates", "outside_lat_lon_boundaries", "crosses_antimeridian"])
    assert geometry["invalid"] == {} and geometry["problematic"] == {}, geometry
    assert rfc7946_problems(gj) == []


def assert_valid_kml(text: str) -> KML:
    root = etree.fromstring(text.encode())
    assert validator.validate(element=root) is True  # the OGC KML 2.2 schema (ogckml22.xsd)
    return KML.from_string(text.encode())


def placemarks(doc: KML) -> dict[str, object]:
    out = {}
    for folder in doc.features[0].features:
        for mark in folder.features:
            out[mark.name] = mark
    return out


def test_geojson_is_valid_rfc7946_and_heights_are_above_takeoff(lib_client):
    fid = sample_ids(lib_client)["gusty"]
    r = lib_client.get(f"/api/flights/{fid}/export", params={"format": "geojson", "request": json.dumps(SCREEN)})
    assert r.status_code == 200 and r.headers["content-type"].startswith("application/geo+json")
    gj = r.json()
    assert_valid_geojson(gj)
    assert "properties" not in gj and gj["homewind"]["request"] == SCREEN  # a foreign member (§6.1)
    flight = lib_client.app.state.homewind.library.load_flight(fid)
    gnss = next(f for f in gj["features"] if f["properties"]["route"] == "gnss")
    assert all(len(p) == 2 for p in gnss["geometry"]["coordinates"])  # no third coordinate: no ellipsoid height
    heights = gnss["properties"]["height_above_takeoff_m"]
    assert len(heights) == len(gnss["geometry"]["coordinates"]) == len(gnss["properties"]["t_s"])
    np.testing.assert_allclose(heights, np.round(flight.height[np.isfinite(flight.lat)], 2), atol=1e-9)
    assert "takeoff" in gj["homewind"]["heights"]


def test_a_method_without_a_route_is_omitted_with_the_reason(lib_client, no_airflow):
    r = lib_client.post(f"/api/flights/{no_airflow}/export/geojson", json={"draws": 2, "methods": ["lasso", "replay"]})
    gj = r.json()
    assert_valid_geojson(gj)
    lasso = next(f for f in gj["features"] if f["properties"].get("method") == "lasso")
    assert lasso["geometry"] is None and lasso["properties"]["feasible"] is False
    assert lasso["properties"]["omitted"].startswith("infeasible:") and "airflow" in lasso["properties"]["omitted"]
    replay = next(f for f in gj["features"] if f["properties"].get("method") == "replay")
    assert replay["geometry"]["type"] == "LineString"
    kml = assert_valid_kml(lib_client.post(f"/api/flights/{no_airflow}/export/kml",
                                           json={"draws": 2, "methods": ["lasso", "replay"]}).text)
    marks = placemarks(kml)
    assert marks["return: lasso"].geometry is None and "infeasible" in marks["return: lasso"].description
    assert marks["return: replay"].geometry is not None


def test_kml_is_valid_and_holds_every_route(lib_client):
    fid = sample_ids(lib_client)["steady"]
    r = lib_client.get(f"/api/flights/{fid}/export", params={"format": "kml", "request": json.dumps(SCREEN)})
    assert r.status_code == 200 and r.headers["content-type"].startswith("application/vnd.google-earth.kml+xml")
    assert r.headers["content-disposition"].endswith('.kml"')
    doc = assert_valid_kml(r.text)
    marks = placemarks(doc)
    expected = {"GNSS track", "dead-reckoned (no GNSS)", "home", "GNSS lost"} | {f"return: {m}" for m in SCREEN["methods"]}
    assert set(marks) == expected
    rescue = lib_client.post(f"/api/flights/{fid}/rescue", json=SCREEN).json()
    flight = lib_client.app.state.homewind.library.load_flight(fid)
    i0 = int(np.flatnonzero(flight.gnss_valid)[0])
    for entry in rescue["results"]:
        coords = np.array(marks[f"return: {entry['method']}"].geometry.coords)  # lon, lat, height above takeoff
        n, e = latlon_to_north_east(coords[:, 1], coords[:, 0], flight.lat[i0], flight.lon[i0])
        np.testing.assert_allclose(n, entry["route"]["north"], atol=ROUND_TRIP_M)
        np.testing.assert_allclose(e, entry["route"]["east"], atol=ROUND_TRIP_M)
        np.testing.assert_allclose(coords[:, 2], entry["route"]["up"], atol=0.005 + ROUTE_STEP_M)  # heights at 1 cm
    assert "relative to the ground" in doc.features[0].description


def test_screen_request_travels_to_every_export_and_the_report(lib_client):
    """Change α/β (and λ, σ_a, draws) as on screen: the files hold exactly /rescue's numbers for that request."""
    fid = sample_ids(lib_client)["gusty"]
    screen = lib_client.post(f"/api/flights/{fid}/rescue", json=SCREEN).json()
    default = lib_client.post(f"/api/flights/{fid}/rescue", json={k: v for k, v in SCREEN.items()
                                                                  if k not in ("alpha", "beta")}).json()
    by = {r["method"]: r for r in screen["results"]}
    assert by["wpm"]["landing_error_m"] != {r["method"]: r for r in default["results"]}["wpm"]["landing_error_m"]
    assert by["wpm"]["params"]["alpha"] == 0.6

    for how in ("get", "post"):
        if how == "get":
            text = lib_client.get(f"/api/flights/{fid}/export", params={"format": "csv", "request": json.dumps(SCREEN)}).text
            gj = lib_client.get(f"/api/flights/{fid}/export", params={"request": json.dumps(SCREEN)}).json()
        else:
            text = lib_client.post(f"/api/flights/{fid}/export/csv", json=SCREEN).text
            gj = lib_client.post(f"/api/flights/{fid}/export/geojson", json=SCREEN).json()
        rows = list(csv.DictReader(io.StringIO(text)))
        for method, r in by.items():
            mine = [row for row in rows if row["route"] == "return" and row["method"] == method]
            assert [float(x["north_m"]) for x in mine] == pytest.approx(r["route"]["north"], abs=ROUTE_STEP_M / 2)
            assert [float(x["t_s"]) for x in mine] == pytest.approx(r["route"]["t"], abs=ROUTE_STEP_M / 2)
        props = {f["properties"]["method"]: f["properties"] for f in gj["features"]
                 if f["properties"].get("route") == "return"}
        for method, r in by.items():
            for key in ("landing_error_m", "success_rate", "finished_rate", "e_over_d_median", "params", "note"):
                assert props[method][key] == r[key], (how, method, key)
        assert gj["homewind"]["bundle"]["request_resolved"]["alpha"] == 0.6

    page = lib_client.post(f"/api/flights/{fid}/report", json=SCREEN).text
    same = lib_client.get(f"/api/flights/{fid}/report", params={"request": json.dumps(SCREEN)}).text
    # what differs between two renderings: the bundle's timestamp (HTML-escaped) and plotly's random div ids
    strip = re.compile(r"&quot;created&quot;: &quot;[^&]+&quot;|[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")
    assert strip.sub("", page) == strip.sub("", same)
    for method, r in by.items():
        med, p95 = r["landing_error_m"]["median"], r["landing_error_m"]["p95"]
        assert f"<td>{method}</td><td>{med:.2f}</td><td>{p95:.2f}</td>" in page, method
        shares = "".join(f"<td>{100 * r['success_rate'][k]:.0f} %</td>" for k in ("5m", "10m", "20m"))
        finished = f"<td>{100 * r['finished_rate']:.0f} %</td><td>{'yes' if r['feasible'] else 'no'}</td>"
        assert shares + finished in page, method   # as the dashboard writes them, not 0.40 and True
    assert "<td>alpha</td><td>0.6</td>" in page and "<td>beta</td><td>0.4</td>" in page
    assert "<td>override sigma_a</td><td>0.3</td>" in page and "<td>draws</td><td>6</td>" in page


def test_report_plots_carry_the_dashboards_plotly_config(lib_client):
    fid = sample_ids(lib_client)["calm"]
    page = lib_client.get(f"/api/flights/{fid}/report", params={"request": json.dumps({"draws": 2})}).text
    configs = re.findall(r"Plotly\.newPlot\(\s*\"[^\"]+\",\s*\[.*?\],\s*\{.*?\},\s*(\{[^{}]*(?:\{[^{}]*\}[^{}]*)*\})",
                         page, flags=re.S)
    assert len(configs) == 3
    for text in configs:
        config = json.loads(text)
        assert config["displaylogo"] is False and config["showSendToCloud"] is False
        assert "sendDataToCloud" in config["modeBarButtonsToRemove"]


def test_flights_without_position_have_no_geojson_or_kml_but_csv(lib_client):
    r = lib_client.post("/api/flights", files={"log": ("calm.csv", sample_file("calm"))},
                        data={"strip_location": "true", "name": "stripped"})
    fid = r.json()["flight"]["id"]
    for fmt in ("geojson", "kml"):
        g = lib_client.post(f"/api/flights/{fid}/export/{fmt}", json={"draws": 1})
        assert g.status_code == 409 and "format=csv" in g.json()["error"]["message"], fmt
    c = lib_client.post(f"/api/flights/{fid}/export/csv", json={"draws": 1, "methods": ["replay"]})
    assert c.status_code == 200 and next(csv.DictReader(io.StringIO(c.text)))["lat_deg"] == ""
    lib_client.delete(f"/api/flights/{fid}")


def test_export_legacy_query_keys_still_work_and_win_over_request(lib_client):
    fid = sample_ids(lib_client)["calm"]
    legacy = lib_client.get(f"/api/flights/{fid}/export?format=csv&preset=paper&methods=replay&seed=2&draws=3")
    assert legacy.status_code == 200
    mixed = lib_client.get(f"/api/flights/{fid}/export", params={
        "format": "csv", "seed": 2, "draws": 3,
        "request": json.dumps({"preset": "paper", "methods": ["replay"], "seed": 9, "draws": 50})})
    assert mixed.text == legacy.text


CREATED = re.compile(r'"created":\s*"[^"]+"|&quot;created&quot;: &quot;[^&]+&quot;|<created>[^<]*</created>')
PLOTLY_IDS = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")


@pytest.mark.parametrize("sample", ["gusty", "calm"])
def test_an_export_after_the_rescue_reads_its_cached_result_and_holds_the_same_bytes(sample_library, make_client,
                                                                                   sample):
    """The dashboard exports what it shows: once /rescue answered, the export and the report read that
    result (X-Homewind-Cache: hit) instead of flying it again, and the files are the ones computed afresh
    (calm: LASSO crawls and times out, so the result has its None values too)."""
    client = make_client(sample_library)
    fid = sample_ids(client)[sample]
    req = {**SCREEN, "methods": ["replay", "wpm", "lasso", "bearing", "triangle", "triangle_retrace", "flow"]}
    asked = {"request": json.dumps(req)}

    def files() -> tuple[dict, set]:
        out, how = {}, set()
        for fmt in ("geojson", "csv", "kml"):
            r = client.get(f"/api/flights/{fid}/export", params={**asked, "format": fmt})
            assert r.status_code == 200, r.text
            out[fmt], _ = CREATED.subn("", r.text)
            how.add(r.headers["X-Homewind-Cache"])
        r = client.get(f"/api/flights/{fid}/report", params=asked)
        assert r.status_code == 200, r.text
        out["report"] = PLOTLY_IDS.sub("", CREATED.sub("", r.text))
        how.add(r.headers["X-Homewind-Cache"])
        return out, how

    fresh, how = files()
    assert how == {"miss"}
    shown = client.post(f"/api/flights/{fid}/rescue", json=req)
    assert shown.status_code == 200 and shown.headers["X-Homewind-Cache"] == "miss"
    cached, how = files()
    assert how == {"hit"}
    for fmt in fresh:
        assert cached[fmt] == fresh[fmt], fmt
