"""Merged research CSVs (drone state + airflow in one file) read through a column mapping (DESIGN §2.3).

A mapping is a dict (or its JSON text, or a preset name) with these keys; only
``time`` and the horizontal velocity are required:

=====================  =============================================================================
key                    meaning
=====================  =============================================================================
``preset``             start from a preset and override some keys
``time``               elapsed-time column; ``time_unit`` ``"s"`` (default), ``"ms"`` or ``"us"``
``v_north``/``v_east`` ground velocity columns (``velocity_frame`` ``"ned"``, the default)
``v_forward``/``v_left`` body-frame velocity (``velocity_frame`` ``"body_flu"``: x forward, y left,
                       z up, as ROS REP 103; ``v_up`` is then the body z axis). With a
                       ``quaternion`` the three are rotated body -> ENU in 3D; with a ``yaw``
                       only, the horizontal pair is rotated and ``v_up`` taken as is
``v_up`` / ``v_down``  vertical velocity (``v_down`` is negated); absent: derived from the height
``speed_unit``         ``"m/s"`` (default), ``"mph"``, ``"km/h"``, ``"kn"``; applies to all velocities
``height``             height column; ``height_kind`` ``"height"`` (above takeoff, the default) or
                       ``"altitude"`` (above sea level: made relative to the first sample);
                       ``height_unit`` ``"m"`` (default) or ``"ft"``
``yaw``                heading column; ``yaw_unit`` ``"deg"`` (default) or ``"rad"``;
                       ``yaw_convention`` ``"cw_from_north"`` (default) or ``"ccw_from_east"`` (ENU)
``quaternion``         ``[x, y, z, w]`` orientation columns (body -> ENU world, ``quaternion_frame``
                       ``"enu"``, the only one supported), used for the yaw when there is no ``yaw``
``lat`` / ``lon``      WGS-84 degrees (``0, 0`` or empty = no fix)
``airflow_right``      anemometer U, body right [``airflow_unit``, default m/s]
``airflow_forward``    anemometer V, body forward; both are rotated by the yaw into
                       ``airflow_north/east`` (``homewind.core.airflow``, DESIGN §3.2)
``airflow_speed``      earth-frame anemometer given as speed [``airflow_unit``] + angle: the
``airflow_angle``      relative airflow a (north, east) [m/s] = −s·(cos θ, sin θ) for convention
                       ``"from"``, +s·(cos θ, sin θ) for ``"towards"``, θ = angle + offset [deg,
                       clockwise from north]; already earth-frame, so no yaw rotation. Exclusive
                       with ``airflow_right``/``airflow_forward``; negative or non-finite speeds
                       and non-finite angles are invalid samples
``airflow_angle_convention``  ``"from"`` (the angle says where the relative airflow comes from)
                       or ``"towards"`` (where it goes); required with ``airflow_speed``
``airflow_angle_offset_deg``  number [deg] added to the angle before use, e.g. the magnetic
                       declination (east positive) to turn a magnetic bearing into a true one
``pitch`` / ``roll``   attitude columns, in DJI's conventions (pitch negative = nose down, roll
                       positive = right side down); ``attitude_unit`` ``"deg"`` (default) or
                       ``"rad"``. Absent with a ``quaternion``: derived from it (ZYX Euler angles
                       of the body FLU frame in ENU, turned into DJI's signs: pitch = asin of the
                       nose's up component, roll = atan2 of the left axis's up component and the
                       body z axis's). Checked by ``homewind.ingest.attitude`` (all zero, out of
                       ±90°, mostly empty: refused with a warning; junk cells: NaN)
``aircraft``           a constant text (not a column): the aircraft model, copied to
                       ``Flight.aircraft`` (``homewind.core.airframe`` knows its rated speeds)
``utc``                wall-clock column (ISO text or UNIX seconds); ``utc_offset_h`` is the zone
                       of naive timestamps (UTC = local − offset; −7 for UTC−7)
=====================  =============================================================================

Presets and what they assume:

* ``nmt-m600p`` (DJI Matrice 600 Pro + TriSonica, NMT, 5 Hz): ``Vx`` north, ``Vy`` east,
  ``Vz`` up [m/s]; ``Alt`` metres above sea level -> height above the first sample;
  ``Yaw`` degrees clockwise from north; ``Um`` body right, ``Vm`` body forward [m/s]
  (TriSonica ``std``); ``Timestamp`` naive local time at UTC−7 (New Mexico, daylight time);
  ``aircraft`` "Matrice 600 Pro" (the dataset's own description; the file has no such column).

  Attitude: ``Pitch``, ``Roll`` in **degrees** (−18.7 … 4.8 and −7.3 … 13.9 over the flight;
  radians would be below 0.4) with DJI's signs, checked on the file
  (tests/ingest/test_attitude_realdata.py): on samples where the body-right ground acceleration
  exceeds 0.3 m/s², corr(a_right, Roll) = 0.82 with a slope of 5.8 deg per m/s² (1/g = 5.8:
  the tilt that accelerates the drone), and corr(u_right, Roll) = 0.76 against the anemometer's
  air velocity u = −(Um, Vm). ``Pitch`` has the right sign but a weak link to the forward
  motion: corr(a_forward, −Pitch) = 0.41 (slope 1.9 deg per m/s²) on the strongest forward
  manoeuvres (|a| > 1 m/s²; the one at t ≈ 1241 s, 2 m/s² forward, pitches −18.7°), 0.09 over
  |a| > 0.3 m/s², corr(u_forward, −Pitch) = 0.33, and the column follows the roll
  (corr(Pitch, Roll) = −0.89 over the flight, mostly a hover in a 5–7 m/s wind from the right)
  with a mean of −4.2° where the anemometer says the air comes slightly from behind: a body
  offset (payload) and a coupling the tilt model has to cope with; the column is kept as logged.
* ``cmu-m100`` (CMU package-delivery DJI Matrice 100): ``position_x`` = longitude,
  ``position_y`` = latitude, ``position_z`` altitude [m] above sea level; ``velocity_x/y/z``
  in the body frame, x forward, y left, z up, rotated to the world by the orientation
  quaternion taken as body -> ENU (checked against GNSS: the dead-reckoned track stays
  within 2.9 m / 4.0 m of it on flights 1 / 100, and the integrated climb within 2.1 m of
  the altitude; a yaw-only rotation gives 3.3 / 7.9 m and misses the climb by 29 / 80 m;
  the README's "ground speed, NED" reading drifts by hundreds of metres);
  ``aircraft`` "Matrice 100". The file has no wall clock (``parameters.csv`` holds only
  the local start minute). Attitude from the quaternion (see the ``pitch``/``roll`` keys):
  on flights 1 / 100 / 201, samples with a body-forward ground acceleration above 0.3 m/s² give
  corr(a_forward, −pitch) = 0.93 / 0.59 / 0.78 and slopes of 5.7 / 3.0 / 2.7 deg per m/s²;
  body-right: corr(a_right, roll) = 0.93 / 0.91 / 0.90, slopes 6.0 / 6.0 / 6.0 deg per m/s²
  (1/g = 5.8; flights 100 and 201 fly mostly sideways, hence the few forward manoeuvres).

  Airflow: ``wind_speed`` / ``wind_angle`` of the FT205 ultrasonic anemometer, read as an
  **earth-frame** angle with the **"from"** convention and offset −9.4° (``CMU_DECLINATION_DEG``).
  The dataset says "angle in degrees (deg) of the air flowing through the anemometer with
  respect to the north" (README_dataset.txt) and its ROS message "Magnetic angle of wind":
  a magnetic bearing of where the relative airflow comes from. Measured on the 42 real
  flights in ../shared/realdata/cmu-m100-energy (moving samples, |v| > 2 m/s; 40 flights
  move, 211 and 216 never leave the ground), corr(v, a) per axis (north / east):

  ==================================  ===============  ===============  ===============
  reading                             flight 1         flight 100       flight 201
  ==================================  ===============  ===============  ===============
  earth frame, "from", offset 0       −0.94 / −0.89    −0.78 / −0.84    −0.99 / −0.94
  earth frame, "from", offset −9.4°   −0.97 / −0.91    −0.84 / −0.85    −0.99 / −0.98
  earth frame, "towards"              +0.94 / +0.89    +0.78 / +0.84    +0.99 / +0.94
  body frame (angle from the nose,    −0.81 / +0.90    −0.74 / +0.57    −0.77 / +0.98
  rotated by the yaw), "from"         (pooled +0.12)   (pooled −0.08)   (pooled +0.31)
  ==================================  ===============  ===============  ===============

  Over the 40 moving flights the offset 0 reading gives a median of −0.93 / −0.85 (−0.96 /
  −0.87 with the offset), the body-frame one no consistent sign (median of the per-flight
  mean of both axes −0.01), and "towards" flips the sign: the earth-frame "from" reading is
  the one the data supports. The fitted calibration k (``checks.calibration_k``) has median
  0.97 (IQR 0.90 … 1.05): the FT205 reads the relative airflow about at scale.

  The rotation that maximises −corr per flight is −16.5° median (IQR −20° … −11°). The
  preset uses the physical fact instead of that fit: the magnetic declination at the test
  site (40.458° N, 79.782° W, April–October 2019) is −9.4° (9.4° W): −9.37° from NOAA NCEI's
  World Magnetic Model WMM2015v2 (Chulliat et al. 2019, NOAA NCEI; the model of the NCEI
  Magnetic Field Calculators, ngdc.noaa.gov/geomag-web) and −9.39° from IGRF-13, changing by
  < 0.01° over the campaign (both evaluated from the published coefficients). The residual
  ≈ −7° (fit − declination: the sensor's mounting or the INS heading on this airframe) is
  left in the data, not tuned away; flight 116 is the outlier (north axis −0.15 even with
  the offset, east −0.83).
"""

