"""DJI flight-log CSV exports -> :class:`Flight` (Airdata, Litchi, PhantomHelp/FlightReader, TXTlogToCSV,
djiparsetxt, dji-log-parser).

Parsing is by column name (``columns.ROLES``), never by position, and units come
from the name's suffix (DESIGN §2.1). What each dialect contributes:

* Litchi shares Airdata's ``time(millisecond)`` and ``datetime(utc)`` but names the speeds
  ``velocityX/Y/Z`` and the height ``altitude`` (``columns.DIALECT_ROLES``); djiparsetxt writes
  dji-log-parser's unit-less metric names with TXTlogToCSV's ``CUSTOM.updateTime`` clock (read
  as a local clock without zone) and leaves commas unquoted in its free-text columns (rows
  longer than the header are counted in a warning, ``table.check_rows``);
* ``t`` [s] from the elapsed-time column (Airdata ``time(millisecond)``,
  ``OSD.flyTime [s]``, dji-log-parser ``OSD.flyTime``), never from a wall clock;
* ground velocity from ``xSpeed`` (north) / ``ySpeed`` (east), never ``speed(mph)``;
  ``v_up = −zSpeed`` (DJI z is positive down);
* yaw from ``OSD.yaw [360]``, ``OSD.yaw`` (−180..180) or ``compass_heading``, wrapped to [0, 360);
* attitude (optional) from Airdata ``pitch(degrees)``/``roll(degrees)`` or ``OSD.pitch``/
  ``OSD.roll`` (FlightReader, PhantomHelp, TXTlogToCSV and dji-log-parser write degrees, with or
  without a unit suffix), checked by :func:`homewind.ingest.attitude.clean_attitude`: DJI's own
  conventions are Homewind's (pitch negative nose down, roll positive right side down), so the
  values are kept as logged;
* DJI's wind estimate (optional) from FlightReader / PhantomHelp ``WEATHER.windSpeed`` and
  ``WEATHER.windDirection`` (or ``WEATHER.windRelativeDirection``), see
  :func:`homewind.ingest.attitude.dji_wind`;
* ``aircraft``: the model from ``OSD.droneType`` (or the summary blocks' droneType /
  aircraftName), the first usable value; see :mod:`homewind.ingest.aircraft`. Airdata
  exports have no such column (None);
* ``start_utc``: Airdata ``datetime(utc)`` has a 1 s resolution, so it is aligned with
  the elapsed time at the first row where the second changes (the tick happened
  between that row and the one before: we take the middle, error ≤ half a sample);
  dji-log-parser ``CUSTOM.dateTime`` is ISO UTC (rows still at 1970 before the first
  CUSTOM record are skipped). FlightReader (``CUSTOM.date [local]`` +
  12-hour ``CUSTOM.updateTime [local]``) and TXTlogToCSV (``CUSTOM.updateTime``)
  clocks are local without a zone: ``start_utc`` stays None unless the caller gives
  ``utc_offset_h``, and a warning shows the local start time.
"""

from __future__ import annotations

from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
import pandas as pd

from homewind.errors import ParseError
from homewind.flight import Flight
from homewind.ingest.aircraft import aircraft_columns, pick_aircraft
from homewind.ingest.assemble import assemble
from homewind.ingest.attitude import clean_attitude, dji_wind
from homewind.ingest.clocktext import clock_warnings, resolution_s
from homewind.ingest.columns import REQUIRED, ColumnName, Resolved, expected_names, resolve
from homewind.ingest.detect import Sniffed, normalise_encoding, not_a_flight_log, sniff
from homewind.ingest.table import Table, read_table

AIRDATA_CLOCK_STEP_S = 1.0  # Airdata and Litchi write their UTC clock to the second
DJI_CLOCK_STEP_S = 0.001  # the DJI tools and dji-log-parser write milliseconds
_LOCAL_FORMATS = ("%m/%d/%Y %I:%M:%S.%f %p", "%m/%d/%Y %I:%M:%S %p", "%m/%d/%Y %H:%M:%S.%f", "%m/%d/%Y %H:%M:%S")


