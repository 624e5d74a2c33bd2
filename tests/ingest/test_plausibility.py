"""Issue 14 item 4: values no multirotor can reach are refused at their line, or dropped when isolated.

Before, a speed of 1e308 mph was accepted by the parser and broke the checks (SVD) and the simulator
(OverflowError); a time(millisecond) of 1e300 was reported as "time runs backwards" on the next line;
a 31-year jump in the clock was accepted. The property at the end is the point of it: whatever the
numbers, an accepted flight is inside the limits, so nothing after ingest can overflow on it.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homewind.core.forward import reconstruct
from homewind.errors import ParseError
from homewind.ingest import parse_flight_log
from homewind.ingest.plausible import (
    MAX_DURATION_S,
    MAX_GAP_S,
    MAX_HEIGHT_M,
    MAX_IMPLAUSIBLE_RUN,
    MAX_SPEED_MS,
)
from homewind.units import MPH_TO_MS

HEAD = ("time(millisecond),latitude,longitude,height_above_takeoff(feet), xSpeed(mph), ySpeed(mph), zSpeed(mph),"
        " compass_heading(degrees)\n")
COLS = {"t": 0, "height": 3, "x": 4, "y": 5, "z": 6}


def rows(n: int = 200, dt_ms: int = 100) -> list[list[str]]:
    return [[str(k * dt_ms), f"{47.5 + k * 1e-6:.7f}", "-122.6", "10", " 3", " 1", " 0", " 90"] for k in range(n)]


def text(table: list[list[str]]) -> bytes:
    return (HEAD + "".join(",".join(r) + "\n" for r in table)).encode()


def parse(table, name="p.csv"):
    return parse_flight_log(text(table), name)


def err(table, name="p.csv") -> ParseError:
    with pytest.raises(ParseError) as info:
        parse(table, name)
    return info.value


# -- isolated glitches are dropped with a warning --------------------------------------------------

@pytest.mark.parametrize(("col", "value", "says"), [
    ("x", "1e308", "' xSpeed(mph)' is 4.4704e+307 m/s"),
    ("z", "-1e9", "' zSpeed(mph) (negated: up)' is 447040000 m/s"),
    ("height", "1e300", "'height_above_takeoff(feet)' is 3.048e+299 m"),
    ("t", "1e300", "time(millisecond) is 1e+297 s"),
    ("t", "99999999", "time(millisecond) is 99999.999 s"),  # 28 h off, between two rows 0.1 s apart
])
def test_an_isolated_glitch_is_dropped_with_a_warning_naming_line_column_value(col, value, says):
    table = rows()
    table[120][COLS[col]] = value
    f = parse(table)
    assert f.samples == 199
    warning = next(w for w in f.warnings if "glitches" in w)
    assert "1 row(s)" in warning and "line 122" in warning and says.replace("'", "") in warning.replace("'", "")
    assert "np.float64" not in warning
    fwd = reconstruct(f)
    assert np.isfinite(fwd.drift_max_m) and fwd.path_length_m < 2 * 3.2 * MPH_TO_MS * f.duration_s


def test_a_few_glitches_in_short_runs_are_dropped():
    table = rows()
    for k in (20, 21, 22, 90, 150):
        table[k][COLS["x"]] = "9e99"
    f = parse(table)
    assert f.samples == 195 and any(w.startswith("5 row(s) with values no multirotor") for w in f.warnings)


def test_a_stray_first_row_an_hour_early_is_a_glitch():
    table = rows()
    table[0][COLS["t"]] = str(-5 * 3600 * 1000)
    f = parse(table)
    assert f.samples == 199 and f.duration_s == pytest.approx(19.8)


# -- more than glitches: refused at the first line -------------------------------------------------

def test_a_run_of_impossible_speeds_is_refused_at_its_first_line_and_column():
    table = rows()
    for k in range(50, 50 + MAX_IMPLAUSIBLE_RUN + 1):
        table[k][COLS["x"]] = "1e308"
    e = err(table)
    assert (e.line, e.column) == (52, " xSpeed(mph)")
    assert "4.4704e+307 m/s" in e.message and "multirotor" in e.message and "np.float64" not in e.message


def test_many_scattered_impossible_heights_are_refused():
    table = rows()
    for k in range(0, 200, 10):  # 20 rows of 200: more than 1 % and more than 10
        table[k][COLS["height"]] = str(MAX_HEIGHT_M / 0.3048 * 2)
    e = err(table)
    assert (e.line, e.column) == (2, "height_above_takeoff(feet)") and "|height| <= 10000 m" in e.message


def test_the_horizontal_speed_is_bounded_as_well_as_each_axis():
    table = rows()
    per_axis = 0.8 * MAX_SPEED_MS / MPH_TO_MS  # each axis inside, the norm 1.13x the limit
    for r in table:
        r[COLS["x"]] = r[COLS["y"]] = f"{per_axis:.1f}"
    e = err(table)
    assert e.line == 2 and "horizontal speed" in e.message


def test_a_31_year_jump_in_the_clock_is_refused_where_it_happens():
    table = rows()
    for r in table[100:]:
        r[COLS["t"]] = str(int(r[COLS["t"]]) + 31 * 365 * 86400 * 1000)
    e = err(table)
    assert (e.line, e.column) == (102, "time(millisecond)") and "31.0 years" in e.message and "Split" in e.message


def test_a_gap_over_an_hour_is_refused_and_a_half_hour_gap_is_not():
    for gap_s, refused in ((MAX_GAP_S + 60, True), (1800, False)):
        table = rows()
        for r in table[100:]:
            r[COLS["t"]] = str(int(r[COLS["t"]]) + int(gap_s * 1000))
        if refused:
            e = err(table)
            assert e.line == 102 and "1.0 h" in e.message
        else:
            assert parse(table).duration_s == pytest.approx(1800 + 19.9)


def test_a_log_longer_than_a_day_is_refused():
    table = rows(40, dt_ms=int(0.9 * MAX_GAP_S * 1000))  # 40 steps of 54 min: 35 h
    e = err(table)
    assert "more than the 24 h" in e.message and e.column == "time(millisecond)"
    assert MAX_DURATION_S == 24 * 3600


# -- airflow, clock --------------------------------------------------------------------------------

def test_impossible_airflow_in_a_merged_csv_is_an_invalid_sample():
    head = "Seconds,Vx,Vy,Vz,Alt,Yaw,Um,Vm\n"
    body = "".join(f"{k * 0.2:.1f},1,0,0,{100 + k * 0.01:.2f},0,{'1e300' if k == 7 else '-1.0'},0.5\n"
                   for k in range(50))
    f = parse_flight_log((head + body).encode(), "m.csv", {"time": "Seconds", "v_north": "Vx", "v_east": "Vy",
                                                           "v_up": "Vz", "height": "Alt", "yaw": "Yaw",
                                                           "airflow_right": "Um", "airflow_forward": "Vm"})
    assert f.samples == 50 and int(np.count_nonzero(~f.airflow_valid)) == 1
    assert any(w.startswith("airflow: 1 sample(s) beyond 150 m/s") for w in f.warnings)


def test_a_utc_start_outside_1990_2099_is_not_set():
    head = HEAD.replace("time(millisecond),", "time(millisecond),datetime(utc),")
    body = "".join(f"{k * 100},2150-01-01 00:00:{k // 10:02d},47.5,-122.6,10, 3, 1, 0, 90\n" for k in range(30))
    f = parse_flight_log((head + body).encode(), "future.csv")
    assert f.start_utc is None and any("2150-01-01, outside 1990-2099" in w for w in f.warnings)


# -- the property: an accepted flight is inside the limits -----------------------------------------

_VALUE = st.one_of(st.floats(-1e3, 1e3), st.sampled_from([1e308, -1e308, 1e300, 5e3, -4e4, 0.0]))


@settings(max_examples=150, deadline=None, derandomize=True)
@given(cells=st.lists(st.tuples(st.integers(0, 199), st.sampled_from(sorted(COLS)), _VALUE), max_size=25))
def test_whatever_the_numbers_an_accepted_flight_is_inside_the_limits(cells):
    table = rows()
    for k, col, value in cells:
        table[k][COLS[col]] = repr(value) if col != "t" else str(value * 1e6)
    try:
        f = parse(table)
    except ParseError as e:
        assert e.line is not None and "np.float64" not in str(e)
        return
    assert np.all(np.abs(f.v_north) <= MAX_SPEED_MS) and np.all(np.abs(f.v_east) <= MAX_SPEED_MS)
    assert np.all(np.hypot(f.v_north, f.v_east) <= MAX_SPEED_MS) and np.all(np.abs(f.v_up) <= MAX_SPEED_MS)
    assert np.all(np.abs(f.height) <= MAX_HEIGHT_M)
    assert np.all(np.diff(f.t) <= MAX_GAP_S) and f.duration_s <= MAX_DURATION_S
    assert np.isfinite(reconstruct(f).drift_max_m)


def test_an_anemometer_time_no_clock_shows_is_an_unreadable_time_not_the_end_of_the_log():
    from homewind.ingest.trisonica import parse_trisonica

    rows = ["epoch,U,V\n"] + [f"{1_700_000_000 + k * 0.2:.1f},1.0,2.0\n" for k in range(30)]
    rows[10] = "1e300,1.0,2.0\n"  # before: every record after it had "a clock going backwards"
    log = parse_trisonica("".join(rows).encode(), "a.csv")
    assert log.samples == 29 and log.samples_valid == 29 and any("a.csv:11:" in w for w in log.warnings)
