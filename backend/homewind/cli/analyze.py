"""``homewind analyze LOG``: what a flight log holds, how well dead reckoning follows GNSS, sanity checks.

Prints a short table with units, or with ``--json`` exactly the analyze JSON of
docs/architecture.md. Bad input exits with status 2 and one ``FILE:LINE: what is wrong``
line on stderr (the frame in :mod:`homewind.cli` does that for every HomewindError).
"""

from __future__ import annotations

import argparse
import json
import re
import sys

from homewind.cli.rescue import AIRFLOW_HELP, UTC_OFFSET_HELP
from homewind.core.airflow import ORIENTUV
from homewind.errors import RequestError
from homewind.service.defaults import AIRFLOW_CHOICES

# a TriSonica field tag: S, S2, D, DV, U, V, W, T, C, H, DP, P, AD, PI, RO, MD, TD, ...
_TAG = re.compile(r"[A-Z][A-Z0-9]{0,3}\Z")


def register(subparsers) -> None:
    """Add the ``analyze`` sub-command to ``subparsers``."""
    p = subparsers.add_parser(
        "analyze",
        help="summarise a flight log: dead-reckoning drift, default GNSS-loss time, airflow checks",
        description="Read a flight log (any DJI CSV dialect, a raw DJI flight record v1–12 or a mapped research "
        "CSV), attach a TriSonica log if given, and say what it holds: dialect, duration, distance, how far dead "
        "reckoning on the logged velocities drifts from GNSS, the default GNSS-loss moment, the axis, height, "
        "scale and airflow checks, and the wind estimated from attitude. A table with units, or --json for the "
        "analyze JSON of docs/architecture.md; bad input exits 2 with FILE:LINE:COLUMN: what is wrong.",
    )
    p.add_argument("log", metavar="LOG", help="flight-log CSV (DJI export or a mapped research CSV)")
    p.add_argument("--anemometer", metavar="FILE", help="TriSonica Mini log to attach")
    p.add_argument(
        "--mapping",
        metavar="PRESET_OR_JSON",
        help="column mapping for merged CSVs: a preset name (nmt-m600p, cmu-m100), a JSON object or a JSON file",
    )
    p.add_argument(
        "--clock-offset", type=float, default=0.0, metavar="SECONDS",
        help="seconds added to the anemometer clock before alignment (default 0)",
    )
    p.add_argument("--orientuv", choices=ORIENTUV, default="std", help="TriSonica U/V convention (default std)")
    p.add_argument(
        "--anemometer-order", metavar="S,D,U,V,W,T",
        help="field order of untagged anemometer lines, comma-separated",
    )
    p.add_argument("--anemometer-rate", type=float, metavar="HZ", help="record rate of anemometer lines without a clock")
    p.add_argument("--anemometer-start", metavar="ISO_TIME",
                   help="UTC time of the first anemometer line without a clock, e.g. 2023-04-19T14:10:05Z")
    p.add_argument("--airflow", choices=AIRFLOW_CHOICES, default="auto", help=AIRFLOW_HELP)
    p.add_argument("--utc-offset", type=float, metavar="HOURS", help=UTC_OFFSET_HELP)
    p.add_argument("--json", action="store_true", help="print the analyze JSON instead of a table")
    p.set_defaults(func=run)


def _order(text: str | None) -> list[str] | None:
    if text is None:
        return None
    fields = [f.strip().upper() for f in text.split(",") if f.strip()]
    bad = [f for f in fields if not _TAG.match(f)]
    if bad:
        raise RequestError(f"{', '.join(bad)} is not a field tag (e.g. S,D,U,V,W,T)", "--anemometer-order")
    if "U" not in fields or "V" not in fields:
        raise RequestError("the order must contain U and V", "--anemometer-order")
    return fields


def _fmt(value, unit: str = "", digits: int = 2) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}f}{unit}"
    return f"{value}{unit}"


