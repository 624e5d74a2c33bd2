"""The :class:`Flight` model: what every layer of Homewind speaks.

A flight is a set of equally long float64 arrays on one time base, in SI units
and the conventions of the design notes:

* ``t`` [s] from the first kept sample, strictly increasing (duplicate
  timestamps are dropped by the parsers; gaps are kept);
* ``v_north``, ``v_east`` [m/s] ground velocity (DJI ``xSpeed`` is north,
  ``ySpeed`` is east), ``v_up`` [m/s] positive **up** (DJI ``zSpeed`` is
  positive down and is negated by the parsers);
* ``height`` [m] above takeoff; ``yaw`` [deg] clockwise from north in [0, 360);
* ``lat``, ``lon`` [deg] WGS-84, NaN where there is no GNSS fix, and
  ``gnss_valid`` (bool) saying where there is one;
* optional airflow ``airflow_north``, ``airflow_east`` [m/s]: the anemometer
  reading rotated into north/east by the drone's yaw (the paper's northR,
  eastR), i.e. the air velocity relative to the moving drone, a = w - v. NaN
  and ``airflow_valid`` False where the sensor had no valid sample.

Scalar metadata: ``start_utc`` (absolute UTC time of ``t = 0`` when the log
has it), ``dialect``, ``source`` (the file name the user gave), ``warnings``,
``aircraft`` (the aircraft model as the export or the column mapping names it,
e.g. ``"Matrice 600 Pro"``, ``"P4 Professional"``, ``"Mavic2"``; None when the log
does not say: it is never guessed from a file name; ``homewind.core.airframe``
turns it into rated speeds) and, when airflow was attached, :class:`AirflowMeta`
with the alignment figures. ``gnss_north``/``gnss_east`` [m] are set only on location-stripped
flights: the GNSS track already projected to the local frame (lat/lon are then
NaN while ``gnss_valid`` still says where the fix was).

Attitude (optional, ``pitch`` and ``roll`` together, None when the log has none or its
columns were refused by the parser, NaN where a sample has none), in degrees, DJI's
conventions (Euler angles of the body frame forward-right-down against north-east-down,
the order yaw, pitch, roll):

* ``pitch`` [deg] **negative = nose down**: a multirotor accelerating or flying forward
  pitches nose down;
* ``roll`` [deg] **positive = right side down**: banking to move to its right;
* yaw stays ``yaw`` [deg, clockwise from north].

Checked on every real log in ../shared/realdata (tests/ingest/test_attitude_realdata.py): on
samples whose body-forward (body-right) ground acceleration exceeds 0.3 m/s²,
corr(a_forward, −pitch) = 0.84 / 0.92 / 0.93 / 0.59 / 0.78 and corr(a_right, roll) = 0.76 /
0.80 / 0.93 / 0.91 / 0.90 (DJI Mini 2 Airdata, Phantom 4 Pro TXTlogToCSV, Matrice 100 flights
1 / 100 / 201 from the quaternion), with slopes near 1/g = 5.8 deg per m/s², the tilt that
accelerates a multirotor (Phantom 4 Pro 7.0 / 5.6, Matrice 100 flight 1 5.7 / 6.0); a flipped
sign would make them negative. The Matrice 600 Pro merge agrees on roll (0.82, slope 5.8) and
only weakly on pitch (0.41 on its strongest forward manoeuvres, see the ``nmt-m600p`` preset).
``attitude_columns`` names the columns the attitude came from (as the header writes them),
empty without attitude.

DJI's own wind estimate, where the export carries one (FlightReader / PhantomHelp
``WEATHER.windSpeed`` + ``WEATHER.windDirection``): ``dji_wind_north``, ``dji_wind_east``
[m/s], the air mass's velocity over the ground ("blowing towards", like ``w`` in DESIGN §1),
NaN where the export has no value. A comparison only, never used as the truth.

``record_version``: the format version of a raw DJI flight record (dialect ``"dji-txt"``,
decoded by :mod:`homewind.ingest.dji_raw`), None for every other source.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from datetime import datetime

import numpy as np

FLOAT_FIELDS = ("t", "v_north", "v_east", "v_up", "height", "yaw", "lat", "lon")
AIRFLOW_FIELDS = ("airflow_north", "airflow_east")
LOCAL_GNSS_FIELDS = ("gnss_north", "gnss_east")
ATTITUDE_FIELDS = ("pitch", "roll")
DJI_WIND_FIELDS = ("dji_wind_north", "dji_wind_east")
OPTIONAL_FLOAT_FIELDS = AIRFLOW_FIELDS + LOCAL_GNSS_FIELDS + ATTITUDE_FIELDS + DJI_WIND_FIELDS

DIALECTS = ("airdata", "flightreader", "txtlog2csv", "dji-log-parser", "litchi", "djiparsetxt", "dji-txt", "mapped",
            "synthetic")


@dataclass(frozen=True)
class AirflowMeta:
    """How the airflow was obtained: an anemometer log read and aligned to the flight, or the attitude.

    ``lag_s`` [s] is the shift added to the anemometer clock (after the user's
    clock offset) that best aligns -a with v; ``lag_score`` is the normalised
    cross-correlation at that lag (1 = perfect); ``samples_valid`` and
    ``samples_invalid`` count the anemometer records (not the resampled ones).
    """

    source: str
    samples_valid: int
    samples_invalid: int
    lag_s: float
    lag_score: float
    clock_offset_s: float = 0.0
    orientuv: str = "std"
    aligned_by: str = "time"  # "time" (absolute clocks), "xcorr" (no common clock), "merged", "attitude"
    # where the airflow comes from: "anemometer" (a sensor) or "attitude" (the tilt law of
    # homewind.core.attitude, a virtual sensor; ``fit`` then holds its coefficients and quality)
    kind: str = "anemometer"
    fit: dict | None = None


@dataclass(frozen=True)
class Flight:
    """A flight log in SI units on one time base. See the module docstring for units."""

    t: np.ndarray
    v_north: np.ndarray
    v_east: np.ndarray
    v_up: np.ndarray
    height: np.ndarray
    yaw: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    gnss_valid: np.ndarray
    airflow_north: np.ndarray | None = None
    airflow_east: np.ndarray | None = None
    airflow_valid: np.ndarray | None = None
    start_utc: datetime | None = None
    dialect: str = "mapped"
    source: str = ""
    warnings: tuple[str, ...] = field(default_factory=tuple)
    airflow_meta: AirflowMeta | None = None
    gnss_north: np.ndarray | None = None
    gnss_east: np.ndarray | None = None
    aircraft: str | None = None
    pitch: np.ndarray | None = None
    roll: np.ndarray | None = None
    attitude_columns: tuple[str, ...] = field(default_factory=tuple)
    dji_wind_north: np.ndarray | None = None
    dji_wind_east: np.ndarray | None = None
    record_version: int | None = None

    def __post_init__(self) -> None:
        n = None
        for name in FLOAT_FIELDS + OPTIONAL_FLOAT_FIELDS:
            value = getattr(self, name)
            if value is None:
                continue
            arr = np.ascontiguousarray(value, dtype=np.float64)
            if arr.ndim != 1:
                raise ValueError(f"Flight.{name} must be one-dimensional")
            if n is None:
                n = arr.size
            elif arr.size != n:
                raise ValueError(f"Flight.{name} has {arr.size} samples, expected {n}")
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        for name in ("gnss_valid", "airflow_valid"):
            value = getattr(self, name)
            if value is None:
                continue
            arr = np.ascontiguousarray(value, dtype=bool)
            if arr.shape != (n,):
                raise ValueError(f"Flight.{name} must have {n} samples")
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        for a, b in (AIRFLOW_FIELDS, ATTITUDE_FIELDS, DJI_WIND_FIELDS):
            if (getattr(self, a) is None) != (getattr(self, b) is None):
                raise ValueError(f"{a} and {b} go together")
        if self.airflow_north is not None and self.airflow_valid is None:
            valid = np.isfinite(self.airflow_north) & np.isfinite(self.airflow_east)
            valid.flags.writeable = False
            object.__setattr__(self, "airflow_valid", valid)
        if n is not None and n >= 2 and not np.all(np.diff(self.t) > 0):
            raise ValueError("Flight.t must be strictly increasing")
        object.__setattr__(self, "warnings", tuple(self.warnings))
        # the column names describe the attitude arrays: none without them
        columns = tuple(str(c) for c in self.attitude_columns) if self.pitch is not None else ()
        object.__setattr__(self, "attitude_columns", columns)
        if self.aircraft is not None:
            name = str(self.aircraft).strip()
            object.__setattr__(self, "aircraft", name or None)

    # -- derived facts -------------------------------------------------------------
    @property
    def samples(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def duration_s(self) -> float:
        """t[-1] - t[0] [s]."""
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0

    @property
    def rate_hz(self) -> float:
        """Median sample rate [Hz] (robust to gaps)."""
        if self.t.size < 2:
            return 0.0
        return float(1.0 / np.median(np.diff(self.t)))

    @property
    def has_gnss(self) -> bool:
        """True when at least two samples have a GNSS fix."""
        return bool(np.count_nonzero(self.gnss_valid) >= 2)

    @property
    def has_airflow(self) -> bool:
        """True when airflow is attached and has at least one valid sample."""
        return self.airflow_valid is not None and bool(np.any(self.airflow_valid))

    @property
    def airflow_from_attitude(self) -> bool:
        """True when the airflow is the virtual one fitted from the attitude (no anemometer flew)."""
        return self.airflow_meta is not None and self.airflow_meta.kind == "attitude"

    @property
    def has_attitude(self) -> bool:
        """True when pitch and roll are present and at least one sample has both."""
        if self.pitch is None or self.roll is None:
            return False
        return bool(np.any(np.isfinite(self.pitch) & np.isfinite(self.roll)))

    @property
    def has_dji_wind(self) -> bool:
        """True when the export's own wind estimate is present with at least one value."""
        if self.dji_wind_north is None or self.dji_wind_east is None:
            return False
        return bool(np.any(np.isfinite(self.dji_wind_north) & np.isfinite(self.dji_wind_east)))

    def replace(self, **changes) -> Flight:
        """A copy with some fields changed (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)

    def without_airflow(self) -> Flight:
        """A copy with no airflow at all (arrays and their metadata)."""
        return dataclasses.replace(self, airflow_north=None, airflow_east=None, airflow_valid=None, airflow_meta=None)

    def with_warning(self, message: str) -> Flight:
        """A copy with one more warning."""
        return dataclasses.replace(self, warnings=self.warnings + (message,))

    def slice(self, start: int, stop: int) -> Flight:
        """Samples ``start:stop`` with ``t`` kept as is."""
        changes = {}
        for name in FLOAT_FIELDS + OPTIONAL_FLOAT_FIELDS + ("gnss_valid", "airflow_valid"):
            value = getattr(self, name)
            if value is not None:
                changes[name] = value[start:stop]
        return dataclasses.replace(self, **changes)

    def without_location(self, gnss_north: np.ndarray, gnss_east: np.ndarray) -> Flight:
        """A copy with lat/lon replaced by NaN, the GNSS track kept as local north/east [m].

        Used by ``strip_location``: the caller projects the GNSS track first
        (``homewind.core.geo``) and passes it here; absolute coordinates and the
        absolute start time are dropped. Attitude and DJI's wind estimate say nothing
        about where the flight was and are kept.
        """
        nan = np.full(self.samples, np.nan)
        return dataclasses.replace(
            self, lat=nan, lon=nan, gnss_north=gnss_north, gnss_east=gnss_east, start_utc=None
        )