from __future__ import annotations

import difflib
import json

import numpy as np
import pandas as pd

from homewind.core.airflow import body_to_north_east, speed_angle_to_north_east
from homewind.core.forward import dead_reckon_up
from homewind.errors import ParseError, RequestError
from homewind.flight import AirflowMeta, Flight
from homewind.ingest.assemble import assemble
from homewind.ingest.attitude import clean_attitude
from homewind.ingest.columns import ColumnName
from homewind.ingest.detect import normalise_encoding, sniff
from homewind.ingest.table import Table, read_table
from homewind.units import FT_TO_M, KMH_TO_MS, MPH_TO_MS

# Magnetic declination at the CMU test site (40.458 N, 79.782 W) in April-October 2019 [deg, east
# positive]: WMM2015v2 -9.37, IGRF-13 -9.39 (module docstring). Turns the FT205's magnetic angle true.
CMU_DECLINATION_DEG = -9.4

PRESETS: dict[str, dict] = {
    "nmt-m600p": {
        "time": "Seconds", "time_unit": "s",
        "v_north": "Vx", "v_east": "Vy", "v_up": "Vz", "speed_unit": "m/s",
        "height": "Alt", "height_kind": "altitude", "height_unit": "m",
        "yaw": "Yaw", "yaw_unit": "deg",
        "lat": "Lat", "lon": "Lon",
        "airflow_right": "Um", "airflow_forward": "Vm",
        "utc": "Timestamp", "utc_offset_h": -7.0,
        "pitch": "Pitch", "roll": "Roll", "attitude_unit": "deg",
        "aircraft": "Matrice 600 Pro",
    },
    "cmu-m100": {
        "time": "time", "time_unit": "s",
        "velocity_frame": "body_flu", "v_forward": "velocity_x", "v_left": "velocity_y", "v_up": "velocity_z",
        "quaternion": ["orientation_x", "orientation_y", "orientation_z", "orientation_w"],
        "quaternion_frame": "enu",
        "height": "position_z", "height_kind": "altitude",
        "lat": "position_y", "lon": "position_x",
        "airflow_speed": "wind_speed", "airflow_angle": "wind_angle",
        "airflow_angle_convention": "from", "airflow_angle_offset_deg": CMU_DECLINATION_DEG,
        "aircraft": "Matrice 100",
    },
}
_COLUMN_KEYS = ("time", "v_north", "v_east", "v_forward", "v_left", "v_up", "v_down", "height", "yaw",
                "lat", "lon", "airflow_right", "airflow_forward", "airflow_speed", "airflow_angle", "utc",
                "pitch", "roll")
