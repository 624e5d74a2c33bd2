"""Physical plausibility at ingest: values no multirotor can reach are refused, or dropped when isolated.

Every parser's rows pass through :func:`plausible_rows` (from :func:`homewind.ingest.assemble.assemble`)
before anything is computed from them, so that an accepted flight can never make a later step
overflow (a speed of 1e308 mph was accepted and then broke the checks' SVD and the simulator).

The limits (SI units, after unit conversion) and where they come from:

* speeds: :data:`MAX_SPEED_MS` per axis (north, east, up) and for the horizontal speed;
* height above takeoff: :data:`MAX_HEIGHT_M`;
* time: every logged time within :data:`MAX_ABS_TIME_S` of the epoch (an elapsed-time column may be
  a UNIX clock); a step between consecutive rows of more than :data:`MAX_GAP_S`, or a log longer
  than :data:`MAX_DURATION_S`, is refused (not split: which part would be the flight the user meant?
  The message says where, so that the user can split the file);
* airflow and DJI's wind estimate beyond :data:`MAX_SPEED_MS` per axis are invalid samples (NaN),
  counted in a warning, like the anemometer's own junk.

A row breaking a limit is a **glitch** when it is isolated: in runs of at most
:data:`MAX_IMPLAUSIBLE_RUN` rows, at most :data:`MAX_IMPLAUSIBLE_SHARE` of the rows (but always a
few, :data:`MIN_IMPLAUSIBLE_ALLOWED`). Glitches are dropped with a warning naming the first line,
column and value (as the other row rules do: the left Riemann sum then spans the gap with the
sample before it). Anything more is a :class:`~homewind.errors.ParseError` naming the first such
line and column. A time glitch is a row whose time is more than :data:`MAX_GAP_S` from the median
of its neighbours (a window of ``2 * MAX_IMPLAUSIBLE_RUN + 1`` rows), so that a genuine jump in the
clock (every row after it is shifted) is told from one stray timestamp.
"""

from __future__ import annotations

import warnings

import numpy as np

from homewind.errors import ParseError, number

# [m/s] No multirotor flies faster: record quadcopters have been clocked at about 480 km/h
# (133 m/s, 2024); DJI's fastest aircraft, the DJI FPV, is rated 39 m/s (140 km/h). Also bounds the
# climb / descent rate (a falling multirotor's terminal speed is a few tens of m/s) and the airflow.
MAX_SPEED_MS = 150.0
# [m] above takeoff: beyond any multirotor's service ceiling (DJI's highest, with high-altitude
# propellers, is 7 000 m above sea level; rotors find no lift in the thin air much above that).
MAX_HEIGHT_M = 10_000.0
# [s] 2100-01-01T00:00:00Z as a UNIX time: the largest |time| a log's clock may show.
MAX_ABS_TIME_S = 4_102_444_800.0
# [s] No multirotor flies an hour without its log writing a row (DJI logs have gaps of tens of
# seconds, DESIGN §2.1): a longer step is two flights in one file, or a clock that jumped.
MAX_GAP_S = 3600.0
# [s] The longest battery and hybrid multirotor flights last a few hours; a day-long log is several
# flights (the return simulator resamples the flight at 0.2 s: 432 000 steps a day).
MAX_DURATION_S = 86_400.0
# Isolated glitches are dropped: runs of at most this many rows (a height glitch in a mapped CSV
# without v_up spreads over 3 rows through the derived v_up) ...
MAX_IMPLAUSIBLE_RUN = 3
# ... and at most this share of the rows, or this many whatever the length (as assemble's reorder rule).
MAX_IMPLAUSIBLE_SHARE = 0.01
MIN_IMPLAUSIBLE_ALLOWED = 10

_UNITS = {"t": "s", "height": "m"}


