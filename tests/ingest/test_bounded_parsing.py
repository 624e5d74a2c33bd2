"""Issue 14 item 3: no input costs more than its size to read.

A row wider than the header is refused naming its file, line and the field where the extra cells
start, before pandas sees it (pandas would build every extra column for every row); rows far
shorter than a wide header likewise. The field counts come from one numpy pass
(``homewind.ingest.rowscan``), checked here against the ``csv`` module on generated text, across
chunk boundaries. The 25 M-cell file's peak memory is measured in a subprocess (``ru_maxrss``); no
wall-clock assertion anywhere.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homewind.errors import ParseError
from homewind.ingest import parse_flight_log, rowscan
from homewind.ingest.table import MAX_FREE_TEXT_EXTRA_FIELDS
from homewind.ingest.trisonica import parse_trisonica
from tests.conftest import REPO, TEST_DATA

HEAD = ("time(millisecond),datetime(utc),latitude,longitude,height_above_takeoff(feet), xSpeed(mph), ySpeed(mph),"
        " zSpeed(mph), compass_heading(degrees)\n")
WIDTH = 9


def airdata(n: int = 300) -> list[str]:
    return [HEAD] + [f"{k * 100},2026-05-14 09:30:{k // 10 % 60:02d},47.5,-122.6,10, 1, 2, 0, 90\n" for k in range(n)]


def err(data: bytes, name: str = "log.csv", mapping=None) -> ParseError:
    with pytest.raises(ParseError) as info:
        parse_flight_log(data, name, mapping)
    return info.value


# -- the scan agrees with the csv module --------------------------------------------------------------

_CELL = st.one_of(st.sampled_from(["", "1", " 3.3", "x"]), st.text("ab,\" ", max_size=6).map(
    lambda t: '"' + t.replace('"', '""') + '"'))
_LINE = st.lists(_CELL, min_size=1, max_size=12).map(",".join)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(lines=st.lists(_LINE, min_size=1, max_size=30), end=st.sampled_from(["\n", "\r\n", "\r"]),
       last_end=st.booleans(), width=st.integers(1, 10), chunk=st.integers(1, 17))
def test_the_scan_counts_fields_as_the_csv_module_does(lines, end, last_end, width, chunk):
    text = end.join(lines) + (end if last_end else "")
    fields = [max(1, len(next(csv.reader([ln])))) for ln in lines]  # a blank line is one empty field
    if not last_end and lines[-1] == "":
        fields = fields[:-1]  # nothing after the last line end: no row
    scan = rowscan.scan_rows(text.encode(), 0, width, chunk_bytes=chunk)  # tiny chunks: every boundary case
    assert scan.rows == len(fields)
    assert scan.wide_rows == sum(f > width for f in fields)
    assert scan.max_fields == max(fields, default=0)
    assert scan.padding == sum(max(width - f, 0) for f in fields)
    wide = [k for k, f in enumerate(fields) if f > width]
    assert scan.first_wide == (wide[0] if wide else None)


# -- wide rows -----------------------------------------------------------------------------------------

def test_25m_extra_cells_are_refused_at_their_line_in_memory_bounded_by_the_file(tmp_path):
    # 25 M extra cells on data row 50 (file line 52) of a 300-row log: a 50 MB file. Before issue 14
    # pandas built 25 M columns for every row (past 11 GB); measured here in a fresh process.
    lines = airdata()
    path = tmp_path / "wide.csv"
    with path.open("wb") as f:
        f.write("".join(lines[:51]).encode())
        f.write(lines[51].rstrip("\n").encode() + b",1" * 25_000_000 + b"\n")
        f.write("".join(lines[52:]).encode())
    size = path.stat().st_size
    probe = (
        "import json, resource, sys\n"
        "from homewind.errors import ParseError\n"
        "from homewind.ingest import read_flight_log\n"
        "before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "try:\n"
        "    read_flight_log(sys.argv[1]); out = {}\n"
        "except ParseError as e:\n"
        "    out = {'line': e.line, 'column': e.column, 'message': e.message}\n"
        "out['grew_kib'] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before\n"
        "print(json.dumps(out))\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO / "backend"), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", probe, str(path)], capture_output=True, text=True, env=env,
                          timeout=600, check=True)
    out = json.loads(done.stdout)
    assert (out["line"], out["column"]) == (52, str(WIDTH + 1)), out
    assert f"{25_000_000 + WIDTH} fields where the header has {WIDTH}" in out["message"]
    # the file's bytes themselves plus the scan's chunk temporaries (~75 MB at most): well under 4x
    assert out["grew_kib"] * 1024 < 4 * size, (out["grew_kib"], size)


def test_a_wide_row_through_a_column_mapping_is_refused_too():
    text = "Seconds,Vx,Vy\n" + "".join(f"{k},1,0\n" for k in range(10)) + "10,1,0,7,7\n"
    e = err(text.encode(), "m.csv", {"time": "Seconds", "v_north": "Vx", "v_east": "Vy"})
    assert (e.line, e.column) == (12, "4") and "after the last header column 'Vy'" in e.message


def test_a_quoted_delimiter_is_no_extra_field():
    lines = airdata(5)
    lines[3] = lines[3].replace("2026-05-14 09:30:00", '"2026-05-14, 09:30:00"')
    parse_flight_log("".join(lines).encode(), "q.csv")  # no error: the comma is inside quotes


def test_djiparsetxt_free_text_commas_are_bounded():
    lines = (TEST_DATA / "realworld" / "djiparsetxt.csv").read_text().splitlines(keepends=True)
    lines[10] = lines[10].rstrip("\n") + "," * (MAX_FREE_TEXT_EXTRA_FIELDS + 1) + "\n"
    e = err("".join(lines).encode(), "djiparsetxt.csv")
    assert e.line == 11 and e.column == "23" and f"more than the {MAX_FREE_TEXT_EXTRA_FIELDS} extra" in e.message


# -- short rows under a wide header ------------------------------------------------------------------

def test_rows_far_shorter_than_a_wide_header_are_refused_before_pandas_pads_them():
    # a 9 000-column header over 30 000 one-field rows: pandas padded 270 M cells (2.4 GB)
    head = HEAD.rstrip("\n") + "," + ",".join(f"c{i}" for i in range(9000)) + "\n"
    text = head + "".join(f"{k * 100}\n" for k in range(30000))
    e = err(text.encode(), "short.csv")
    assert e.line == 2 and "1 field(s) where the header has 9009" in e.message


def test_a_cut_off_last_row_and_blank_lines_are_still_fine_under_a_wide_header():
    head = HEAD.rstrip("\n") + "," + ",".join(f"c{i}" for i in range(3000)) + "\n"
    rows = airdata(50)[1:]
    rows = [r.rstrip("\n") + "," * 3000 + "\n" for r in rows]
    f = parse_flight_log((head + "".join(rows) + "\n" * 20 + "5000,2026").encode(), "wide_ok.csv")
    assert f.samples == 50


# -- lines of spaces ---------------------------------------------------------------------------------

@pytest.mark.parametrize("tail", ["   ", "   \n", "  \n\t \n", " ,  , ,\n"])
def test_trailing_lines_of_spaces_do_not_reject_the_file(tail):
    f = parse_flight_log(("".join(airdata(20)) + tail).encode(), "spaces.csv")
    assert f.samples == 20 and any("empty row(s) ignored" in w for w in f.warnings)


def test_a_cell_of_spaces_in_the_middle_is_an_empty_cell():
    lines = airdata(20)
    lines[5] = lines[5].replace(",10, 1,", ",   , 1,")
    e = err("".join(lines).encode())
    assert (e.line, e.column) == (6, "height_above_takeoff(feet)") and "empty" in e.message


# -- the anemometer readers --------------------------------------------------------------------------

ISO_LINE = "2026-05-14T09:30:{s:06.3f}Z S  06.55 D  241 U  05.73 V  03.17 W -00.04 T  18.02\n"


def test_an_anemometer_line_longer_than_any_record_is_an_invalid_sample_never_tokenised():
    lines = [ISO_LINE.format(s=k * 0.2) for k in range(50)]
    lines[10] = lines[10].rstrip("\n") + " U 1.0" * 1_000_000 + "\n"
    log = parse_trisonica("".join(lines).encode(), "long.txt")
    assert log.samples == 50 and log.samples_valid == 49
    assert any("long.txt:11: the line has" in w and "more than any TriSonica record" in w for w in log.warnings)


def test_an_anemometer_csv_row_wider_than_its_header_is_refused():
    rows = ["timestamp,U,V,W\n"] + [f"2026-05-14T09:30:{k:02d}.000Z,1.0,2.0,0.1\n" for k in range(30)]
    rows[7] = rows[7].rstrip("\n") + ",1" * 1_000_000 + "\n"
    with pytest.raises(ParseError) as info:
        parse_trisonica("".join(rows).encode(), "wide.csv")
    e = info.value
    assert (e.file, e.line, e.column) == ("wide.csv", 8, "5") and "after the last header column 'W'" in e.message
    rows[7] = '2026-05-14T09:30:06.000Z,1.0,2.0,"0,1"\n'  # a quoted comma is no extra cell
    assert parse_trisonica("".join(rows).encode(), "quoted.csv").samples == 30