_AIRFLOW_KEYS = ("airflow_right", "airflow_forward", "airflow_speed", "airflow_angle")
ANGLE_CONVENTIONS = ("from", "towards")
_CHOICES = {
    "time_unit": {"s": 1.0, "ms": 1e-3, "us": 1e-6},
    "speed_unit": {"m/s": 1.0, "mph": MPH_TO_MS, "km/h": KMH_TO_MS, "kn": 1852.0 / 3600.0},
    "airflow_unit": {"m/s": 1.0, "mph": MPH_TO_MS, "km/h": KMH_TO_MS, "kn": 1852.0 / 3600.0},
    "height_unit": {"m": 1.0, "ft": FT_TO_M},
    "yaw_unit": {"deg": 1.0, "rad": 180.0 / np.pi},
    "height_kind": {"height": 0, "altitude": 1},
    "velocity_frame": {"ned": 0, "body_flu": 1},
    "yaw_convention": {"cw_from_north": 0, "ccw_from_east": 1},
    "quaternion_frame": {"enu": 0},
    "attitude_unit": {"deg": 1.0, "rad": 180.0 / np.pi},
}
_DEFAULTS = {"time_unit": "s", "speed_unit": "m/s", "airflow_unit": "m/s", "height_unit": "m",
             "yaw_unit": "deg", "height_kind": "height", "velocity_frame": "ned",
             "yaw_convention": "cw_from_north", "quaternion_frame": "enu", "attitude_unit": "deg"}