def parse_dji_csv(data: bytes, name: str, *, utc_offset_h: float | None = None) -> Flight:
    """Parse a DJI flight-log CSV export (bytes) into a Flight (SI units, DESIGN §1).

    ``name`` is the file name shown in errors. ``utc_offset_h`` [h] is the zone of a
    local wall clock (FlightReader, TXTlogToCSV; UTC = local − offset); without it
    those dialects get ``start_utc = None``. Raises :class:`ParseError` (or
    :class:`RawFlightRecordError` for a raw DJI record) on bad input.
    """
    data = normalise_encoding(data)
    sniffed = sniff(data, name)
    if sniffed.dialect is None:
        raise not_a_flight_log(data, name, sniffed)
    return parse_sniffed(data, name, sniffed, utc_offset_h=utc_offset_h)


def read_dji_csv(path: str | Path, *, utc_offset_h: float | None = None) -> Flight:
    """Read a DJI flight-log CSV file; see :func:`parse_dji_csv`."""
    path = Path(path)
    return parse_dji_csv(path.read_bytes(), path.name, utc_offset_h=utc_offset_h)


def parse_sniffed(data: bytes, name: str, sniffed: Sniffed, *, utc_offset_h: float | None = None) -> Flight:
    """Parse a CSV whose header :func:`~homewind.ingest.detect.sniff` recognised as a DJI dialect."""
    dialect = sniffed.dialect or "airdata"
    roles: dict[str, Resolved] = {}
    for role in REQUIRED + ("lat", "lon", "utc", "local_clock", "local_date"):
        found = resolve(sniffed.columns, role, dialect)
        if found is not None:
            roles[role] = found
        elif role in REQUIRED:
            raise ParseError(
                name,
                f"no {role.replace('_', ' ')} column: expected one of {expected_names(role, dialect)} "
                f"({dialect} dialect)",
                line=sniffed.header_line,
            )
    warnings: list[str] = []
    extras = _extra_roles(sniffed.columns, roles, warnings)
    numeric_roles = [r for r in REQUIRED + ("lat", "lon") + extras["lenient"] if r in roles]
    text_roles = [r for r in ("utc", "local_clock", "local_date") if r in roles]
    text = {r: roles[r].column for r in text_roles}
    text.update(aircraft_columns(sniffed.columns))  # read with the clocks: no extra pass
    table = read_table(
        data,
        name,
        sniffed.header_line,
        sniffed.header_offset,
        numeric={r: roles[r].column for r in numeric_roles},
        text=text,
        required=REQUIRED,
        lenient=extras["lenient"],
        full_text={r: roles[r].column for r in extras["full_text"]},
        columns=sniffed.columns,
        # djiparsetxt leaves commas unquoted in its free-text columns: rows a little wider than the header
        free_text_commas=dialect == "djiparsetxt",
        delimiter=sniffed.delimiter,
        decimal=sniffed.decimal,
    )
    n = table.rows
    col = table.numeric
    factor = roles["time"].factor
    # divide by 1000 rather than multiply by 0.001: 700 ms is then exactly 0.7 s
    t = col["time"] / round(1.0 / factor) if factor < 1.0 else col["time"] * factor
    lat = col["lat"] if "lat" in col else np.full(n, np.nan)
    lon = col["lon"] if "lon" in col else np.full(n, np.nan)
    warnings = list(table.warnings) + warnings
    epoch = _clock(dialect, table, sniffed.header_line, t, utc_offset_h, warnings, roles) if n else None
    with np.errstate(over="ignore"):  # 1e308 ft overflows: assemble() reports the line
        converted = {r: col[r] * roles[r].factor for r in ("v_north", "v_east", "v_down", "height", "yaw")}
    attitude, attitude_columns = _attitude(roles, table, warnings)
    wind = _dji_wind(roles, table, sniffed.header_line, converted["yaw"], warnings)
    return assemble(
        name,
        dialect,
        t=t,
        lines=table.lines,
        v_north=converted["v_north"],
        v_east=converted["v_east"],
        v_up=0.0 - converted["v_down"],  # 0.0 - x: no -0.0 for a hover
        height=converted["height"],
        yaw=converted["yaw"],
        lat=lat,
        lon=lon,
        warnings=warnings,
        epoch_at_t0=epoch,
        time_column=roles["time"].column.raw,
        aircraft=pick_aircraft(table.text),
        attitude=attitude,
        attitude_columns=attitude_columns,
        dji_wind=wind,
        columns={"v_north": roles["v_north"].column.raw, "v_east": roles["v_east"].column.raw,
                 "v_up": f"{roles['v_down'].column.raw} (negated: up)", "height": roles["height"].column.raw,
                 "yaw": roles["yaw"].column.raw},
    )


