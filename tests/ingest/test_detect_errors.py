"""Bad input is normal input: each refusal names the file, the 1-based line and the column."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from homewind.errors import ParseError, RawFlightRecordError
from homewind.ingest import parse_flight_log
from homewind.ingest.detect import detect_dialect, sniff

HEAD = "time(millisecond),latitude,longitude,height_above_takeoff(feet), xSpeed(mph), ySpeed(mph), zSpeed(mph), compass_heading(degrees)\n"
ROW = "{t},47.5,-122.6,10, 1, 2, 0, 90\n"


def airdata(n=5, start=0):
    return HEAD + "".join(ROW.format(t=(start + i) * 100) for i in range(n))


def err(data, name="log.csv") -> ParseError:
    with pytest.raises(ParseError) as info:
        parse_flight_log(data if isinstance(data, bytes) else data.encode(), name)
    return info.value


def test_empty_file():
    e = err(b"")
    assert "empty" in e.message and e.file == "log.csv"
    assert "empty" in err(b"  \n\n ").message


def test_binary_junk():
    assert "binary" in err(bytes(range(256)) * 4).message


def test_fake_raw_record_header_is_refused_as_raw():
    data = struct.pack("<QHB", 300, 20, 12) + b"\x00" * 400
    e = err(data, "DJIFlightRecord_x.txt")
    assert isinstance(e, RawFlightRecordError) and "version 12" in e.message and "encrypted" not in e.message


def test_html_page():
    e = err(b"<!DOCTYPE html><html><body>Airdata login</body></html>")
    assert "HTML" in e.message


def test_header_only_is_too_few_rows():
    e = err(HEAD)
    assert "at least 2" in e.message


def test_one_row_is_too_few():
    assert "at least 2" in err(airdata(1)).message


def test_missing_needed_column_names_it():
    text = HEAD.replace(" ySpeed(mph),", " speed(mph),") + ROW.format(t=0) + ROW.format(t=100)
    e = err(text)
    assert e.line == 1 and "east" in e.message and "ySpeed(mph)" in e.message


def test_unknown_unit_is_a_missing_column():
    e = err(HEAD.replace("xSpeed(mph)", "xSpeed(furlongs)") + ROW.format(t=0) + ROW.format(t=100))
    assert "north" in e.message


def test_non_numeric_value_line_and_column():
    lines = airdata(5).splitlines(keepends=True)
    lines[3] = lines[3].replace(" 1, 2,", " fast, 2,")  # data row 3 = file line 4
    e = err("".join(lines))
    assert (e.line, e.column) == (4, " xSpeed(mph)")
    assert "'fast'" in e.message


def test_line_numbers_count_the_sep_line():
    head = "sep=,\nCUSTOM.updateTime [local],OSD.flyTime [s],OSD.latitude,OSD.longitude,OSD.height [ft],OSD.xSpeed [MPH],OSD.ySpeed [MPH],OSD.zSpeed [MPH],OSD.yaw\n"
    rows = ["1:00:00.00 PM,0.0,0,0,0,0,0,0,0\n", "1:00:00.10 PM,0.1,0,0,0,0,x,0,0\n"]
    e = err(head + "".join(rows))
    assert (e.line, e.column) == (4, "OSD.ySpeed [MPH]")


def test_inf_in_required_column():
    lines = airdata(5).splitlines(keepends=True)
    lines[2] = lines[2].replace(" 2, 0,", "inf, 0,")
    e = err("".join(lines))
    assert (e.line, e.column) == (3, " ySpeed(mph)") and "finite" in e.message


def test_empty_cell_in_the_middle_is_an_error():
    lines = airdata(5).splitlines(keepends=True)
    lines[2] = lines[2].replace(",10, 1,", ",, 1,")
    e = err("".join(lines))
    assert (e.line, e.column) == (3, "height_above_takeoff(feet)") and "empty" in e.message


def test_truncated_last_row_is_dropped_with_a_warning():
    text = airdata(5) + "500,47.5,-122.6,1"
    f = parse_flight_log(text.encode(), "cut.csv")
    assert f.samples == 5
    assert any(w.startswith("line 7 has 4 of the header's") and "looks cut off" in w for w in f.warnings)
    # with a line end, the short last row is still dropped for its missing cells
    f = parse_flight_log((text + "\n").encode(), "cut.csv")
    assert f.samples == 5 and any("line 7 is incomplete" in w for w in f.warnings)


def test_blank_and_comma_only_rows_are_dropped_and_counted():
    lines = airdata(4).splitlines(keepends=True)
    text = "".join(lines[:3]) + "\n,,,,,,,\n" + "".join(lines[3:])
    f = parse_flight_log(text.encode(), "blank.csv")
    assert f.samples == 4 and any("2 empty row(s)" in w for w in f.warnings)


def test_two_swapped_rows_are_put_back_in_order():
    # issue 10: an isolated swap (one record before the one that precedes it) is local disorder,
    # put right with a warning naming the line, not a refused log (tests/ingest/test_real_world.py
    # has the team-made fixture)
    lines = airdata(5).splitlines(keepends=True)
    lines[4], lines[3] = lines[3], lines[4]
    f = parse_flight_log("".join(lines).encode(), "log.csv")
    assert f.samples == 5 and np.all(np.diff(f.t) > 0)
    assert any("out of time order" in w and "line 5" in w for w in f.warnings)


def test_time_running_backwards():
    # a spliced log: the second half starts again from 0 s, far beyond any local swap
    e = err(airdata(30) + "".join(ROW.format(t=i * 100) for i in range(30)))
    assert e.line == 32 and e.column == "time(millisecond)" and "backwards" in e.message


def test_a_row_wider_than_the_header_is_refused_naming_where_the_extra_cells_start():
    # issue 14: was tolerated (pandas then built every extra column for every row: a bounded read needs
    # the rule); the djiparsetxt exception is in tests/ingest/test_real_world.py
    text = airdata(3) + "300,47.5,-122.6,10, 1, 2, 0, 90,extra,cells\n"
    e = err(text, "r.csv")
    assert (e.file, e.line, e.column) == ("r.csv", 5, "9")
    assert "10 fields where the header has 8" in e.message and "compass_heading(degrees)" in e.message


def test_unrecognised_csv():
    e = err("a,b,c\n1,2,3\n4,5,6\n")
    assert e.line == 1 and "not a DJI flight-log CSV" in e.message


def test_unsupported_separator():
    assert "separator '|' is not supported" in err("sep=|\n" + airdata(3)).message
    assert "sep=; but the header holds no ';'" in err("sep=;\n" + airdata(3)).message


def test_error_dict_has_file_line_column():
    lines = airdata(3).splitlines(keepends=True)
    lines[1] = lines[1].replace(" 90", " north")
    d = err("".join(lines), "up.csv").to_dict()
    assert d["file"] == "up.csv" and d["line"] == 2 and d["column"] == " compass_heading(degrees)"


@pytest.mark.parametrize(
    "header,dialect",
    [
        ("time(millisecond),latitude, xSpeed(mph)", "airdata"),
        ("CUSTOM.dateTime,OSD.flyTime,OSD.xSpeed", "dji-log-parser"),
        ("CUSTOM.updateTime,OSD.flyTime [s],OSD.xSpeed [m/s]", "txtlog2csv"),
        ("CUSTOM.date [local],CUSTOM.updateTime [local],OSD.flyTime [s]", "flightreader"),
        ("OSD.flyTime [s],OSD.xSpeed [MPH],OSD.yaw [360]", "flightreader"),
        ("Seconds,Vx,Vy", None),
    ],
)
def test_detect_dialect(header, dialect):
    assert sniff((header + "\n1,2,3\n").encode(), "h.csv").dialect == dialect
    cols = sniff((header + "\n").encode(), "h.csv").columns
    assert detect_dialect(cols) == dialect


def test_utf16_with_bom_is_read():
    f = parse_flight_log(airdata(4).encode("utf-16"), "unicode.csv")
    assert f.dialect == "airdata" and f.samples == 4


def test_cr_only_line_ends():
    assert parse_flight_log(airdata(4).replace("\n", "\r").encode(), "mac.csv").samples == 4


def test_tab_separated_is_explained():
    assert "tab-separated" in err(airdata(3).replace(",", "\t")).message


def test_unterminated_quote_names_where_it_starts():
    lines = airdata(4).splitlines(keepends=True)
    lines[2] = lines[2].replace(" 1, 2,", ' "1, 2,')
    e = err("".join(lines))
    assert e.line == 3 and e.column == " xSpeed(mph)"