_ATTITUDE_FROM_PRESET = "_attitude_from_preset"  # internal key of a resolved mapping, never a user key
KEYS = frozenset(_COLUMN_KEYS) | frozenset(_CHOICES) | {
    "preset", "quaternion", "utc_offset_h", "aircraft", "airflow_angle_convention", "airflow_angle_offset_deg"}


def json_error_message(exc: json.JSONDecodeError, what: str = "column mapping") -> str:
    """The one wording of a JSON syntax error in a mapping (or another JSON field named ``what``).

    The position is ``exc.lineno`` (1-based) and ``exc.colno`` (1-based character within that
    line): a JSON character position, never a CSV column, so errors carry no column.
    """
    return f"invalid JSON {what} at line {exc.lineno}, character {exc.colno} (of that line): {exc.msg}"


def resolve_mapping(mapping: str | dict) -> dict:
    """Preset name, JSON text or dict -> a complete, validated mapping dict.

    Raises :class:`RequestError` (field ``mapping.<key>``) for unknown keys or values.
    """
    if isinstance(mapping, str):
        text = mapping.strip()
        if text in PRESETS:
            mapping = {"preset": text}
        else:
            if not text.startswith(("{", "[")):  # a name, not JSON: a preset misspelt
                close = difflib.get_close_matches(text, PRESETS, n=1, cutoff=0.3)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise RequestError(f"unknown preset {text[:40]!r}{hint} Presets: {', '.join(PRESETS)}; or give a "
                                   "JSON column mapping", field="mapping")
            try:
                mapping = json.loads(text)
            except json.JSONDecodeError as exc:
                raise RequestError(f"{json_error_message(exc)} (nor a preset: {', '.join(PRESETS)})",
                                   field="mapping") from None
    if not isinstance(mapping, dict):
        raise RequestError("a column mapping must be a JSON object", field="mapping")
    unknown = sorted(set(mapping) - KEYS)
    if unknown:
        raise RequestError(f"unknown key {unknown[0]!r}; known keys: {', '.join(sorted(KEYS))}",
                           field=f"mapping.{unknown[0]}")
    out = dict(_DEFAULTS)
    preset = mapping.get("preset")
    if preset is not None:
        if preset not in PRESETS:
            raise RequestError(f"unknown preset {preset!r}; presets: {', '.join(PRESETS)}", field="mapping.preset")
        out.update(PRESETS[preset])
    out.update({k: v for k, v in mapping.items() if k != "preset"})
    # a preset's attitude columns are a bonus: a file of the same layout without them still
    # parses (without attitude, with a warning); a column the user names must be there
    out[_ATTITUDE_FROM_PRESET] = preset is not None and not ({"pitch", "roll"} & set(mapping))
    for key, choices in _CHOICES.items():
        if out[key] not in choices:
            raise RequestError(f"{out[key]!r} is not one of {', '.join(choices)}", field=f"mapping.{key}")
    for key in _COLUMN_KEYS:
        if key in out and out[key] is not None and not isinstance(out[key], str):
            raise RequestError("a column name (text) is expected", field=f"mapping.{key}")
    q = out.get("quaternion")
    if q is not None and (not isinstance(q, list) or len(q) != 4 or not all(isinstance(c, str) for c in q)):
        raise RequestError("four column names [x, y, z, w] are expected", field="mapping.quaternion")
    if out.get("utc_offset_h") is not None and not isinstance(out["utc_offset_h"], int | float):
        raise RequestError("a number of hours is expected", field="mapping.utc_offset_h")
    if not out.get("time"):
        raise RequestError("the time column is required", field="mapping.time")
    pair = ("v_forward", "v_left") if out["velocity_frame"] == "body_flu" else ("v_north", "v_east")
    for key in pair:
        if not out.get(key):
            raise RequestError(f"the {key} column is required", field=f"mapping.{key}")
    if out["velocity_frame"] == "body_flu" and not (out.get("yaw") or out.get("quaternion")):
        raise RequestError("body-frame velocities need a yaw or quaternion column", field="mapping.yaw")
    if (out.get("pitch") is None) != (out.get("roll") is None):
        raise RequestError("pitch and roll go together (the tilt needs both)", field="mapping.pitch")
    if (out.get("airflow_right") is None) != (out.get("airflow_forward") is None):
        raise RequestError("airflow_right and airflow_forward go together", field="mapping.airflow_right")
    _check_speed_angle(out)
    aircraft = out.get("aircraft")
    if aircraft is not None and not (isinstance(aircraft, str) and aircraft.strip()):
        raise RequestError("the aircraft model as text is expected (a constant, not a column)",
                           field="mapping.aircraft")
    return out