def _label(column: ColumnName) -> str:
    """A header cell as the user reads it (no padding, no quotes)."""
    return column.raw.strip().strip('"').strip()


def _extra_roles(columns: list[ColumnName], roles: dict[str, Resolved], warnings: list[str]) -> dict:
    """Resolve the optional attitude and DJI-wind columns into ``roles`` (in place).

    Returns the lenient numeric roles and the full-text roles to read. A pitch without a roll
    (or the reverse) is no attitude: the tilt needs both, and a warning says which is missing.
    """
    found = {r: resolve(columns, r) for r in ("pitch", "roll", "dji_wind_speed", "dji_wind_direction",
                                               "dji_wind_relative")}
    lenient: list[str] = []
    full_text: list[str] = []
    if found["pitch"] is not None and found["roll"] is not None:
        roles["pitch"], roles["roll"] = found["pitch"], found["roll"]
        lenient += ["pitch", "roll"]
    elif found["pitch"] is not None or found["roll"] is not None:
        have = found["pitch"] or found["roll"]
        missing = "roll" if found["pitch"] is not None else "pitch"
        warnings.append(f"{_label(have.column)} has no {missing} column beside it: attitude not used")
    if found["dji_wind_speed"] is not None and (found["dji_wind_direction"] or found["dji_wind_relative"]):
        roles["dji_wind_speed"] = found["dji_wind_speed"]
        lenient.append("dji_wind_speed")
        for r in ("dji_wind_direction", "dji_wind_relative"):
            if found[r] is not None:
                roles[r] = found[r]
                full_text.append(r)
    return {"lenient": tuple(lenient), "full_text": tuple(full_text)}


def _attitude(roles: dict[str, Resolved], table: Table,
              warnings: list[str]) -> tuple[tuple[np.ndarray, np.ndarray] | None, tuple[str, ...]]:
    """Pitch and roll [deg] of the table, checked (None when absent or refused) and the columns used."""
    if "pitch" not in table.numeric:
        return None, ()
    with np.errstate(over="ignore", invalid="ignore"):
        pitch = table.numeric["pitch"] * roles["pitch"].factor
        roll = table.numeric["roll"] * roles["roll"].factor
    names = (_label(roles["pitch"].column), _label(roles["roll"].column))
    pitch, roll, notes = clean_attitude(pitch, roll, *names, coerced=table.coerced)
    warnings.extend(notes)
    if pitch is None or roll is None:
        return None, ()
    return (pitch, roll), names


def _dji_wind(roles: dict[str, Resolved], table: Table, header_line: int, yaw: np.ndarray,
              warnings: list[str]) -> tuple[np.ndarray, np.ndarray] | None:
    """DJI's wind estimate (north, east) [m/s] "blowing towards", or None when the export has none."""
    if "dji_wind_speed" not in table.numeric:
        return None
    with np.errstate(over="ignore", invalid="ignore"):
        speed = table.numeric["dji_wind_speed"] * roles["dji_wind_speed"].factor
    if table.coerced.get("dji_wind_speed"):
        warnings.append(f"{_label(roles['dji_wind_speed'].column)}: {table.coerced['dji_wind_speed']} cell(s) "
                        f"that are not finite numbers set to NaN")
    cells = {r: table.full_text_at(r, header_line) if r in table.full_text else None
             for r in ("dji_wind_direction", "dji_wind_relative")}
    north, east, notes = dji_wind(speed, cells["dji_wind_direction"], cells["dji_wind_relative"], yaw)
    warnings.extend(notes)
    if north is None or east is None:
        return None
    return north, east


def _first_change(values: np.ndarray) -> int | None:
    """Index of the first row whose (non-empty) clock text differs from the row before."""
    if values.size < 2:
        return None
    same = values[1:] == values[:-1]
    idx = np.flatnonzero(~same.astype(bool))
    return int(idx[0]) + 1 if idx.size else None


