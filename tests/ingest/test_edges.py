"""Issue 14 item 7, the ingest edges: spreadsheet semicolon saves, UTF-16 anemometer logs, numbers in
messages, duplicate column names. (Lines of spaces: tests/ingest/test_bounded_parsing.py.)"""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from homewind.errors import ParseError, number
from homewind.ingest import parse_flight_log
from homewind.ingest.trisonica import parse_trisonica
from tests.conftest import SAMPLES, TEST_DATA

STEADY = (SAMPLES / "steady" / "flight.csv").read_text().splitlines(keepends=True)[:300]


def semicolon_save(lines: list[str], decimal: str = ",") -> str:
    """What a spreadsheet in a decimal-comma locale saves: ';' between cells, ',' in numbers, CRLF."""
    out = io.StringIO()
    writer = csv.writer(out, delimiter=";", lineterminator="\r\n")
    for row in csv.reader(lines):
        writer.writerow([c.replace(".", decimal) if c.strip().lstrip("-").replace(".", "", 1).isdigit() else c
                         for c in row])
    return out.getvalue()


# -- semicolon-separated saves ---------------------------------------------------------------------

@pytest.mark.parametrize(("prefix", "decimal", "says"), [
    ("", ",", "semicolon-separated save with decimal commas"),
    ("sep=;\r\n", ".", "semicolon-separated save"),
])
def test_a_spreadsheet_semicolon_save_reads_as_the_original(prefix, decimal, says):
    original = parse_flight_log("".join(STEADY).encode(), "steady.csv")
    f = parse_flight_log((prefix + semicolon_save(STEADY, decimal)).encode(), "steady_excel.csv")
    assert f.samples == original.samples and f.dialect == "airdata"
    for field in ("t", "v_north", "v_east", "v_up", "height", "yaw", "lat", "lon", "pitch", "roll"):
        assert np.array_equal(getattr(f, field), getattr(original, field), equal_nan=True), field
    assert f.start_utc == original.start_utc
    assert any(says in w for w in f.warnings)


def test_a_column_mixing_decimal_commas_and_points_is_read():
    text = semicolon_save(STEADY).splitlines(keepends=True)
    text[5] = text[5].replace("48,2", "48.2", 1)  # one cell left with a point (typed in by hand)
    f = parse_flight_log("".join(text).encode(), "mixed.csv")
    assert f.lat[4] == pytest.approx(48.2)


def test_a_semicolon_file_whose_header_also_holds_commas_gets_a_specific_message():
    header = STEADY[0].replace(",", ";").replace("speed(mph);distance", "speed(mph),distance")
    e = _err((header + semicolon_save(STEADY[1:])).encode(), "excel.csv")
    assert e.file == "excel.csv" and e.line == 1
    assert "semicolon-separated" in e.message and "export it again with commas" in e.message
    assert "not a DJI flight-log CSV we know" not in e.message


def test_a_semicolon_save_through_a_column_mapping():
    text = "Seconds;Vx;Vy\r\n" + "".join(f"{k},2;1,5;-0,5\r\n" for k in range(20))
    f = parse_flight_log(text.encode(), "merged.csv", {"time": "Seconds", "v_north": "Vx", "v_east": "Vy"})
    assert f.samples == 20 and f.v_north[0] == 1.5 and f.v_east[0] == -0.5 and f.t[1] == pytest.approx(1.0)


def _err(data: bytes, name: str, mapping=None) -> ParseError:
    with pytest.raises(ParseError) as info:
        parse_flight_log(data, name, mapping)
    return info.value


# -- UTF-16 anemometer logs -------------------------------------------------------------------------

@pytest.mark.parametrize("fixture", ["iso_zone.txt", "logger.csv", "sentinels.txt"])
@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-be", "utf-8-sig"])
def test_a_utf16_anemometer_log_reads_as_its_utf8_original(fixture, encoding):
    text = (TEST_DATA / "trisonica" / fixture).read_text()
    original = parse_trisonica(text.encode(), fixture)
    data = text.encode(encoding)
    if encoding == "utf-16-be":
        data = b"\xfe\xff" + data  # the BOM a "Unicode (big-endian)" save writes
    log = parse_trisonica(data, fixture)
    assert log.samples == original.samples and log.samples_valid == original.samples_valid
    assert np.array_equal(log.t_utc, original.t_utc, equal_nan=True)
    assert np.array_equal(log.u, original.u, equal_nan=True) and np.array_equal(log.v, original.v, equal_nan=True)


def test_a_utf16_subtitle_file_is_still_refused_as_anemometer():
    data = (TEST_DATA / "realworld" / "dji_video.srt").read_text().encode("utf-16")
    with pytest.raises(ParseError) as info:
        parse_trisonica(data, "video.srt")
    assert "subtitle" in info.value.message


# -- numbers in messages ----------------------------------------------------------------------------

@pytest.mark.parametrize(("value", "text"), [
    (np.float64("inf"), "inf"), (-np.inf, "-inf"), (np.float32(2.5), "2.5"), (np.int64(7), "7"), (1e300, "1e+300"),
    (np.float64(4.4704e307), "4.4704e+307"), (0.1 + 0.2, "0.3"), (float("nan"), "NaN"), ("x", "x"), (None, "None"),
])
def test_number_formats_numpy_scalars_as_people_read_them(value, text):
    assert number(value) == text


def test_an_infinite_cell_is_named_as_inf_not_as_a_numpy_repr():
    lines = STEADY[:20]
    cells = lines[5].split(",")
    cells[11] = "inf"  # " xSpeed(mph)"
    lines = lines[:5] + [",".join(cells)] + lines[6:]
    e = _err("".join(lines).encode(), "inf.csv")
    assert "is inf, not a finite number" in e.message and "np." not in str(e)