def _check_speed_angle(out: dict) -> None:
    """Validate the earth-frame speed + angle airflow keys of a resolved mapping (in place)."""
    if (out.get("airflow_speed") is None) != (out.get("airflow_angle") is None):
        raise RequestError("airflow_speed and airflow_angle go together", field="mapping.airflow_speed")
    if out.get("airflow_speed") is not None and out.get("airflow_right") is not None:
        raise RequestError(
            "give the airflow either as body-frame airflow_right/airflow_forward or as earth-frame "
            "airflow_speed/airflow_angle, not both", field="mapping.airflow_speed")
    convention = out.get("airflow_angle_convention")
    if convention is not None and convention not in ANGLE_CONVENTIONS:
        raise RequestError(f"{convention!r} is not one of {', '.join(ANGLE_CONVENTIONS)}",
                           field="mapping.airflow_angle_convention")
    offset = out.get("airflow_angle_offset_deg")
    if offset is None:
        out["airflow_angle_offset_deg"] = 0.0
    elif isinstance(offset, bool) or not isinstance(offset, int | float) or not np.isfinite(offset):
        raise RequestError("a finite number of degrees is expected", field="mapping.airflow_angle_offset_deg")
    if out.get("airflow_speed") is not None and convention is None:
        # the sign of the whole airflow hangs on it: never assume one
        raise RequestError('say whether the angle is where the airflow comes "from" or goes "towards"',
                           field="mapping.airflow_angle_convention")


