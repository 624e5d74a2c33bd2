"""Flights for the CLI and the API: bytes in, a :class:`Flight` out; a Flight in, the analyze JSON out.

``analyze_summary`` is the ``homewind analyze --json`` shape of docs/architecture.md, and
the body of ``POST /api/analyze``. Decisions recorded here:

* every figure describes the whole log as uploaded (the rescue engine re-estimates k on
  its own forward phase [0, t0] for whatever t0 the user picks);
* ``airflow.wind_mean_*`` is the mean of w = v + a (k = 1, the design notes' default, the
  figure a sensor that reads true gives) over moving samples (|v| > ``checks.MOVING_SPEED_MS``);
  ``airflow.wind_mean_calibrated_*`` uses the reported ``calibration_k`` instead: the wind the
  default simulation believes in. With k < 1 it is smaller;
* ``flight.warnings`` lists the parser's warnings followed by the checks' warnings (axis /
  unit convention, height unit / climb-rate sign (``checks.height_check``, which has no
  key of its own in the contract), airflow sign), so a UI showing one list misses nothing;
* floats are rounded to what the data can carry (cm, ms, 1e-3) and NaN becomes None;
* ``flight.aircraft`` (additive) is the aircraft model as the log or the column mapping names
  it (``Flight.aircraft``), None when it does not say;
* ``flight.has_attitude`` / ``flight.attitude_columns`` (additive): whether the log's pitch and
  roll were read and kept (``Flight.has_attitude``) and the columns they came from, ``[]``
  when it has none or the parser refused them (the warnings say why);
* issue 10 (additive): ``flight.record_version`` (the format version of a raw DJI record,
  dialect ``dji-txt``; None otherwise); ``checks.scale`` (per-axis slope and correlation of GNSS
  against the logged velocity, ``checks.scale_check``), ``checks.drift`` (the drift verdict with
  its floor and limit, ``checks.drift_check``), ``checks.reread`` (the mapping that re-reads
  the log under the convention the axis or height check prefers, None when none is clearly
  better) and ``checks.verdict``: ``"reject"`` when a check says the velocities do not match GNSS
  (axis or height convention, scale mismatch, suspicious drift: ``checks.reasons`` says which),
  ``"warning"`` when the log has warnings but no check rejects it, else ``"ok"``. The Evaluate
  view leaves rejected flights out and marks the others' warnings.
"""

from __future__ import annotations

import json
import math
from datetime import UTC, datetime
from pathlib import Path

from homewind.core import checks
from homewind.core.forward import gnss_track, reconstruct
from homewind.errors import ParseError, RequestError
from homewind.flight import Flight
from homewind.service.defaults import AIRFLOW_CHOICES, UTC_OFFSET_MAX_H


def _num(x: float | None, digits: int) -> float | None:
    """Round to ``digits``; None for None, NaN or inf (JSON has no NaN)."""
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return round(x, digits)


def parse_mapping_arg(value: str) -> str | dict:
    """A ``--mapping`` value: a JSON object (text starting with ``{``), a path to a JSON file, or a preset name.

    A preset name is returned as is (the mapped-CSV parser knows the presets and rejects
    unknown names). Bad JSON is a :class:`ParseError` naming the file (or ``--mapping``),
    the 1-based line and the column number.
    """
    text = value.strip()
    source = "--mapping"
    if not text.startswith("{"):
        path = Path(value)
        if not path.is_file() and path.suffix.lower() != ".json":
            return value
        # a missing *.json is a FileNotFoundError (not an unknown preset): read_text raises it
        source = path.name
        text = path.read_text(encoding="utf-8-sig")
    try:
        mapping = json.loads(text)
    except json.JSONDecodeError as exc:
        # the JSON column is a character position, not a CSV column: say so in the message.
        # Imported here: ingest loads pandas, needed only on this error path.
        from homewind.ingest.mapped import json_error_message

        raise ParseError(source, json_error_message(exc), exc.lineno) from None
    if not isinstance(mapping, dict):
        raise ParseError(source, "the column mapping must be a JSON object", 1)
    return mapping


