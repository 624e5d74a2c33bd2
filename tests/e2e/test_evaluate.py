"""Evaluate view in Chromium: methods ranked over the bundled samples, CSV export."""

from __future__ import annotations

import csv
import io

import pytest

from tests.e2e.helpers import wait_ready

pytestmark = pytest.mark.e2e


def test_evaluate_ranks_methods_over_samples(page):
    server = page.server
    ids = [server.sample(n)["id"] for n in ("steady", "gusty")]
    methods = "replay,wpm,lasso,triangle,triangle_retrace"
    page.goto(f"{server.base}/#/evaluate?flights={','.join(ids)}&methods={methods}&preset=physical&draws=8&seed=5")
    wait_ready(page, "evaluate")
    for i in ids:
        assert page.locator(f"#ef-{i}").is_checked()
    assert not page.locator("#em-bearing").is_checked()
    assert page.locator("#eval-train").input_value() == "library"
    page.click("#eval-run")
    page.locator("#pooled-table").wait_for()
    rows = page.locator("#pooled-table tbody tr")
    assert rows.count() == 5
    medians = [float(rows.nth(i).locator("td:nth-child(3)").inner_text()) for i in range(5)]
    assert medians == sorted(medians), "leaderboard is not ranked by median error"
    assert rows.nth(0).locator("td:first-child").inner_text() == "1"
    assert page.locator(".flight-result").count() == 2
    # lasso trained on the library is scored leave-one-flight-out, and says so
    assert "leave-one-flight-out" in page.locator("#pooled-table tr[data-method=lasso]").inner_text()
    assert "run=1" in page.url

    with page.expect_download() as dl:
        page.click("#eval-csv")
    text = open(dl.value.path(), encoding="utf-8").read()
    table = list(csv.DictReader(io.StringIO(text)))
    assert sum(r["scope"] == "pooled" for r in table) == 5
    assert sum(r["scope"] == "flight" for r in table) == 10
    pooled = {r["method"]: float(r["median_error_m"]) for r in table if r["scope"] == "pooled"}
    # the table shows one decimal; the CSV carries the full figures
    assert all(abs(a - b) <= 0.05 + 1e-9 for a, b in zip(sorted(pooled.values()), medians, strict=True))
    # finished_rate replaced arrived_rate; e/D is there for every row
    assert "arrived_rate" not in table[0]
    for r in table:
        assert 0.0 <= float(r["finished_rate"]) <= 1.0, r
        assert float(r["e_over_d_median"]) >= 0.0, r
    assert all(float(r["e_over_d_p90"]) >= float(r["e_over_d_median"]) for r in table if r["scope"] == "pooled")


def _column(page, table: str, header: str) -> list[str]:
    """The cells of one column of a table, by its header text."""
    col = page.locator(f"{table} thead th").all_inner_texts().index(header) + 1
    return page.locator(f"{table} tbody tr td:nth-child({col})").all_inner_texts()


def test_evaluate_over_every_moment_shows_e_over_d(page):
    server = page.server
    ids = [server.sample(n)["id"] for n in ("steady", "gusty")]
    page.goto(f"{server.base}/#/evaluate?flights={','.join(ids)}&methods=replay,triangle,flow&preset=physical&draws=4&seed=5")
    wait_ready(page, "evaluate")
    assert not page.locator("#eval-loss-sweep").is_checked()
    assert page.locator("#eval-instants").is_disabled()
    page.check("#eval-loss-sweep")
    # the moments default to the one defaults table's (the CLI's and the API's), not a number of the page's
    table = server.json("GET", "/api/presets")[1]["defaults"]["loss_sweep_instants"]
    assert table == 60
    assert page.locator("#eval-instants").input_value() == str(table)
    assert page.locator("#eval-loss-sweep-text").inner_text() == f"Every moment of each flight (loss sweep, {table} moments)"
    assert f"loss_sweep={table}" in page.url
    page.fill("#eval-instants", "12")
    page.press("#eval-instants", "Tab")
    assert page.locator("#eval-loss-sweep-text").inner_text() == "Every moment of each flight (loss sweep, 12 moments)"
    assert "loss_sweep=12" in page.url
    with page.expect_request("**/api/evaluate") as req:
        page.click("#eval-run")
    assert req.value.post_data_json["loss_sweep"] == 12
    page.locator("#pooled-table").wait_for()

    headers = page.locator("#pooled-table thead th").all_inner_texts()
    for h in ("e/D median", "e/D p90", "Moments ≤ 20 m", "Finished"):
        assert h in headers, headers
    medians = [float(v) for v in _column(page, "#pooled-table", "e/D median")]
    p90s = [float(v) for v in _column(page, "#pooled-table", "e/D p90")]
    assert len(medians) == 3 and all(0 <= m <= p for m, p in zip(medians, p90s, strict=True))
    # 12 moments per flight, two flights
    assert set(_column(page, "#pooled-table", "Moments")) == {"24"}
    # each flight's table is the per-moment summary
    for fid in ids:
        assert "e/D p90" in page.locator(f"#eval-table-{fid} thead").inner_text()
        assert set(_column(page, f"#eval-table-{fid}", "Moments")) == {"12"}

    with page.expect_download() as dl:
        page.click("#eval-csv")
    table = list(csv.DictReader(io.StringIO(open(dl.value.path(), encoding="utf-8").read())))
    pooled = {r["method"]: r for r in table if r["scope"] == "pooled"}
    shown = dict(zip(page.locator("#pooled-table tbody tr").evaluate_all("rs => rs.map(r => r.dataset.method)"), medians, strict=True))
    for m, r in pooled.items():
        assert abs(float(r["e_over_d_median"]) - shown[m]) <= 5e-4 + 1e-9
        assert r["instants"] == "24" and r["share_within_20m"] != ""
    assert sum(r["scope"] == "flight" for r in table) == 6