def format_summary(summary: dict, name: str) -> str:
    """The human-readable table of an analyze summary (units in every row)."""
    fl, fw, af, ax = summary["flight"], summary["forward"], summary["airflow"], summary["checks"]["axis"]
    dialect = fl["dialect"]
    if fl.get("record_version") is not None:
        dialect += f" (raw DJI flight record, format version {fl['record_version']})"
    rows = [
        ("dialect", dialect),
        ("samples", f"{fl['samples']} over {_fmt(fl['duration_s'], ' s', 1)} at {_fmt(fl['rate_hz'], ' Hz', 1)}"),
        ("GNSS / airflow", f"{_fmt(fl['has_gnss'])} / {_fmt(fl['has_airflow'])}"
                           + (f" (from the {fl['airflow_source']})" if fl.get("airflow_source") else "")),
        ("path length (dead reckoning)", _fmt(fw["path_length_m"], " m", 1)),
        ("max distance from home", _fmt(fw["max_distance_m"], " m", 1)),
    ]
    if fw["drift_max_m"] is not None:
        for key in ("max", "final", "rms"):
            label = "RMS" if key == "rms" else key
            rows.append(
                (f"drift vs GNSS, {label}", f"{_fmt(fw[f'drift_{key}_m'], ' m')} ({_fmt(fw[f'drift_{key}_pct'], ' %')})")
            )
    else:
        rows.append(("drift vs GNSS", "n/a (no GNSS in the log)"))
    rows.append(("default GNSS-loss time", _fmt(fw["loss_time_default_s"], " s", 1)))
    if ax["current_rms_m"] is not None:
        rows.append(("axis check (RMS vs GNSS)", f"as logged {_fmt(ax['current_rms_m'], ' m')}, best '{ax['best']}' "
                     f"{_fmt(ax['best_rms_m'], ' m')}"))
    rows += _check_rows(summary["checks"])
    if af is not None:
        rows += [
            ("airflow samples valid / invalid", f"{af['samples_valid']} / {af['samples_invalid']}"),
            ("airflow lag / score", f"{_fmt(af['lag_s'], ' s')} / {_fmt(af['lag_score'], '', 3)}"),
            ("corr(v, airflow) north / east", f"{_fmt(af['corr_north'], '', 3)} / {_fmt(af['corr_east'], '', 3)}"),
            ("airflow calibration k", _fmt(af["calibration_k"], "", 3)),
            ("mean wind (moving, k = 1) N / E",
             f"{_fmt(af['wind_mean_north'], ' m/s')} / {_fmt(af['wind_mean_east'], ' m/s')}"),
            ("mean wind (moving, with k) N / E",
             f"{_fmt(af['wind_mean_calibrated_north'], ' m/s')} / {_fmt(af['wind_mean_calibrated_east'], ' m/s')}"),
        ]
        fit = af.get("fit")
        if fit:
            rows.append(("tilt law (attitude source)", f"R² {_fmt(fit.get('r2'), '', 2)}, residual "
                         f"{_fmt(fit.get('rms_m_s'), ' m/s')}, slope {_fmt(fit.get('c1'), ' m/s', 1)}, scale {fit.get('scale')}"))
        cmp = af.get("attitude_comparison")
        if cmp and cmp.get("rms_diff_m_s") is not None:
            rows.append(("wind from attitude vs anemometer", f"RMS {_fmt(cmp['rms_diff_m_s'], ' m/s')} on "
                         f"{cmp['windows']} 30 s means, corr {_fmt(cmp['corr_north'], '', 2)} / "
                         f"{_fmt(cmp['corr_east'], '', 2)}"))
        elif cmp:
            rows.append(("wind from attitude vs anemometer", f"not fitted: {cmp.get('reason')}"))
    width = max(len(k) for k, _ in rows)
    lines = [name] + [f"  {k:<{width}}  {v}" for k, v in rows]
    lines += [f"  warning: {w}" for w in fl["warnings"]]
    return "\n".join(lines)


def _check_rows(ch: dict) -> list[tuple[str, str]]:
    """Rows of the issue-10 checks: GNSS scale per axis, the drift verdict, the overall verdict."""
    rows = []
    scale = ch.get("scale") or {}
    axes = [(k, scale.get(k)) for k in ("north", "east")]
    parts = [f"{k} {_fmt(a['slope'], '', 3)} (corr {_fmt(a['corr'], '', 3)})" if a and a.get("slope") is not None
             else f"{k} not enough motion" for k, a in axes if a is not None]
    if parts:
        rows.append(("GNSS / logged velocity scale", ", ".join(parts) + f" -> {scale.get('state')}"))
    drift = ch.get("drift")
    if drift:
        rows.append(("drift check", f"{drift['state']} (floor {_fmt(drift['floor_m'], ' m', 0)}, limit "
                     f"{_fmt(drift['limit_pct'], ' %', 0)} of the path)"))
    if ch.get("verdict"):
        rows.append(("verdict of the checks", ch["verdict"] + (f" (re-read with {ch['reread']})" if ch.get("reread") else "")))
    return rows


def run(args: argparse.Namespace) -> int:
    """Run ``homewind analyze``; returns the exit status (errors are raised to the frame)."""
    from homewind.service.flights import analyze_summary, load_flight_files, parse_mapping_arg

    mapping = parse_mapping_arg(args.mapping) if args.mapping is not None else None
    flight = load_flight_files(
        args.log,
        args.anemometer,
        mapping=mapping,
        clock_offset_s=args.clock_offset,
        orientuv=args.orientuv,
        anemometer_order=_order(args.anemometer_order),
        anemometer_rate_hz=args.anemometer_rate,
        anemometer_start_utc=args.anemometer_start,
        airflow=args.airflow,
        utc_offset_h=args.utc_offset,
    )
    summary = analyze_summary(flight)
    if args.json:
        sys.stdout.write(json.dumps(summary, allow_nan=False) + "\n")
    else:
        sys.stdout.write(format_summary(summary, flight.source or args.log) + "\n")
    return 0