def _clock(
    dialect: str, table: Table, header_line: int, t: np.ndarray, utc_offset_h: float | None, warnings: list[str],
    roles: dict[str, Resolved],
) -> float | None:
    """UTC [s since epoch] at logged t = 0, or None; explains itself in ``warnings`` (including a clock
    a spreadsheet made ambiguous or coarse, :mod:`homewind.ingest.clocktext`)."""
    text = table.text
    steps = np.diff(t)
    steps = steps[np.isfinite(steps) & (steps > 0)]
    step = float(np.median(steps)) if steps.size else 0.0
    try:
        if dialect in ("airdata", "litchi") and "utc" in text:
            values, pos = table.text_at("utc", header_line)
            if pos.size == 0:
                return None
            warnings.extend(clock_warnings(_label(roles["utc"].column), values, step, AIRDATA_CLOCK_STEP_S))
            fine = resolution_s(values)
            if fine is not None and fine < AIRDATA_CLOCK_STEP_S:  # Litchi writes milliseconds: no tick to find
                return pd.Timestamp(str(values[0]), tz="UTC").timestamp() - t[pos[0]]
            k = _first_change(values)
            if k is None:
                warnings.append("datetime(utc) does not change near the start: start time known to ±1 s only")
                return pd.Timestamp(str(values[0]), tz="UTC").timestamp() - t[pos[0]]
            stamp = pd.Timestamp(str(values[k]), tz="UTC")
            # the second ticked between rows k-1 and k: take the middle of that interval
            return stamp.timestamp() - 0.5 * (t[pos[k]] + t[pos[k - 1]])
        if dialect == "dji-log-parser" and "utc" in text:
            values, pos = table.text_at("utc", header_line)
            warnings.extend(clock_warnings(_label(roles["utc"].column), values, step, DJI_CLOCK_STEP_S))
            stamps = pd.to_datetime(pd.Series(values, dtype=object), utc=True, errors="coerce", format="ISO8601")
            ok = np.flatnonzero((stamps.dt.year >= 2000).fillna(False).to_numpy(dtype=bool))
            if ok.size == 0:
                warnings.append("CUSTOM.dateTime has no valid UTC time: start time not set")
                return None
            k = int(ok[0])
            return stamps.iloc[k].timestamp() - t[pos[k]]
        if "local_clock" in text:
            values, _ = table.text_at("local_clock", header_line)
            warnings.extend(clock_warnings(_label(roles["local_clock"].column), values, step, DJI_CLOCK_STEP_S))
            local = _local_start(table, header_line, t)
            if local is None:
                warnings.append("the local wall clock could not be read: start time not set")
                return None
            if utc_offset_h is None:
                warnings.append(
                    f"the log's clock is local time without a zone (starts {local:%Y-%m-%d %H:%M:%S.%f}"[:-3]
                    + " local): start_utc not set; give the clock's UTC offset (--utc-offset, the upload's "
                    "utc_offset_h) to know it, e.g. to align an anemometer by time"
                )
                return None
            return (local - timedelta(hours=utc_offset_h)).replace(tzinfo=UTC).timestamp() - float(t[0])
    except (ValueError, TypeError, OverflowError, OSError, IndexError, pd.errors.OutOfBoundsDatetime):
        warnings.append("the log's clock could not be read: start time not set")
    return None


def _local_start(table: Table, header_line: int, t: np.ndarray) -> datetime | None:
    """Naive local time of the first kept row (the wall clock moved back by the elapsed time)."""
    clock, pos = table.text_at("local_clock", header_line)
    if pos.size == 0:
        return None
    k = _first_change(clock) or 0
    if "local_date" in table.text:
        dates, _ = table.text_at("local_date", header_line)
        stamp = f"{dates[k]} {clock[k]}".strip()
        for fmt in _LOCAL_FORMATS:
            try:
                value = datetime.strptime(stamp, fmt)
                break
            except ValueError:
                continue
        else:
            return None
    else:
        value = pd.Timestamp(str(clock[k]).replace("/", "-")).to_pydatetime()
    return value - timedelta(seconds=float(t[pos[k]] - t[0]))