def parse_start_utc(value: datetime | str | None) -> datetime | None:
    """An anemometer start time: ISO-8601 text or a datetime; no zone means UTC."""
    if value is None or isinstance(value, datetime):
        return value if value is None or value.tzinfo else value.replace(tzinfo=UTC)
    text = str(value).strip()
    if not text:
        return None
    try:
        start = datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise RequestError(
            f"expected an ISO-8601 time such as 2023-04-19T14:10:05Z, got {text[:40]!r}", "anemometer_start_utc"
        ) from None
    return start if start.tzinfo else start.replace(tzinfo=UTC)


def load_flight(
    log: bytes,
    log_name: str,
    *,
    anemometer: bytes | None = None,
    anemometer_name: str | None = None,
    mapping: str | dict | None = None,
    clock_offset_s: float = 0.0,
    orientuv: str = "std",
    anemometer_order: list[str] | None = None,
    anemometer_rate_hz: float | None = None,
    anemometer_start_utc: datetime | str | None = None,
    airflow: str = "auto",
    utc_offset_h: float | None = None,
) -> Flight:
    """Parse a flight log (DJI CSV or mapped CSV) and attach an optional TriSonica log.

    ``log_name`` / ``anemometer_name`` are the names the user gave (they appear in errors).
    ``mapping``: preset name or column-mapping dict for merged/research CSVs.
    ``clock_offset_s`` [s] is added to the anemometer clock before alignment; ``orientuv``
    is the sensor's U/V convention (``std``, ``ati``, ``otsm``); ``anemometer_order`` the
    field order of untagged lines (e.g. ``["S", "D", "U", "V", "W", "T"]``);
    ``anemometer_rate_hz`` [Hz] the declared rate of lines without a clock and
    ``anemometer_start_utc`` the time of their first line (ISO-8601 text or a datetime;
    no zone = UTC), so that bare lines can be aligned by absolute time.
    Raises :class:`ParseError` (file, line, column) for bad files and
    :class:`RequestError` for inconsistent options.
    """
    from homewind.ingest import parse_flight_log  # ingest imports pandas: load it on use only

    if not log:
        raise ParseError(log_name, "the file is empty; expected a flight-log CSV", 1)
    if not math.isfinite(clock_offset_s):
        raise RequestError("must be a finite number of seconds", "clock_offset_s")
    if anemometer_rate_hz is not None and not (math.isfinite(anemometer_rate_hz) and anemometer_rate_hz > 0):
        raise RequestError("must be a positive rate in Hz", "anemometer_rate_hz")
    if airflow not in AIRFLOW_CHOICES:
        raise RequestError(f"expected one of {', '.join(AIRFLOW_CHOICES)}, got {str(airflow)[:20]!r}", "airflow")
    if anemometer is not None and airflow != "auto":
        raise RequestError(f"airflow={airflow} does not use an anemometer log: give none, or airflow=auto",
                           "airflow")
    if utc_offset_h is not None and not (math.isfinite(utc_offset_h) and abs(utc_offset_h) <= UTC_OFFSET_MAX_H):
        raise RequestError(f"must be a number of hours from -{UTC_OFFSET_MAX_H:g} to {UTC_OFFSET_MAX_H:g} (the log's "
                           "local clock against UTC)", "utc_offset_h")
    start = parse_start_utc(anemometer_start_utc)
    flight = parse_flight_log(log, log_name, mapping=mapping, utc_offset_h=utc_offset_h)
    if airflow != "auto":
        return _chosen_airflow(flight, airflow, log_name)
    if anemometer is None:
        return _attitude_airflow(flight)
    from homewind.ingest.align import attach_airflow
    from homewind.ingest.trisonica import parse_trisonica

    name = anemometer_name or "anemometer"
    if flight.airflow_north is not None:
        raise RequestError(
            f"{log_name} already carries airflow (a merged log); give no separate anemometer log",
            "anemometer",
        )
    if not anemometer:
        raise ParseError(name, "the file is empty; expected TriSonica Mini records", 1)
    alog = parse_trisonica(
        anemometer, name, order=anemometer_order, rate_hz=anemometer_rate_hz, start_utc=start,
        orientuv=orientuv,
    )
    return attach_airflow(flight, alog, clock_offset_s=clock_offset_s)


def strip_location(flight: Flight) -> Flight:
    """The flight as ``strip_location=true`` stores it: the GNSS track in local north/east [m], no lat/lon.

    One definition for the upload and for a replay of a stripped flight, which must match it exactly.
    """
    track = gnss_track(flight)
    return flight.without_location(*(track if track is not None else (None, None)))


