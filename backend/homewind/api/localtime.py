"""Where and when a flight took off, as the library shows it: the home point and the local start time.

* ``home``: latitude/longitude [deg] of the takeoff fix (the origin of the local north/east frame,
  :func:`homewind.core.forward.origin_index`) with the metres per degree of the projection the
  tracks use (:func:`homewind.core.geo.radii_of_curvature`), so the dashboard can put local metres
  on a base map with the same equirectangular projection. None without GNSS or when the location
  was stripped.
* ``timezone``: the IANA zone of the home point, looked up **offline** by ``timezonefinder`` (it
  ships the zone polygons; no request leaves the machine). None at sea or without a home point.
* ``local_start``: the log's absolute UTC start (``Flight.start_utc``) in that zone, ISO 8601 with
  its offset; None when either is unknown: the dashboard then says "time unknown". We never guess
  a zone from the UTC offset of a local clock: a FlightReader 12-hour clock says nothing reliable.

The zone finder takes ~0.5–2.5 s to load its data the first time, so it is created once per process
and only when a flight with a home point is stored.
"""

from __future__ import annotations

import math
import threading
from datetime import UTC, datetime
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

import numpy as np

from homewind.core.forward import origin_index
from homewind.core.geo import radii_of_curvature
from homewind.flight import Flight

_finder = None
_finder_lock = threading.Lock()


def _timezone_finder():
    global _finder
    with _finder_lock:
        if _finder is None:
            from timezonefinder import TimezoneFinder  # loads its polygons: only when first needed

            _finder = TimezoneFinder()
        return _finder


def home_point(flight: Flight) -> dict | None:
    """``{"lat", "lon", "m_per_deg_lat", "m_per_deg_lon"}`` of the takeoff fix, or None."""
    if flight.lat is None or not flight.has_gnss:
        return None
    i0 = origin_index(flight)
    if i0 is None:
        return None
    lat, lon = float(flight.lat[i0]), float(flight.lon[i0])
    if not (math.isfinite(lat) and math.isfinite(lon)):
        return None
    m, n = radii_of_curvature(lat)
    return {"lat": lat, "lon": lon, "m_per_deg_lat": float(np.deg2rad(m)),
            "m_per_deg_lon": float(np.deg2rad(n * math.cos(math.radians(lat))))}


def timezone_of(home: dict | None) -> str | None:
    """IANA time zone at the home point (offline lookup), or None."""
    if home is None:
        return None
    try:
        return _timezone_finder().timezone_at(lat=home["lat"], lng=home["lon"])
    except ValueError:  # out-of-range coordinates
        return None


def local_start(start_utc: str | datetime | None, timezone: str | None) -> str | None:
    """The UTC start in ``timezone`` as ISO 8601 with its offset (seconds), or None."""
    if not start_utc or not timezone:
        return None
    start = datetime.fromisoformat(start_utc) if isinstance(start_utc, str) else start_utc
    if start.tzinfo is None:
        start = start.replace(tzinfo=UTC)
    try:
        zone = ZoneInfo(timezone)
    except (ZoneInfoNotFoundError, ValueError):
        return None
    return start.astimezone(zone).isoformat(timespec="seconds")


def place_and_time(flight: Flight) -> dict:
    """The metadata keys stored with a flight: ``home`` and ``timezone``."""
    home = home_point(flight)
    return {"home": home, "timezone": timezone_of(home)}