def parse_mapped_csv(data: bytes, name: str, mapping: str | dict) -> Flight:
    """Parse a CSV through a column mapping (module docstring) into a Flight in SI units.

    Bad mappings raise :class:`RequestError`; bad files :class:`ParseError` with line and column.
    """
    m = resolve_mapping(mapping)
    data = normalise_encoding(data)
    sniffed = sniff(data, name)
    by_name: dict[str, ColumnName] = {}
    for c in sniffed.columns:  # a duplicate name: the first copy (table.read_table compares the copies)
        by_name.setdefault(c.raw.strip().strip('"').strip(), c)

    def column(key: str, label: str | None = None) -> ColumnName:
        wanted = m[key] if label is None else label
        col = by_name.get(wanted.strip())
        if col is None:
            raise ParseError(name, f"column {wanted!r} (mapping {key}) is not in the header", line=sniffed.header_line)
        return col

    pair = ("v_forward", "v_left") if m["velocity_frame"] == "body_flu" else ("v_north", "v_east")
    numeric = {"time": column("time")}
    preset_warnings: list[str] = []
    numeric.update({k: column(k) for k in pair})
    if m.get("pitch") and m[_ATTITUDE_FROM_PRESET]:
        absent = [m[k] for k in ("pitch", "roll") if m[k].strip() not in by_name]
        if absent:
            preset_warnings.append(f"column {absent[0]!r} of the preset is not in the header: attitude not used")
            m = {**m, "pitch": None, "roll": None}
    for key in ("v_up", "v_down", "height", "yaw", "lat", "lon", "pitch", "roll") + _AIRFLOW_KEYS:
        if m.get(key):
            numeric[key] = column(key)
    q_motion = bool(m.get("quaternion")) and (not m.get("yaw") or m["velocity_frame"] == "body_flu")
    q_attitude = bool(m.get("quaternion")) and not m.get("pitch")
    if q_motion or q_attitude:
        for axis, label in zip("xyzw", m["quaternion"], strict=True):
            numeric[f"q{axis}"] = column("quaternion", label)
    text = {"utc": column("utc")} if m.get("utc") else {}
    # the attitude is optional: junk there is NaN, never a refused file; so are quaternion
    # columns read only for the attitude
    lenient = ("pitch", "roll") + (("qx", "qy", "qz", "qw") if q_attitude and not q_motion else ())
    optional = ("lat", "lon") + _AIRFLOW_KEYS + lenient
    required = tuple(k for k in numeric if k not in optional)
    table = read_table(data, name, sniffed.header_line, sniffed.header_offset, numeric, text, required,
                       lenient=tuple(k for k in lenient if k in numeric), columns=sniffed.columns,
                       delimiter=sniffed.delimiter, decimal=sniffed.decimal)
    col, n = table.numeric, table.rows
    warnings = list(table.warnings) + preset_warnings
    if n < 2:
        raise ParseError(name, f"only {n} data row(s); at least 2 are needed")
    with np.errstate(all="ignore"):  # overflow of absurd values is caught by assemble()
        return _convert(name, m, numeric, table, col, n, warnings, sniffed.header_line)


def _convert(name: str, m: dict, numeric: dict[str, ColumnName], table: Table, col: dict[str, np.ndarray],
             n: int, warnings: list[str], header_line: int) -> Flight:
    """Units, frames, airflow rotation and clock of a read table (see parse_mapped_csv)."""
    for key in _AIRFLOW_KEYS:
        if key in col:  # inf/junk airflow is an invalid sample, never wind
            col[key] = np.where(np.isfinite(col[key]), col[key], np.nan)
    t = col["time"] * _CHOICES["time_unit"][m["time_unit"]]
    k_speed = _CHOICES["speed_unit"][m["speed_unit"]]
    yaw = _yaw(m, col, n, warnings)
    if m["velocity_frame"] == "body_flu" and "qw" in col:
        v_north, v_east, v_world_up = _body_to_enu(col, k_speed)
        if "v_up" in col:
            col["v_up"] = v_world_up / k_speed
    elif m["velocity_frame"] == "body_flu":
        v_north, v_east = body_to_north_east(-col["v_left"] * k_speed, col["v_forward"] * k_speed, yaw)
    else:
        v_north, v_east = col["v_north"] * k_speed, col["v_east"] * k_speed
    height, v_up = _vertical(m, col, t, k_speed, warnings)
    airflow = meta = None
    k_air = _CHOICES["airflow_unit"][m["airflow_unit"]]
    if "airflow_right" in col:
        airflow = body_to_north_east(col["airflow_right"] * k_air, col["airflow_forward"] * k_air, yaw)
    elif "airflow_speed" in col:
        airflow = speed_angle_to_north_east(col["airflow_speed"] * k_air, col["airflow_angle"],
                                            m["airflow_angle_convention"], m["airflow_angle_offset_deg"])
    if airflow is not None:
        valid = int(np.count_nonzero(np.isfinite(airflow[0]) & np.isfinite(airflow[1])))
        # merged logs share one clock: no lag was searched, hence lag 0 and an unmeasured score
        meta = AirflowMeta(source=name, samples_valid=valid, samples_invalid=n - valid, lag_s=0.0,
                           lag_score=float("nan"), aligned_by="merged")
    epoch = _epoch(m, *table.text_at("utc", header_line), t, warnings) if "utc" in table.text else None
    attitude, attitude_columns = _attitude(m, numeric, table, warnings)
    return assemble(
        name, "mapped", t=t, lines=table.lines, v_north=v_north, v_east=v_east, v_up=v_up, height=height,
        yaw=yaw, lat=col.get("lat", np.full(n, np.nan)), lon=col.get("lon", np.full(n, np.nan)),
        warnings=warnings, epoch_at_t0=epoch, airflow=airflow, airflow_meta=meta,
        time_column=numeric["time"].raw, aircraft=m.get("aircraft"),
        attitude=attitude, attitude_columns=attitude_columns, columns=_labels(m, numeric),
    )


