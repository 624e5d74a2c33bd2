"""Turn parsed columns into a :class:`Flight`: time base, duplicates, GNSS fixes, yaw wrap.

Shared by the DJI parsers and the mapped (research CSV) parser so that every
dialect obeys the same rules (DESIGN §1, §2.1):

* ``t`` [s] from the first kept sample; rows whose timestamp equals the previous
  one are dropped (the first is kept) and counted in a warning; gaps and
  irregular spacing are kept as they are (never resampled);
* rows that are only locally out of time order (a genuine Airdata export of a Mavic Pro has one
  record at 779.5 s followed by one at 779.4 s, their positions confirming the swap) are put
  back in time order with a warning naming the first line: each row moves by at most
  :data:`MAX_REORDER_SHIFT` places and at most :data:`MAX_REORDER_SHARE` of the rows move;
* time running backwards otherwise is an error naming the line (a spliced or reversed log
  would dead-reckon nonsense);
* values no multirotor can reach (speed, height, time, gaps; :mod:`homewind.ingest.plausible`)
  are refused naming the line and column, or dropped with a warning when they are isolated
  glitches; a UTC start outside 1990-2099 is not set;
* ``lat = lon = 0`` (rows before the first fix), empty or out-of-range
  coordinates -> NaN and ``gnss_valid`` False;
* yaw wrapped to [0, 360) degrees;
* the optional attitude (pitch, roll [deg], already checked by
  :func:`homewind.ingest.attitude.clean_attitude`) and DJI's wind estimate (north, east [m/s])
  follow the same rows.
"""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np

from homewind.errors import ParseError, number
from homewind.flight import AirflowMeta, Flight
from homewind.ingest.plausible import check_span, clean_speeds, plausible_rows

MIN_ROWS = 2
# Local disorder that is put right rather than refused: a row may sit at most this many places
# from where its time puts it (an adjacent swap is 1), and at most this share of the rows (but
# always a few, MIN_REORDER_ALLOWED) may be out of place. A spliced log (a second flight
# appended, a block moved) moves rows by hundreds of places and is still refused.
MAX_REORDER_SHIFT = 2
MAX_REORDER_SHARE = 0.01
MIN_REORDER_ALLOWED = 10
# A log's UTC start must lie in this range, else it is not set (with a warning): no GNSS-era multirotor
# log starts before 1990 (DJI's first flight controller shipped in 2010), and MAX_ABS_TIME_S' 2100.
MIN_START_UTC = datetime(1990, 1, 1, tzinfo=UTC)
MAX_START_UTC = datetime(2100, 1, 1, tzinfo=UTC)


def _local_order(t: np.ndarray) -> np.ndarray | None:
    """The permutation that sorts ``t`` when its disorder is local (module docstring), else None."""
    if not np.any(np.diff(t) < 0):
        return None
    order = np.argsort(t, kind="stable")
    shift = np.abs(order - np.arange(order.size))
    allowed = max(MIN_REORDER_ALLOWED, int(MAX_REORDER_SHARE * order.size))
    if shift.max() > MAX_REORDER_SHIFT or np.count_nonzero(shift) > allowed:
        return None
    return order