def load_flight_files(log_path: str | Path, anemometer_path: str | Path | None = None, **kw) -> Flight:
    """:func:`load_flight` on files; the names in errors are the files' names. ``kw`` as there."""
    log_path = Path(log_path)
    anemometer = anemometer_name = None
    if anemometer_path is not None:
        anemometer_path = Path(anemometer_path)
        anemometer, anemometer_name = anemometer_path.read_bytes(), anemometer_path.name
    return load_flight(
        log_path.read_bytes(), log_path.name, anemometer=anemometer, anemometer_name=anemometer_name, **kw
    )


def _airflow_summary(flight: Flight, warnings: list[str]) -> dict | None:
    if flight.airflow_valid is None or flight.airflow_north is None:
        return None
    meta = flight.airflow_meta
    n_valid = int(flight.airflow_valid.sum())
    corr_n, corr_e = checks.airflow_correlation(flight)
    k = checks.calibration_k(flight)  # 1 for the attitude's virtual sensor (calibrated by its own fit)
    wn, we = checks.mean_wind(flight, 1.0, moving_only=True)
    wn_k, we_k = checks.mean_wind(flight, k, moving_only=True)
    kind = airflow_source(flight)
    for axis, c in (("north", corr_n), ("east", corr_e)):
        if kind == "anemometer" and math.isfinite(c) and c > checks.AIRFLOW_CORR_WARN:
            warnings.append(
                f"airflow check: corr(v_{axis}, airflow_{axis}) = {c:.2f} on moving samples, expected about "
                f"-0.9 (the airflow should oppose the motion): check orientuv and the anemometer mounting"
            )
    return {
        "samples_valid": meta.samples_valid if meta else n_valid,
        "samples_invalid": meta.samples_invalid if meta else int(flight.samples - n_valid),
        "lag_s": _num(meta.lag_s, 3) if meta else None,
        "lag_score": _num(meta.lag_score, 3) if meta else None,
        "corr_north": _num(corr_n, 3),
        "corr_east": _num(corr_e, 3),
        "calibration_k": _num(k, 3),
        "wind_mean_north": _num(wn, 2),
        "wind_mean_east": _num(we, 2),
        "wind_mean_calibrated_north": _num(wn_k, 2),
        "wind_mean_calibrated_east": _num(we_k, 2),
        "source": kind,
        **_attitude_block(flight, kind, k),
    }


def _attitude_block(flight: Flight, kind: str, k: float) -> dict:
    """``fit`` (attitude source) or ``attitude_comparison`` (anemometer and attitude both in the log)."""
    from homewind.core.attitude import compare_winds

    if kind == "attitude":
        fit = flight.airflow_meta.fit or {}
        return {"fit": {key: _num(v, 4) if isinstance(v, float) else v for key, v in fit.items()}}
    if not flight.has_attitude:
        return {}
    cmp = compare_winds(flight, k)
    if cmp is None:
        return {}
    if "reason" in cmp:
        return {"attitude_comparison": {"reason": cmp["reason"]}}
    return {"attitude_comparison": {"rms_diff_m_s": _num(cmp["rms_diff_m_s"], 3), "corr_north": _num(cmp["corr_north"], 3),
                                    "corr_east": _num(cmp["corr_east"], 3), "windows": cmp["windows"]}}


def _attitude_airflow(flight: Flight) -> Flight:
    """Without an anemometer: the virtual airflow from the attitude (DESIGN §3.4), or a warning saying why not."""
    from homewind.core.attitude import with_attitude_airflow

    if flight.has_airflow:
        return flight
    out, reason = with_attitude_airflow(flight)
    if reason is not None and flight.has_attitude:
        return flight.with_warning(f"wind from attitude not used: {reason}")
    return out


def _chosen_airflow(flight: Flight, airflow: str, log_name: str) -> Flight:
    """``airflow`` = ``attitude`` or ``none``: the log's own airflow (a merged anemometer) set aside.

    Not a warning: the user asked for it, and the summary's ``airflow.source`` says what is used.
    """
    from homewind.core.attitude import with_attitude_airflow

    bare = flight.without_airflow()
    if airflow == "none":
        return bare
    out, reason = with_attitude_airflow(bare)
    if reason is not None:
        raise RequestError(f"the wind from attitude cannot be fitted on {log_name}: {reason}", "airflow")
    return out