def _labels(m: dict, numeric: dict[str, ColumnName]) -> dict[str, str]:
    """role -> the header column it came from, for assemble's errors (derived roles say so)."""
    raw = {k: c.raw for k, c in numeric.items()}
    out = {k: raw[k] for k in ("v_north", "v_east", "height", "yaw") if k in raw}
    if m["velocity_frame"] == "body_flu" and "v_forward" in raw:
        rotated = f"(rotated from {raw['v_forward']}, {raw['v_left']})"
        out.update(v_north=f"v_north {rotated}", v_east=f"v_east {rotated}")
    if "v_up" in raw:
        out["v_up"] = raw["v_up"]
    elif "v_down" in raw:
        out["v_up"] = f"{raw['v_down']} (negated: up)"
    elif "height" in raw:
        out["v_up"] = f"v_up (derived from {raw['height']})"
    return out


def _attitude(m: dict, numeric: dict[str, ColumnName], table: Table,
              warnings: list[str]) -> tuple[tuple[np.ndarray, np.ndarray] | None, tuple[str, ...]]:
    """Pitch and roll [deg, DJI signs] from the mapped columns or the quaternion, checked; and the columns used."""
    col = table.numeric
    label = {k: c.raw.strip().strip('"').strip() for k, c in numeric.items()}
    if "pitch" in col:
        k = _CHOICES["attitude_unit"][m["attitude_unit"]]
        pitch, roll = col["pitch"] * k, col["roll"] * k
        names: tuple[str, ...] = (label["pitch"], label["roll"])
        pitch_name, roll_name = names
        coerced = table.coerced
    elif m.get("quaternion") and "qw" in col:
        pitch, roll = quaternion_pitch_roll(col["qx"], col["qy"], col["qz"], col["qw"])
        names = tuple(label[f"q{a}"] for a in "xyzw")
        q_text = ", ".join(names)
        pitch_name, roll_name = f"pitch (from the quaternion {q_text})", f"roll (from the quaternion {q_text})"
        junk = sum(table.coerced.get(f"q{a}", 0) for a in "xyzw")
        coerced = {"pitch": junk, "roll": junk}
    else:
        return None, ()
    pitch, roll, notes = clean_attitude(pitch, roll, pitch_name, roll_name, coerced=coerced)
    warnings.extend(notes)
    if pitch is None or roll is None:
        return None, ()
    return (pitch, roll), names


