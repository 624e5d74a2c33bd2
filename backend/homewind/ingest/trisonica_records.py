"""TriSonica Mini records: field ranges, error sentinels, tokens, one record -> fields.

Shared by the line reader (:mod:`homewind.ingest.trisonica`) and the logger-CSV reader
(:mod:`homewind.ingest.trisonica_csv`). Units: U, V, W, S [m/s], T [°C], P [hPa],
H [%], D, MD, TD [deg].
"""

from __future__ import annotations

import math
import re
from datetime import UTC, datetime, tzinfo

import numpy as np

# The TriSonica Mini's specified wind range is 0-50 m/s (manual, specifications), so a
# component beyond ±50 m/s is junk (e.g. the ``W -150.37`` seen in real logs).
WIND_COMPONENT_LIMIT_MS = 50.0
# Plausible ranges [lo, hi] for the other fields we recognise. T: the sensor's operating
# range, -40..85 °C (a faulted sensor prints ``T 55889220.00``); P: any air pressure a
# drone meets [hPa]; H: relative humidity [%]; S: 3D speed up to sqrt(3)·50 m/s.
FIELD_RANGES: dict[str, tuple[float, float]] = {
    "U": (-WIND_COMPONENT_LIMIT_MS, WIND_COMPONENT_LIMIT_MS),
    "V": (-WIND_COMPONENT_LIMIT_MS, WIND_COMPONENT_LIMIT_MS),
    "W": (-WIND_COMPONENT_LIMIT_MS, WIND_COMPONENT_LIMIT_MS),
    "S": (0.0, 87.0),
    "S2": (0.0, 71.0),
    "D": (0.0, 360.0),
    "DV": (-90.0, 90.0),
    "T": (-40.0, 85.0),
    "C": (300.0, 400.0),  # speed of sound [m/s]
    "H": (0.0, 100.0),
    "P": (300.0, 1100.0),
    "PI": (-90.0, 90.0),
    "RO": (-180.0, 180.0),
    "MD": (0.0, 360.0),
    "TD": (0.0, 360.0),
}
# Tags the sensor prints (manual; AX.., MX.. are the level and compass raw axes).
KNOWNTAGS = frozenset(FIELD_RANGES) | {"AD", "AX", "AY", "AZ", "MX", "MY", "MZ", "PX", "PY", "PZ"}
# The firmware's error sentinel is printed as -99.x (e.g. ``P -099.70``) in fields whose
# range contains it (roll); any value in this interval is treated as "no reading".
SENTINEL_LO, SENTINEL_HI = -100.0, -99.0
MAX_WARNINGS = 20  # per-line notes kept for the user; the counts cover every line

NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)")
NUM_FULL = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)\Z")
TAG = re.compile(r"[A-Za-z][A-Za-z0-9]{0,3}\Z")
TAG_SIGNED = re.compile(r"([A-Za-z][A-Za-z]{0,2}[0-9]?)([-+](?:\d+\.?\d*|\.\d+))\Z")  # "V-00.02"
ISO = re.compile(
    r"\s*(\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}(?::\d{2}(?:[.,]\d{1,9})?)?(?:Z|[+-]\d{2}(?::?\d{2})?)?)"
    r"(?=[\s,;]|\Z)[\s,;]*"
)
EPOCH = re.compile(r"\s*(\d{10}(?:\.\d{1,9})?)(?=[\s,;]|\Z)[\s,;]*")  # 10 digits: 2001..2286
# a data logger's clock prefix YY:MM:DD:HH:MM:SS(.mmm), e.g. " 23:11:01:17:39:22.316" (2023-11-01)
LOGGER = re.compile(r"\s*(\d{2}:\d{2}:\d{2}:\d{2}:\d{2}:\d{2}(?:\.\d{1,6})?)(?=[\s,;]|\Z)[\s,;]*")
# The longest record the sensor prints, every tag on (the ArduPilot example line in
# ../shared/realdata/trisonica-lines), is 230 characters, plus a logger's timestamp (~35): a longer
# line is no record. It is an invalid sample, never split into tokens (a 24 MB line took 10 s and
# 0.5 GB to tokenise).
MAX_RECORD_CHARS = 1024
MAX_IGNORED_NAMES = 20  # distinct ignored field names kept for the note (the counts cover every line)
SPLIT = re.compile(r"[\s,;]+")