def airflow_source(flight: Flight) -> str | None:
    """ "anemometer", "attitude" or None."""
    if not flight.has_airflow:
        return None
    meta = flight.airflow_meta
    return meta.kind if meta is not None else "anemometer"


def analyze_summary(flight: Flight) -> dict:
    """The analyze JSON (docs/architecture.md): flight facts, forward phase, airflow, checks.

    Units: metres, seconds, Hz, m/s, percent of the dead-reckoned path length. Drift
    figures are None without GNSS, ``airflow`` is None without airflow, the axis check's
    RMS values are None without GNSS. JSON-serialisable (no NaN).
    """
    fwd = reconstruct(flight)
    axis = checks.axis_check(flight)
    warnings = list(flight.warnings)
    if axis.warning:
        warnings.append(f"axis check: {axis.warning}")
    height = checks.height_check(flight)
    if height.warning:
        warnings.append(f"height check: {height.warning}")
    airflow = _airflow_summary(flight, warnings)
    scale = checks.scale_check(flight)
    drift = checks.drift_check(fwd.drift_max_m, fwd.path_length_m)
    reasons = [f"{what} check: {w}" for what, w in (("axis", axis.warning), ("height", height.warning),
                                                     ("scale", scale.warning), ("drift", drift.warning)) if w]
    # axis and height are listed above already; the new checks join the one list a UI shows
    warnings += [f"{what} check: {w}" for what, w in (("scale", scale.warning), ("drift", drift.warning)) if w]
    verdict = "reject" if reasons else ("warning" if warnings else "ok")
    return {
        "flight": {
            "dialect": flight.dialect,
            "record_version": flight.record_version,
            "aircraft": flight.aircraft,
            "samples": flight.samples,
            "duration_s": _num(flight.duration_s, 3),
            "rate_hz": _num(flight.rate_hz, 2),
            "has_gnss": flight.has_gnss,
            "has_airflow": flight.has_airflow,
            "has_attitude": flight.has_attitude,
            "attitude_columns": list(flight.attitude_columns) if flight.has_attitude else [],
            "airflow_source": airflow_source(flight),
            "warnings": warnings,
        },
        "forward": {
            "path_length_m": _num(fwd.path_length_m, 2),
            "max_distance_m": _num(fwd.max_distance_m, 2),
            "drift_max_m": _num(fwd.drift_max_m, 2),
            "drift_final_m": _num(fwd.drift_final_m, 2),
            "drift_rms_m": _num(fwd.drift_rms_m, 2),
            "drift_max_pct": _num(fwd.drift_max_pct, 2),
            "drift_final_pct": _num(fwd.drift_final_pct, 2),
            "drift_rms_pct": _num(fwd.drift_rms_pct, 2),
            "loss_time_default_s": _num(fwd.default_loss_time_s, 3),
        },
        "airflow": airflow,
        "checks": {
            "axis": {
                "best": axis.best,
                "current_rms_m": _num(axis.current_rms_m, 2),
                "best_rms_m": _num(axis.best_rms_m, 2),
                "warning": axis.warning,
            },
            "reread": _reread(axis, height),
            "scale": _scale_summary(scale),
            "drift": {"state": drift.state, "floor_m": drift.floor_m, "limit_pct": drift.limit_pct,
                      "warning": drift.warning},
            "verdict": verdict,
            "reasons": reasons,
        },
    }


def _reread(axis: checks.AxisCheck, height: checks.AxisCheck) -> dict | None:
    """The convention keys that re-read the log the way the checks prefer (``ingest.convention``), or None."""
    out = {}
    if axis.warning:
        out["convention"] = axis.best
    if height.warning:
        out["height_convention"] = height.best
    return out or None


def _scale_summary(scale: checks.ScaleCheck) -> dict:
    def one(a: checks.AxisScale | None) -> dict | None:
        if a is None:
            return None
        return {"slope": _num(a.slope, 3), "corr": _num(a.corr, 3), "windows": a.windows,
                "travel_m": _num(a.travel_m, 1), "state": a.state}
    return {"state": scale.state, "north": one(scale.north), "east": one(scale.east),
            "window_s": checks.SCALE_WINDOW_S, "tolerance": checks.SCALE_TOLERANCE, "warning": scale.warning}