def quaternion_pitch_roll(x: np.ndarray, y: np.ndarray, z: np.ndarray,
                          w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(pitch, roll) [deg, DJI signs] of the unit quaternion (x, y, z, w) turning body FLU into ENU.

    With R the body -> world rotation, the nose (body x) has the up component R[2,0] and the
    body's left axis R[2,1]: pitch = asin(R[2,0]) (nose up positive, nose down negative), roll =
    atan2(R[2,1], R[2,2]) (left side up = right side down positive), the ZYX Euler angles of
    DJI's forward-right-down body in north-east-down. A zero or non-finite quaternion gives NaN.
    """
    with np.errstate(all="ignore"):
        norm = np.sqrt(x * x + y * y + z * z + w * w)
        good = np.isfinite(norm) & (norm > 0)
        norm = np.where(good, norm, 1.0)
        x, y, z, w = x / norm, y / norm, z / norm, w / norm
        nose_up = 2.0 * (x * z - y * w)
        pitch = np.rad2deg(np.arcsin(np.clip(nose_up, -1.0, 1.0)))
        roll = np.rad2deg(np.arctan2(2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)))
    return np.where(good, pitch, np.nan), np.where(good, roll, np.nan)


def _body_to_enu(col: dict, k_speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body FLU velocity -> (north, east, up) [m/s] with the unit quaternion (x, y, z, w), body -> ENU."""
    x, y, z, w = col["qx"], col["qy"], col["qz"], col["qw"]
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    norm = np.where(norm > 0, norm, 1.0)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    f = col["v_forward"] * k_speed
    left = col["v_left"] * k_speed
    up = col["v_up"] * k_speed if "v_up" in col else np.zeros_like(f)
    east = (1 - 2 * (y * y + z * z)) * f + 2 * (x * y - z * w) * left + 2 * (x * z + y * w) * up
    north = 2 * (x * y + z * w) * f + (1 - 2 * (x * x + z * z)) * left + 2 * (y * z - x * w) * up
    up_w = 2 * (x * z - y * w) * f + 2 * (y * z + x * w) * left + (1 - 2 * (x * x + y * y)) * up
    return north, east, up_w


def _yaw(m: dict, col: dict, n: int, warnings: list[str]) -> np.ndarray:
    """Heading [deg, clockwise from north] from a yaw column or the orientation quaternion."""
    if "yaw" in col:
        yaw = col["yaw"] * _CHOICES["yaw_unit"][m["yaw_unit"]]
        return 90.0 - yaw if m["yaw_convention"] == "ccw_from_east" else yaw
    if "qw" in col:
        x, y, z, w = col["qx"], col["qy"], col["qz"], col["qw"]
        psi = np.rad2deg(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
        # ENU yaw is counter-clockwise from east; the heading is clockwise from north
        return 90.0 - psi
    warnings.append("no yaw column: yaw set to 0 (north)")
    return np.zeros(n)


def _vertical(m: dict, col: dict, t: np.ndarray, k_speed: float, warnings: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Height above the first sample / takeoff [m] and v_up [m/s], each derived from the other when absent."""
    n = t.size
    height = None
    if "height" in col:
        height = col["height"] * _CHOICES["height_unit"][m["height_unit"]]
        if m["height_kind"] == "altitude":
            height = height - height[0]
    if "v_up" in col:
        v_up = col["v_up"] * k_speed
    elif "v_down" in col:
        v_up = 0.0 - col["v_down"] * k_speed
    elif height is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            v_up = np.gradient(height, t) if np.all(np.diff(t) > 0) else np.zeros(n)
        v_up = np.where(np.isfinite(v_up), v_up, 0.0)
        warnings.append("no vertical velocity column: v_up derived from the height")
    else:
        v_up = np.zeros(n)
        warnings.append("no height nor vertical velocity column: height and v_up set to 0")
    if height is None:
        # a non-finite v_up never reaches the integral's result: assemble() rejects v_up first
        height = dead_reckon_up(t, v_up)
        if "v_up" in col or "v_down" in col:
            warnings.append("no height column: height integrated from the vertical velocity")
    return height, v_up


def _epoch(m: dict, utc: np.ndarray, pos: np.ndarray, t: np.ndarray, warnings: list[str]) -> float | None:
    """UTC [s since epoch] at logged t = 0 from the first readable wall-clock cell, or None.

    ``utc`` holds the clock text of the kept rows ``pos`` (indices into ``t``).
    """
    k = next((i for i, v in enumerate(utc[:50]) if v is not None and str(v).strip()), None)
    if k is None:
        return None
    first = str(utc[k]).strip()
    try:
        stamp = pd.Timestamp(float(first), unit="s", tz="UTC") if _is_number(first) else pd.Timestamp(first)
        if pd.isna(stamp):
            raise ValueError(first)
        if stamp.tzinfo is None:
            offset = m.get("utc_offset_h")
            if offset is None:
                warnings.append("the wall clock has no zone and no utc_offset_h was given: start time not set")
                return None
            stamp = (stamp - pd.Timedelta(hours=float(offset))).tz_localize("UTC")
        return stamp.timestamp() - float(t[pos[k]])
    except (ValueError, TypeError, OverflowError, pd.errors.OutOfBoundsDatetime):
        warnings.append(f"the wall clock {first[:40]!r} could not be read: start time not set")
        return None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