def assemble(
    name: str,
    dialect: str,
    *,
    t: np.ndarray,
    lines: np.ndarray,
    v_north: np.ndarray,
    v_east: np.ndarray,
    v_up: np.ndarray,
    height: np.ndarray,
    yaw: np.ndarray,
    lat: np.ndarray,
    lon: np.ndarray,
    warnings: list[str],
    epoch_at_t0: float | None = None,
    airflow: tuple[np.ndarray, np.ndarray] | None = None,
    airflow_meta: AirflowMeta | None = None,
    time_column: str | None = None,
    aircraft: str | None = None,
    attitude: tuple[np.ndarray, np.ndarray] | None = None,
    attitude_columns: tuple[str, ...] = (),
    dji_wind: tuple[np.ndarray, np.ndarray] | None = None,
    columns: dict[str, str] | None = None,
) -> Flight:
    """Build the Flight. ``t`` [s] as logged (any origin); ``epoch_at_t0`` [s since the UNIX
    epoch] is the UTC time of logged ``t = 0`` when known. Velocities [m/s] (``v_up`` positive
    up), ``height`` [m], ``yaw`` [deg], ``lat``/``lon`` [deg]; ``airflow`` = (north, east) [m/s];
    ``aircraft`` the model the log (or the mapping) names, copied to ``Flight.aircraft``;
    ``attitude`` = (pitch, roll) [deg] with the ``attitude_columns`` it came from; ``dji_wind``
    = DJI's wind estimate (north, east) [m/s]. ``columns`` names the header column of each role
    (``v_north``, ``height``, ...) for the plausibility errors (:mod:`homewind.ingest.plausible`).
    """
    warnings = list(warnings)
    derived = {"v_north": v_north, "v_east": v_east, "v_up": v_up, "height": height, "yaw": yaw, "t": t}
    labels = {**(columns or {}), **({"t": time_column} if time_column else {})}
    for label, values in derived.items():
        bad = ~np.isfinite(values)
        if bad.any():  # finite inputs can still overflow in a unit or frame conversion (1e308 ft)
            k = int(np.flatnonzero(bad)[0])
            raise ParseError(name, f"{label} is out of range after unit/frame conversion", line=int(lines[k]),
                             column=labels.get(label))
    if t.size < MIN_ROWS:
        raise ParseError(name, f"only {t.size} data row(s); at least {MIN_ROWS} are needed", line=None)
    ok = plausible_rows(name, derived, lines, labels, warnings)
    if not ok.all():
        t, lines, v_north, v_east, v_up, height, yaw, lat, lon = (
            a[ok] for a in (t, lines, v_north, v_east, v_up, height, yaw, lat, lon))
        airflow = None if airflow is None else (airflow[0][ok], airflow[1][ok])
        attitude = None if attitude is None else (attitude[0][ok], attitude[1][ok])
        dji_wind = None if dji_wind is None else (dji_wind[0][ok], dji_wind[1][ok])
    if airflow is not None:
        airflow = clean_speeds("airflow", airflow[0], airflow[1], warnings)
    if dji_wind is not None:
        dji_wind = clean_speeds("DJI's wind estimate", dji_wind[0], dji_wind[1], warnings)
    with np.errstate(over="ignore", invalid="ignore"):
        t_rel = t - t[0]
        steps = np.diff(t_rel)
    if not (np.isfinite(t_rel).all() and np.isfinite(steps).all()):
        k = int(np.flatnonzero(~np.isfinite(np.concatenate(([0.0], steps))) | ~np.isfinite(t_rel))[0])
        raise ParseError(name, "time is out of range (overflow)", line=int(lines[k]), column=time_column)
    order = _local_order(t_rel)
    if order is not None:
        k = int(np.flatnonzero(np.diff(t_rel) < 0)[0]) + 1
        moved = int(np.count_nonzero(order != np.arange(order.size)))
        warnings.append(f"{moved} row(s) out of time order put back in order (first on line {int(lines[k])}: "
                        f"{t[k]:g} s after {t[k - 1]:g} s)")
        t, t_rel, lines = t[order], t_rel[order], lines[order]
        v_north, v_east, v_up, height, yaw = (a[order] for a in (v_north, v_east, v_up, height, yaw))
        lat, lon = lat[order], lon[order]
        airflow = None if airflow is None else (airflow[0][order], airflow[1][order])
        attitude = None if attitude is None else (attitude[0][order], attitude[1][order])
        dji_wind = None if dji_wind is None else (dji_wind[0][order], dji_wind[1][order])
    keep = np.concatenate(([True], np.diff(t_rel) != 0.0))
    dups = int(t_rel.size - np.count_nonzero(keep))
    if dups:
        warnings.append(f"{dups} row(s) with a repeated timestamp dropped (the first of each kept)")
    arrays = {"t": t_rel, "v_north": v_north, "v_east": v_east, "v_up": v_up, "height": height,
              "yaw": yaw, "lat": lat, "lon": lon, "lines": lines}
    if airflow is not None:
        arrays["airflow_north"], arrays["airflow_east"] = airflow
    if attitude is not None:
        arrays["pitch"], arrays["roll"] = attitude
    if dji_wind is not None:
        arrays["dji_wind_north"], arrays["dji_wind_east"] = dji_wind
    arrays = {k: v[keep] for k, v in arrays.items()}
    steps = np.diff(arrays["t"])
    if np.any(steps < 0):
        k = int(np.argmin(steps)) + 1  # the biggest jump back: where a spliced log starts again
        raise ParseError(
            name,
            f"time runs backwards ({t[0] + arrays['t'][k]:g} s after {t[0] + arrays['t'][k - 1]:g} s "
            f"on the line before); the log must be in time order",
            line=int(arrays["lines"][k]),
            column=time_column,
        )
    if arrays["t"].size < MIN_ROWS:
        raise ParseError(name, f"only {arrays['t'].size} distinct timestamp(s); at least {MIN_ROWS} are needed")
    check_span(name, arrays["t"], arrays["lines"], time_column)
    lat, lon = arrays["lat"], arrays["lon"]
    given = np.isfinite(lat) & np.isfinite(lon)
    blank = ~given | ((lat == 0.0) & (lon == 0.0))  # DJI writes 0, 0 before the first fix
    wild = ~blank & ((np.abs(lat) > 90.0) | (np.abs(lon) > 180.0))  # no place on Earth: a corrupt cell
    fix = ~blank & ~wild
    if wild.any():
        k = int(np.argmax(wild))
        warnings.append(f"{int(np.count_nonzero(wild))} row(s) with a latitude or longitude out of range (first on "
                        f"line {int(arrays['lines'][k])}: lat {number(lat[k])}, lon {number(lon[k])}) marked "
                        "without a GNSS fix")
    if blank.any() and fix.any():
        warnings.append(f"{int(np.count_nonzero(blank))} row(s) without a GNSS fix (lat = lon = 0 or empty) marked "
                        "invalid")
    elif not fix.any() and not given.any():
        warnings.append("no row has a latitude and a longitude (the columns are missing or empty): the flight can "
                        "be dead-reckoned but not compared with GNSS")
    elif not fix.any():
        warnings.append("no row has a GNSS fix: the flight can be dead-reckoned but not compared with GNSS")
    start_utc = None
    t0 = float(t[0])
    if epoch_at_t0 is not None and np.isfinite(epoch_at_t0):
        try:
            start_utc = datetime.fromtimestamp(epoch_at_t0 + t0, tz=UTC)
        except (OverflowError, OSError, ValueError):
            warnings.append("the log's UTC clock is out of range: start time not set")
        if start_utc is not None and not (MIN_START_UTC <= start_utc < MAX_START_UTC):
            warnings.append(f"the log's UTC clock says {start_utc:%Y-%m-%d}, outside {MIN_START_UTC.year}-"
                            f"{MAX_START_UTC.year - 1}: start time not set")
            start_utc = None
    yaw = np.mod(arrays["yaw"], 360.0)
    yaw = np.where(yaw >= 360.0, 0.0, yaw)  # np.mod(-1e-17, 360) rounds to 360.0
    extra = {}
    if airflow is not None:
        extra = {"airflow_north": arrays["airflow_north"], "airflow_east": arrays["airflow_east"],
                 "airflow_meta": airflow_meta}
    if attitude is not None:
        extra.update(pitch=arrays["pitch"], roll=arrays["roll"], attitude_columns=tuple(attitude_columns))
    if dji_wind is not None:
        extra.update(dji_wind_north=arrays["dji_wind_north"], dji_wind_east=arrays["dji_wind_east"])
    return Flight(
        t=arrays["t"],
        v_north=arrays["v_north"],
        v_east=arrays["v_east"],
        v_up=arrays["v_up"],
        height=arrays["height"],
        yaw=yaw,
        lat=np.where(fix, lat, np.nan),
        lon=np.where(fix, lon, np.nan),
        gnss_valid=fix,
        start_utc=start_utc,
        dialect=dialect,
        source=name,
        warnings=tuple(warnings),
        aircraft=aircraft,
        **extra,
    )