# -- duplicate column names -------------------------------------------------------------------------

def _with_copy(lines: list[str], source: int, change=None) -> str:
    """The log with column ``source`` copied to the end (its header name too); ``change`` edits one copy cell."""
    out = []
    for k, ln in enumerate(lines):
        cells = ln.rstrip("\r\n").split(",")
        copy = cells[source]
        if change is not None and k == change[0]:
            copy = change[1]
        out.append(",".join(cells + [copy]) + "\n")
    return "".join(out)


def test_two_equal_copies_of_a_column_are_a_warning_naming_both_positions():
    f = parse_flight_log(_with_copy(STEADY, 11).encode(), "dup.csv")  # " xSpeed(mph)" is column 12
    assert any("columns 12 and 22 are both named 'xSpeed(mph)' and hold the same values: column 12 read" in w
               for w in f.warnings), f.warnings


def test_two_copies_that_differ_are_refused_naming_both_positions_and_the_line():
    e = _err(_with_copy(STEADY, 11, change=(40, "9.9")).encode(), "dup.csv")
    assert (e.line, e.column) == (41, " xSpeed(mph)")
    assert "columns 12 and 22 are both named 'xSpeed(mph)' and hold different values" in e.message
    assert "and 9.9)" in e.message


def test_a_duplicate_in_a_mapped_csv_follows_the_same_rule():
    head = "Seconds,Vx,Vy,Vx\n"
    same = head + "".join(f"{k},1,0,1\n" for k in range(10))
    f = parse_flight_log(same.encode(), "m.csv", {"time": "Seconds", "v_north": "Vx", "v_east": "Vy"})
    assert any("columns 2 and 4 are both named 'Vx'" in w for w in f.warnings)
    differ = head + "".join(f"{k},1,0,{1 if k < 6 else 2}\n" for k in range(10))
    e = _err(differ.encode(), "m.csv", {"time": "Seconds", "v_north": "Vx", "v_east": "Vy"})
    assert (e.line, e.column) == (8, "Vx") and "columns 2 and 4" in e.message


# -- a file cut off while it was written or copied ---------------------------------------------------

MINI2 = "airdata-robbrennan/mini-2-Sep-5th-2021-07-23PM-Flight-Airdata.csv"


@pytest.mark.parametrize("cut", [1_000_000, 1_000_003, 654_321])
def test_a_file_cut_inside_its_last_line_drops_that_line_and_says_so(realdata, cut):
    """The new-user trial: `head -c 1000000` of a real log was read whole, its cut last row included."""
    data = (realdata / MINI2).read_bytes()
    cut_data = data[:cut]
    whole_lines = cut_data[:cut_data.rfind(b"\n") + 1]   # the same file without its cut last line
    f = parse_flight_log(cut_data, "cut.csv")
    ref = parse_flight_log(whole_lines, "cut.csv")
    assert f.samples == ref.samples
    np.testing.assert_array_equal(f.t, ref.t)
    last_line = cut_data.count(b"\n") + 1
    said = [w for w in f.warnings if "looks cut off" in w]
    assert len(said) == 1 and said[0].startswith(f"line {last_line} has ")


def test_a_last_line_without_line_end_but_whole_is_kept():
    data = "".join(STEADY).rstrip("\r\n").encode()   # no final line end, every field there
    f = parse_flight_log(data, "steady.csv")
    assert f.samples == parse_flight_log("".join(STEADY).encode(), "steady.csv").samples
    assert not any("cut off" in w for w in f.warnings)


def test_gnss_messages_say_what_is_wrong_with_the_position(realdata):
    """A latitude of 95 is named at its line; renamed lat/lon columns are said to be missing, not 'no fix'."""
    lines = (realdata / MINI2).read_text().splitlines(keepends=True)
    row = lines[50].split(",")
    row[2] = "95.0"
    wild = parse_flight_log("".join([*lines[:50], ",".join(row), *lines[51:]]).encode(), "lat95.csv")
    said = [w for w in wild.warnings if "out of range" in w]
    assert said == [f"1 row(s) with a latitude or longitude out of range (first on line 51: lat 95, lon "
                    f"{number(float(row[3]))}) marked without a GNSS fix"]
    clean = parse_flight_log("".join(lines).encode(), "mini2.csv")
    assert int(wild.gnss_valid.sum()) == int(clean.gnss_valid.sum()) - 1   # that row only
    renamed = parse_flight_log((lines[0].replace("latitude,longitude", "lat,lon") + "".join(lines[1:])).encode(),
                               "renamed.csv")
    assert not renamed.gnss_valid.any()
    assert any(w.startswith("no row has a latitude and a longitude (the columns are missing or empty)")
               for w in renamed.warnings)


@pytest.mark.parametrize(("path", "dialect", "line"), [
    (MINI2, "airdata", 1),
    ("dji-txtlog2csv-p4p/test_drone_log.csv", "txtlog2csv", 1),
    ("flightreader-m300-excerpt/DJIFlightRecord_2023-11-01_14-04-35.head_excerpt.csv", "flightreader", 2),
])
def test_a_flight_log_given_as_the_anemometer_log_is_named_as_one(realdata, path, dialect, line):
    """The swapped files: not "the lines carry no timestamp", but what the file is and where it goes."""
    with pytest.raises(ParseError) as exc:
        parse_trisonica((realdata / path).read_bytes(), "tsm.txt")
    assert exc.value.line == line and f"this is a DJI flight log ({dialect} export)" in exc.value.message