class Collector:
    """Accumulates records and per-field problems while a file is read."""

    def __init__(self, name: str):
        self.name = name
        self.t: list[float] = []
        self.uvw: list[tuple[float, float, float]] = []
        self.ok: list[bool] = []
        self.lines: list[int] = []
        self.untimed_invalid = 0
        self.absolute = True  # False when the times are relative (no clock)
        self.untagged_line = 0  # first line of untagged values read without an order
        self.field_invalid: dict[str, int] = {}
        self.warnings: list[str] = []
        self.tags_read: set[str] = set()  # field tags with a value, as read
        self.ignored: set[str] = set()  # tokens that are no field tag with a value (serial numbers, battery%)

    def note(self, line: int, message: str) -> None:
        if len(self.warnings) < MAX_WARNINGS:
            self.warnings.append(f"{self.name}:{line}: {message}")

    def bad_field(self, line: int, tag: str, raw: str) -> None:
        self.field_invalid[tag] = self.field_invalid.get(tag, 0) + 1
        self.note(line, f"field {tag!r}: invalid value {raw[:20]!r}")

    def add(self, line: int, t: float, fields: dict[str, float]) -> None:
        u, v, w = (fields.get(k, NAN) for k in ("U", "V", "W"))
        ok = math.isfinite(u) and math.isfinite(v)
        if not ok and not any(k in fields for k in ("U", "V")):
            self.note(line, "no U/V values in this record")
        self.t.append(t)
        self.uvw.append((u, v, w))
        self.ok.append(ok)
        self.lines.append(line)


# plain floats, not numpy scalars: this runs per value of every record (~25 000 in a 15-minute log)
NAN = math.nan
_ANY = (-math.inf, math.inf)


def check_value(tag: str, raw: str) -> float:
    """``raw`` as a float in the tag's unit (m/s, °C, hPa, %, deg) if it is a plausible
    reading for ``tag`` (:data:`FIELD_RANGES`), else NaN (a −99.x sentinel or junk)."""
    if not NUM_FULL.match(raw):
        return NAN
    x = float(raw)
    if not math.isfinite(x) or SENTINEL_LO <= x <= SENTINEL_HI:
        return NAN
    lo, hi = FIELD_RANGES.get(tag, _ANY)
    return x if lo <= x <= hi else NAN


def tokens(text: str) -> list[str]:
    """Split a record on spaces, commas, semicolons and ``TAG:`` colons; split ``V-00.02``."""
    out: list[str] = []
    for tok in SPLIT.split(text.replace(":", " ").replace("=", " ")):
        if not tok:
            continue
        m = TAG_SIGNED.match(tok)
        out.extend((m.group(1), m.group(2)) if m else (tok,))
    return out


def parse_record(
    text: str, order: list[str] | None, col: Collector, line: int
) -> dict[str, float] | None:
    """One record -> {TAG: value or NaN}; None when the line has nothing we can read."""
    toks = tokens(text)
    if not toks:
        return None
    fields: dict[str, float] = {}
    if any(TAG.match(t) for t in toks):
        i = 0
        while i < len(toks):
            tag = toks[i]
            if TAG.match(tag) and i + 1 < len(toks) and not TAG.match(toks[i + 1]):
                tag = tag.upper()
                value = check_value(tag, toks[i + 1])
                if math.isnan(value) and tag in KNOWNTAGS:
                    col.bad_field(line, tag, toks[i + 1])
                fields.setdefault(tag, value)
                col.tags_read.add(tag)
                i += 2
            else:
                # a word that tags no value (a logger's "SN150", "Battery%", "BATTV"): ignored, and named
                if not NUM_FULL.match(tag) and len(col.ignored) < MAX_IGNORED_NAMES:
                    col.ignored.add(tag[:16])
                i += 1
        return fields or None
    if not all(NUM_FULL.match(t) for t in toks):
        return None  # neither tagged nor positional values: junk
    if order is None:
        # Positional values need the configured order; fatal only if nothing else is readable.
        col.untagged_line = col.untagged_line or line
        return None
    if len(toks) != len(order):
        col.note(line, f"{len(toks)} values where the order has {len(order)}")
        return None
    for tag, raw in zip(order, toks, strict=True):
        value = check_value(tag, raw)
        if math.isnan(value):
            col.bad_field(line, tag, raw)
        fields[tag] = value
    return fields


def iso_to_epoch(text: str, naive_tz: tzinfo | None) -> float:
    """ISO-8601 text -> s since the epoch; naive times are in ``naive_tz`` (default UTC).

    Raises ValueError/OverflowError on impossible dates.
    """
    dt = datetime.fromisoformat(text.replace(",", ".").replace("Z", "+00:00"))
    if dt.tzinfo is None:
        dt = dt.replace(tzinfo=naive_tz or UTC)
    return dt.timestamp()


def logger_to_epoch(text: str, naive_tz: tzinfo | None) -> float:
    """A data logger's ``YY:MM:DD:HH:MM:SS(.fff)`` clock -> s since the epoch (20YY; zone ``naive_tz``,
    default UTC, as for ISO times without a zone). Raises ValueError on impossible dates."""
    date_time, _, frac = text.partition(".")
    yy, mo, dd, hh, mi, ss = (int(x) for x in date_time.split(":"))
    micro = int((frac + "000000")[:6]) if frac else 0
    dt = datetime(2000 + yy, mo, dd, hh, mi, ss, micro, tzinfo=naive_tz or UTC)
    return dt.timestamp()


def start_epoch(start_utc: datetime | None) -> float:
    """``start_utc`` as s since the epoch (naive = UTC); NaN for None."""
    if start_utc is None:
        return np.nan
    if start_utc.tzinfo is None:
        start_utc = start_utc.replace(tzinfo=UTC)
    return start_utc.timestamp()