def _runs_ok(bad: np.ndarray) -> bool:
    """True when the True runs of ``bad`` are at most MAX_IMPLAUSIBLE_RUN long."""
    edges = np.diff(np.concatenate(([0], bad.view(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return bool(np.all(stops - starts <= MAX_IMPLAUSIBLE_RUN))


def time_glitches(t: np.ndarray) -> np.ndarray:
    """Rows whose time is out of range, or more than MAX_GAP_S from the median of their neighbours."""
    bad = np.abs(t) > MAX_ABS_TIME_S
    half = MAX_IMPLAUSIBLE_RUN
    if t.size >= half + 1:
        ref = np.where(bad, np.nan, t)
        padded = np.pad(ref, half, mode="reflect")
        windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1)
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN window: its rows are bad anyway
            median = np.nanmedian(windows, axis=1) if np.isnan(ref).any() else np.median(windows, axis=1)
            bad |= ~(np.abs(t - median) <= MAX_GAP_S)
    return bad


def plausible_rows(name: str, values: dict[str, np.ndarray], lines: np.ndarray, columns: dict[str, str],
                   notes: list[str]) -> np.ndarray:
    """The rows to keep (bool mask) after the limits of the module docstring; raises ParseError.

    ``values``: role -> array in SI (``t`` [s], ``v_north``/``v_east``/``v_up`` [m/s], ``height``
    [m]), all finite; ``columns``: role -> the header label to name (roles without one are named by
    their role). Appends the glitch warning to ``notes``.
    """
    reasons: list[tuple[np.ndarray, str, str]] = []  # (bad rows, role, the limit in words)
    for role in ("v_north", "v_east", "v_up"):
        reasons.append((np.abs(values[role]) > MAX_SPEED_MS, role, f"|speed| <= {number(MAX_SPEED_MS)} m/s"))
    horizontal = np.hypot(values["v_north"], values["v_east"])
    reasons.append((horizontal > MAX_SPEED_MS, "v_north", f"horizontal speed <= {number(MAX_SPEED_MS)} m/s"))
    reasons.append((np.abs(values["height"]) > MAX_HEIGHT_M, "height", f"|height| <= {number(MAX_HEIGHT_M)} m"))
    reasons.append((time_glitches(values["t"]), "t",
                    f"a time within {number(MAX_GAP_S)} s of its neighbours' and |t| <= {number(MAX_ABS_TIME_S)} s"))
    bad = np.zeros(lines.size, dtype=bool)
    for mask, _, _ in reasons:
        bad |= mask
    if not bad.any():
        return ~bad
    k = int(np.flatnonzero(bad)[0])
    mask, role, limit = next(r for r in reasons if r[0][k])
    value = horizontal[k] if limit.startswith("horizontal") else values[role][k]
    label = columns.get(role, role)
    unit = _UNITS.get(role, "m/s")
    what = f"{'the horizontal speed' if limit.startswith('horizontal') else label} is {number(value)} {unit}"
    count = int(np.count_nonzero(bad))
    allowed = max(MIN_IMPLAUSIBLE_ALLOWED, int(MAX_IMPLAUSIBLE_SHARE * lines.size))
    if count <= allowed and _runs_ok(bad) and count < lines.size - 1:
        notes.append(f"{count} row(s) with values no multirotor can reach dropped as isolated glitches (first "
                        f"on line {int(lines[k])}: {what}, beyond {limit})")
        return ~bad
    raise ParseError(name, f"{what} (in SI units), beyond what any multirotor can do ({limit}); {count} row(s) "
                     f"break the limits, too many or too close together to be isolated glitches",
                     line=int(lines[k]), column=columns.get(role))


def check_span(name: str, t: np.ndarray, lines: np.ndarray, time_column: str | None) -> None:
    """Refuse a step between rows longer than MAX_GAP_S and a log longer than MAX_DURATION_S (``t`` sorted) [s]."""
    if t.size < 2:
        return
    steps = np.diff(t)
    k = int(np.argmax(steps))
    if steps[k] > MAX_GAP_S:
        raise ParseError(name, f"the time jumps by {_span(steps[k])} from the line before (more than "
                         f"{number(MAX_GAP_S)} s without a row): two flights in one file, or a clock that jumped? "
                         f"Split the file there", line=int(lines[k + 1]), column=time_column)
    duration = float(t[-1] - t[0])
    if duration > MAX_DURATION_S:
        last = int(np.searchsorted(t, t[0] + MAX_DURATION_S, side="right"))
        raise ParseError(name, f"the log lasts {_span(duration)}, more than the {number(MAX_DURATION_S / 3600)} h "
                         f"any multirotor flies: several flights in one file? Split it",
                         line=int(lines[min(last, t.size - 1)]), column=time_column)


def _span(seconds: float) -> str:
    """A duration in words: '2.5 h', '31.0 years'."""
    if seconds >= 2 * 365.25 * 86400:
        return f"{seconds / (365.25 * 86400):.1f} years"
    if seconds >= 2 * 86400:
        return f"{seconds / 86400:.1f} days"
    return f"{seconds / 3600:.1f} h" if seconds >= 3600 else f"{number(seconds)} s"


def clean_speeds(label: str, north: np.ndarray, east: np.ndarray,
                 notes: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Airflow or wind (north, east) [m/s] with samples beyond MAX_SPEED_MS per axis set to NaN (counted)."""
    with np.errstate(invalid="ignore"):
        bad = (np.abs(north) > MAX_SPEED_MS) | (np.abs(east) > MAX_SPEED_MS)
    n = int(np.count_nonzero(bad))
    if n:
        notes.append(f"{label}: {n} sample(s) beyond {number(MAX_SPEED_MS)} m/s set invalid")
        north, east = np.where(bad, np.nan, north), np.where(bad, np.nan, east)
    return north, east
