"""GNSS loss at t0 and the forward phase resampled to the return step (DESIGN §4).

The forward phase runs from the takeoff point (first GNSS fix, or sample 0) to the loss
time t0. It is resampled onto a grid of step ``dt`` [s] starting at the takeoff sample;
t0 is snapped to the nearest grid point (at most dt/2 away, reported as ``time_s``).

Why the velocities are resampled as step means: dead reckoning is a left Riemann sum,
so the dead-reckoned position P(t) is exactly piecewise linear between samples. The
resampled velocity of step j is (P(t_j+1) − P(t_j))/dt, the exact mean of the logged
piecewise-constant velocity over the step, so Σ v_j·dt = P(t0) − P(takeoff) exactly and
a perfect replay returns to the takeoff point to rounding, whatever the log's rate, gaps
or jitter. Airflow gets the same treatment (step means of the sample-and-hold signal,
invalid samples filled by linear interpolation first), so the forward wind v + k·a of a
step pairs the velocity and the airflow of the same interval.

Units: seconds, metres, m/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homewind.core import budget
from homewind.core.forward import dead_reckon_from_origin, gnss_track, origin_index, reconstruct
from homewind.errors import RequestError
from homewind.flight import Flight

# [s] the longest forward phase the engine will cut: 24 h of flight (no multirotor flies a day; a
# longer span is a time column in the wrong unit or with a jump, and would take gigabytes of steps)
MAX_FORWARD_S = 24 * 3600.0


@dataclass(frozen=True)
class ForwardRecord:
    """What the drone recorded up to the GNSS loss, on the return step grid.

    ``t`` (N+1,) [s, flight time] grid points; ``north``, ``east``, ``up`` (N+1,) [m]
    dead-reckoned position and height at the grid points; ``v_north``, ``v_east``,
    ``v_up`` (N,) [m/s] step-mean velocities; ``a_north``, ``a_east`` (N,) [m/s]
    airflow a = w − v, step means (zeros when ``has_airflow`` is False);
    ``w_north``, ``w_east`` (N,) [m/s] forward wind estimate v + k·a (zeros without
    airflow); ``k`` calibration used; ``believed`` = P̂0 (north, east) [m];
    ``true_start`` [m] the start of the simulated return (GNSS at t0 for truth
    ``gnss``, else P̂0); ``distance_m`` = |true_start|; ``forward_drift_m`` =
    |true_start − P̂0|; ``index`` = last flight sample at or before t0; ``gnss_start`` [m]
    the GNSS position at t0 whatever the truth (None without GNSS), the last fix a
    ``belief_start = "gnss"`` drone knows.
    """

    dt: float
    t: np.ndarray
    north: np.ndarray
    east: np.ndarray
    up: np.ndarray
    v_north: np.ndarray
    v_east: np.ndarray
    v_up: np.ndarray
    a_north: np.ndarray
    a_east: np.ndarray
    w_north: np.ndarray
    w_east: np.ndarray
    has_airflow: bool
    has_gnss: bool
    k: float
    time_s: float
    index: int
    believed: tuple[float, float]
    true_start: tuple[float, float]
    truth: str
    gnss_start: tuple[float, float] | None = None

    @property
    def steps(self) -> int:
        """Number of forward steps N."""
        return int(self.v_north.size)

    @property
    def distance_m(self) -> float:
        """Distance from home at t0 [m] (of the true start)."""
        return float(np.hypot(*self.true_start))

    @property
    def believed_distance_m(self) -> float:
        """|P̂0| [m], what the drone believes its distance from home is."""
        return float(np.hypot(*self.believed))

    @property
    def forward_drift_m(self) -> float:
        """|true start − P̂0| [m]: the dead-reckoning drift that enters every landing error."""
        return float(np.hypot(self.true_start[0] - self.believed[0], self.true_start[1] - self.believed[1]))


def default_loss_time(flight: Flight) -> float:
    """Default GNSS loss time [s]: the moment of greatest distance from home (``forward.reconstruct``)."""
    return float(reconstruct(flight).default_loss_time_s)


NEVER_LEFT_M = 1.0  # [m] a log whose track stays this close to takeoff never left home (GNSS noise ~1 m)


def _step_means(grid: np.ndarray, t: np.ndarray, values: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """Step means over the grid of a signal held constant from each sample to the next (left Riemann).

    Invalid samples are first filled by linear interpolation between valid ones (edges held).
    """
    x = np.asarray(values, dtype=np.float64)
    ok = np.isfinite(x) if valid is None else (valid & np.isfinite(x))
    if not ok.all():
        x = np.interp(t, t[ok], x[ok])
    integral = np.concatenate(([0.0], np.cumsum(x[:-1] * np.diff(t))))
    return np.diff(np.interp(grid, t, integral)) / np.diff(grid)


def forward_record(
    flight: Flight,
    *,
    loss_time_s: float | None = None,
    dt_s: float = 0.2,
    k: float = 1.0,
    truth: str = "gnss",
    tracks: tuple | None = None,
    by_default: bool = False,
) -> ForwardRecord:
    """Cut GNSS at ``loss_time_s`` [s] (None = greatest distance) and resample to ``dt_s`` [s].

    ``k`` is the airflow calibration used for the forward wind estimate. ``truth`` is
    ``"gnss"`` or ``"reconstructed"``; ``"gnss"`` on a log without GNSS falls back to
    ``"reconstructed"`` (see ``ForwardRecord.truth``). ``tracks`` = (dead-reckoned north,
    east, GNSS track or None) of the whole flight, when the caller has them already
    (``core.facts``), else they are computed. Raises ``RequestError`` with
    ``field="loss_time_s"`` when t0 leaves less than one step of forward phase or lies
    beyond the log. ``by_default``: ``loss_time_s`` is the default rule's (the caller resolved it), so a
    log that never leaves home is said to be one, not blamed on a loss time the user never gave.
    """
    if flight.samples < 2:
        raise RequestError("the flight has fewer than 2 samples", field="loss_time_s")
    i0 = origin_index(flight) or 0
    t_start = float(flight.t[i0])
    t0 = default_loss_time(flight) if loss_time_s is None else float(loss_time_s)
    if not np.isfinite(t0) or t0 > float(flight.t[-1]) + 1e-9:
        raise RequestError(
            f"loss time {t0} s is outside the log (0 to {float(flight.t[-1]):.1f} s)", field="loss_time_s"
        )
    span = t0 - t_start
    if not span <= MAX_FORWARD_S:
        raise RequestError(
            f"the forward phase would last {span:.3g} s (takeoff at {t_start:.3g} s, loss at {t0:.3g} s); at most "
            f"{MAX_FORWARD_S / 3600:g} h: check the log's time column (a jump or a wrong unit)", field="loss_time_s")
    n = int(round(span / dt_s))
    budget.check_steps(n, f"the forward phase ({span:.6g} s) at dt_s {dt_s:g} s")
    if n < 1 and (loss_time_s is None or by_default):  # the default rule found no moment worth a return
        far = reconstruct(flight).max_distance_m  # the default rule's own distance (an error path: cheap enough)
        if far < NEVER_LEFT_M:
            raise RequestError(f"the drone is never more than {far:.1f} m from its takeoff point in this log: "
                               "there is no way home to fly")
        raise RequestError(f"the drone is farthest from home ({far:.1f} m) {span:.2f} s after takeoff, less than "
                           f"one return step ({dt_s:g} s): GNSS is lost there by default, which leaves no forward "
                           "phase to fly back; give another loss time")
    if n < 1:
        raise RequestError(
            f"loss time {t0} s leaves no forward phase after takeoff at {t_start:.1f} s", field="loss_time_s"
        )
    grid = t_start + dt_s * np.arange(n + 1)
    if grid[-1] > flight.t[-1]:  # snapping rounded past the last sample: drop one step
        n -= 1
        if n < 1:
            raise RequestError("loss time leaves no forward phase", field="loss_time_s")
        grid = grid[:-1]
    if tracks is None:
        tracks = (*dead_reckon_from_origin(flight), gnss_track(flight))
    dr_n, dr_e, track = tracks
    north = np.interp(grid, flight.t, dr_n)
    east = np.interp(grid, flight.t, dr_e)
    up = np.interp(grid, flight.t, flight.height)
    v_n, v_e, v_u = np.diff(north) / dt_s, np.diff(east) / dt_s, np.diff(up) / dt_s
    if not (np.isfinite(north).all() and np.isfinite(east).all() and np.isfinite(up).all()):
        raise RequestError("the logged velocities or heights give a position that is not finite before the loss: "
                           "check the speed and height columns (a wrong unit or corrupt values)", field="loss_time_s")
    has_air = flight.has_airflow and int(np.count_nonzero(flight.airflow_valid)) >= 2
    if has_air:
        a_n = _step_means(grid, flight.t, flight.airflow_north, flight.airflow_valid)
        a_e = _step_means(grid, flight.t, flight.airflow_east, flight.airflow_valid)
        w_n, w_e = v_n + k * a_n, v_e + k * a_e
    else:
        a_n = a_e = w_n = w_e = np.zeros(n)
    believed = (float(north[-1]), float(east[-1]))
    has_gnss = track is not None
    gnss_start = None
    if has_gnss:
        ok = np.isfinite(track[0]) & np.isfinite(track[1])
        gnss_start = (
            float(np.interp(grid[-1], flight.t[ok], track[0][ok])),
            float(np.interp(grid[-1], flight.t[ok], track[1][ok])),
        )
    if truth == "gnss" and has_gnss:
        true_start = gnss_start
    else:
        truth = "reconstructed"
        true_start = believed
    index = int(np.searchsorted(flight.t, grid[-1] + 1e-9, side="right") - 1)
    return ForwardRecord(
        dt=float(dt_s), t=grid, north=north, east=east, up=up, v_north=v_n, v_east=v_e, v_up=v_u,
        a_north=a_n, a_east=a_e, w_north=w_n, w_east=w_e, has_airflow=has_air, has_gnss=has_gnss,
        k=float(k), time_s=float(grid[-1]), index=index, believed=believed, true_start=true_start,
        truth=truth, gnss_start=gnss_start,
    )


def forward_slice(flight: Flight, time_s: float) -> Flight:
    """The flight's samples up to ``time_s`` [s] (what the drone knows at the loss)."""
    stop = int(np.searchsorted(flight.t, time_s + 1e-9, side="right"))
    return flight.slice(0, max(stop, 2))
