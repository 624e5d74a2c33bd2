"""Airflow without an anemometer: the air velocity from the drone's tilt (DESIGN §3.4).

A multirotor in quasi-steady flight tilts its thrust to balance the drag of its own air
velocity u = v − w. Per sample, from pitch θ, roll φ and yaw ψ (DJI conventions: pitch
negative nose down, roll positive right side down, yaw clockwise from north):

* the thrust axis projected on the horizontal, per unit of its vertical part:
  τ = (−sin θ cos φ, sin φ) / (cos θ cos φ) in the body's (forward, right), turned by ψ
  into (north, east) — the horizontal specific force of the thrust is g·τ;
* the drag vector q = τ − R(ψ)·δ − (dv/dt)/g: the tilt minus a body-frame offset δ
  (payload, centre of gravity, sensor mounting) minus the part spent on accelerating;
* the air velocity along it, u = (c1 + c2·|q|)·q (rotor drag is close to linear in the
  air speed, body drag quadratic).

:func:`fit_attitude` fits c1, c2, δ and the wind against GNSS ground velocity on a time
span: v = w(t) + u(q), with w(t) slowly varying (linear between nodes every ``wind_step_s``
seconds). Attitude and velocity are both smoothed over :data:`SMOOTH_S` first (the same
low-pass, so they stay aligned): the tilt jitters at the control rate and attenuates the
fitted slope otherwise. The fit is linear least squares in (c1, c2, c1·δ, wind nodes). At a
hover v ≈ 0 and w = −u fits for any scale: the scale is identified only when the log
manoeuvres enough (relative standard error of c1 below :data:`MAX_REL_SE`); otherwise the
airframe's prior slope is used when one is known (``AIRFRAME_PRIORS``, learned on flights
with an anemometer and saying so), else the fit is refused with the reason. The virtual
airflow is a = −u, the quantity an anemometer reads, so the rest of Homewind uses it as is.
Units: SI; angles in degrees in the Flight, radians inside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homewind.core import airframe
from homewind.flight import AirflowMeta, Flight

G = 9.80665  # [m/s²] standard gravity
SMOOTH_S = 2.0  # [s] low-pass of attitude and velocity before the fit (window of a moving mean)
ACCEL_WINDOW_S = 2.0  # [s] central difference of the smoothed velocity for dv/dt
WIND_STEP_S = 180.0  # [s] spacing of the wind nodes: the CMU flights fit best with 180 s (60 s: worse)
MIN_HEIGHT_M = 2.0  # [m] below this the drone is on or near the ground: no tilt law there
MAX_REL_SE = 0.2  # the scale c1 counts as identified when its standard error is below 20 % of it
# [m/s] below this RMS of the ground velocity about the slowly varying wind the log is a hover:
# the speed of the drone's own manoeuvres is what separates the tilt scale from the wind
MIN_MANOEUVRE_MS = 0.5
# the body offset is fitted only when the headings spread: |mean of the heading's unit vectors| below
# this (0.9 ≈ a ±25° spread); above it the offset and the wind cannot be told apart
MAX_HEADING_CONCENTRATION = 0.9
MIN_SAMPLES = 40  # airborne grid points needed for a fit (40 s)
MAX_TILT_DEG = 45.0  # a tilt beyond this is not quasi-steady flight (and a corrupt attitude column)
MIN_WINDOW_SHARE = 0.5  # a grid point needs this share of usable samples in its smoothing windows
GRID_S = 1.0  # [s] the fit's time grid: two points per smoothing window keep what the low-pass leaves

# Prior slopes c1 [m/s per unit tilt] by airframe, for logs that only hover. Learned by
# bench/bench_attitude.py: the median c1 of the GNSS fits of the 39 CMU Matrice 100 flights whose
# scale is identified (IQR 39–52; the anemometers only validate them). The slope depends on mass
# and payload too (the CMU flights carry 0–500 g), so it is a prior, not a constant of nature.
AIRFRAME_PRIORS: dict[str, float] = {"Matrice 100": 43.2}


@dataclass(frozen=True)
class AttitudeFit:
    """The tilt law of one flight: u = (c1 + c2·|q|)·q, q = τ − R(ψ)·δ − (dv/dt)/g.

    ``c1`` [m/s], ``c2`` [m/s], ``offset_forward``/``offset_right`` δ [unit tilt, body frame];
    ``r2`` of the speed |u| against |v − w| on the fitted samples, ``rms_m_s`` the residual of
    the velocity fit [m/s] (also the noise of the virtual sensor); ``scale`` "fitted" or
    "prior (<airframe>)"; ``samples`` used (grid points); ``rel_se`` the relative standard error of c1;
    ``offset_fitted`` False when the log keeps one heading (δ is then 0: it cannot be told from the wind).
    """

    c1: float
    c2: float
    offset_forward: float
    offset_right: float
    r2: float
    rms_m_s: float
    scale: str
    samples: int
    rel_se: float
    offset_fitted: bool = True

    def to_dict(self) -> dict:
        return {"c1": self.c1, "c2": self.c2, "offset_forward": self.offset_forward,
                "offset_right": self.offset_right, "offset_fitted": self.offset_fitted, "r2": self.r2,
                "rms_m_s": self.rms_m_s, "scale": self.scale, "samples": self.samples, "rel_se": self.rel_se}


class AttitudeUnfit(ValueError):
    """The tilt law cannot be fitted on this log; the message says why (shown to the user)."""


def window_index(t: np.ndarray, at: np.ndarray, window_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices (first, past-last) of the samples of ``t`` within ``window_s`` [s] centred on each of ``at``."""
    return np.searchsorted(t, at - window_s / 2), np.searchsorted(t, at + window_s / 2, side="right")


def moving_mean(t: np.ndarray, x: np.ndarray, window_s: float, at: np.ndarray | None = None,
                index: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Centred moving mean of ``x`` (finite values) over ``window_s`` [s] of time, at the times ``at``
    (default: every sample), on an irregular ``t``; ``index`` reuses :func:`window_index`."""
    at = t if at is None else at
    i0, i1 = window_index(t, at, window_s) if index is None else index
    c = np.concatenate(([0.0], np.cumsum(x)))
    return (c[i1] - c[i0]) / np.maximum(i1 - i0, 1)


def tilt_body(pitch_deg: np.ndarray, roll_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """τ in the body frame (forward, right) [unit tilt]: the horizontal thrust direction per unit of its vertical part."""
    th, ph = np.deg2rad(pitch_deg), np.deg2rad(roll_deg)
    cz = np.cos(th) * np.cos(ph)
    return -np.sin(th) * np.cos(ph) / cz, np.sin(ph) / cz


def _usable(flight: Flight) -> np.ndarray:
    """Samples with a finite, plausible attitude and velocity, airborne."""
    if flight.pitch is None or flight.roll is None:
        return np.zeros(flight.samples, dtype=bool)
    ok = np.isfinite(flight.pitch) & np.isfinite(flight.roll) & np.isfinite(flight.yaw)
    ok &= np.isfinite(flight.v_north) & np.isfinite(flight.v_east) & np.isfinite(flight.height)
    ok &= (np.abs(np.nan_to_num(flight.pitch)) < MAX_TILT_DEG) & (np.abs(np.nan_to_num(flight.roll)) < MAX_TILT_DEG)
    return ok & (np.nan_to_num(flight.height) > MIN_HEIGHT_M)


def _signals(flight: Flight) -> dict:
    """The smoothed tilt (body frame), heading, velocity and acceleration on a grid of GRID_S [s].

    The low-passed signals carry nothing faster than the smoothing window, so the fit and the
    virtual sensor work on a coarser grid (a tenth of the work on a 10 Hz log) and the airflow
    is interpolated back to the samples. The means are over the usable samples of each window
    (:func:`_usable`); a grid point is usable when at least MIN_WINDOW_SHARE of its windows' samples are.
    """
    t = flight.t
    ok = _usable(flight)
    grid = np.arange(t[0], t[-1] + 1e-9, GRID_S) if t[-1] > t[0] else t[:1]
    # means over the usable samples of each window only; a grid point needs half of its window usable
    fill = lambda x: np.where(ok, x, 0.0) if x is not None else np.zeros(t.size)  # noqa: E731
    pitch, roll, yaw = fill(flight.pitch), fill(flight.roll), np.deg2rad(fill(flight.yaw))
    half = ACCEL_WINDOW_S / 2
    index = {0: window_index(t, grid, SMOOTH_S), 1: window_index(t, grid + half, SMOOTH_S),
             -1: window_index(t, grid - half, SMOOTH_S)}
    okf = ok.astype(float)
    vn0, ve0 = np.nan_to_num(flight.v_north), np.nan_to_num(flight.v_east)
    # every signal's running sum, one row each of a (7, samples + 1) array (contiguous rows: a
    # quarter of the time of one cumsum down the columns of a (samples, 7) stack); the moving
    # means are then differences of two columns, weighted by the share of usable samples
    signals = (okf, np.cos(yaw) * okf, np.sin(yaw) * okf, pitch * okf, roll * okf, vn0 * okf, ve0 * okf)
    csum = np.zeros((len(signals), t.size + 1))
    for row, x in zip(csum, signals, strict=True):
        np.cumsum(x, out=row[1:])

    def means(shift: int) -> np.ndarray:
        i0, i1 = index[shift]
        total = (csum[:, i1] - csum[:, i0]).T
        return total / np.maximum(total[:, :1], 1e-12)  # column 0 counts the usable samples

    def shares(shift: int) -> np.ndarray:
        i0, i1 = index[shift]
        return (csum[0, i1] - csum[0, i0]) / np.maximum(i1 - i0, 1)

    m0, mp, mm = means(0), means(1), means(-1)
    cy, sy = m0[:, 1], m0[:, 2]
    norm = np.hypot(cy, sy)
    safe = np.where(norm > 0, norm, 1.0)
    cy, sy = np.where(norm > 0, cy / safe, 1.0), np.where(norm > 0, sy / safe, 0.0)
    f_b, r_b = tilt_body(m0[:, 3], m0[:, 4])
    acc = [(mp[:, c] - mm[:, c]) / ACCEL_WINDOW_S for c in (5, 6)]
    share = {k: shares(k) for k in index}
    usable = (share[0] >= MIN_WINDOW_SHARE) & (share[1] >= MIN_WINDOW_SHARE) & (share[-1] >= MIN_WINDOW_SHARE)
    return {"t": grid, "ok": usable, "cy": cy, "sy": sy, "f": f_b, "r": r_b, "vn": m0[:, 5], "ve": m0[:, 6],
            "an": acc[0], "ae": acc[1], "sample_ok": ok}


def _design(s: dict, sel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Tilt-law columns (north rows, east rows) for (c1, c2, c1·δ_forward, c1·δ_right) and q (north, east)."""
    cy, sy = s["cy"][sel], s["sy"][sel]
    tn = s["f"][sel] * cy - s["r"][sel] * sy
    te = s["f"][sel] * sy + s["r"][sel] * cy
    qn, qe = tn - s["an"][sel] / G, te - s["ae"][sel] / G
    qm = np.hypot(qn, qe)
    # −R(ψ)·δ: north = −(δf cos ψ − δr sin ψ), east = −(δf sin ψ + δr cos ψ)
    a_n = np.column_stack([qn, qm * qn, -cy, sy])
    a_e = np.column_stack([qe, qm * qe, -sy, -cy])
    return a_n, a_e, qn, qe


def _wind_basis(t: np.ndarray, step: float) -> np.ndarray:
    """Linear-interpolation (hat) basis of the wind nodes every ``step`` [s] over ``t``."""
    n_nodes = max(2, int(np.ceil((t[-1] - t[0]) / step)) + 1)
    nodes = np.linspace(t[0], t[0] + step * (n_nodes - 1), n_nodes)
    return np.maximum(0.0, 1.0 - np.abs((t[:, None] - nodes[None, :]) / step))


def fit_attitude(flight: Flight, *, until_s: float | None = None, prior: float | None = None,
                 airframe: str | None = None, signals: dict | None = None) -> AttitudeFit:
    """Fit the tilt law on the samples up to ``until_s`` [s] (None = the whole log); see the module docstring.

    ``prior`` [m/s per unit tilt] is the airframe's c1 used when the log cannot identify the
    scale (``airframe`` names it in the result). Raises :class:`AttitudeUnfit` with the reason.
    """
    if flight.pitch is None or flight.roll is None:
        raise AttitudeUnfit("the log has no pitch/roll columns")
    if not flight.has_gnss:
        raise AttitudeUnfit("the tilt law is fitted against GNSS velocity and the log has no GNSS")
    s = _signals(flight) if signals is None else signals
    sel = s["ok"] & (s["t"] <= (np.inf if until_s is None else until_s))
    n = int(np.count_nonzero(sel))
    if n < MIN_SAMPLES:
        raise AttitudeUnfit(f"only {n * GRID_S:.0f} s airborne with attitude (at least {MIN_SAMPLES * GRID_S:.0f} s "
                            "needed)")
    a_n, a_e, qn, qe = _design(s, sel)
    # the body offset rotates with the heading, the wind does not: with one heading they are the
    # same unknown, so the offset is then taken as zero (its columns zeroed: the fit ignores them)
    spread = float(np.hypot(np.mean(s["cy"][sel]), np.mean(s["sy"][sel])))
    offset_known = spread < MAX_HEADING_CONCENTRATION
    if not offset_known:
        a_n[:, 2:] = 0.0
        a_e[:, 2:] = 0.0
    basis = _wind_basis(s["t"][sel], WIND_STEP_S)
    zeros = np.zeros_like(basis)
    y = np.concatenate([s["vn"][sel], s["ve"][sel]])
    a = np.vstack([np.column_stack([a_n, basis, zeros]), np.column_stack([a_e, zeros, basis])])
    # normal equations: a few thousand rows, 4 + 2·nodes columns of similar scale (float64 is plenty)
    inv = np.linalg.pinv(a.T @ a)
    sol = inv @ (a.T @ y)
    res = y - a @ sol
    dof = max(1, y.size - sol.size)
    cov = (res @ res / dof) * inv
    c1 = float(sol[0])
    rel_se = float(np.sqrt(max(cov[0, 0], 0.0)) / abs(c1)) if c1 != 0 else float("inf")
    scale = "fitted"
    # how much the ground velocity moves beyond what a slowly varying wind explains: without that,
    # w = −c1·q fits for any c1 (even exactly, on perfect data, where the standard error says nothing)
    gram = np.linalg.pinv(basis.T @ basis)  # the wind-only fit, each axis on its own
    half_n = basis.shape[0]
    rest = np.concatenate([y[:half_n] - basis @ (gram @ (basis.T @ y[:half_n])),
                           y[half_n:] - basis @ (gram @ (basis.T @ y[half_n:]))])
    moving = float(np.sqrt(np.mean(rest**2)))
    if not (c1 > 0 and rel_se < MAX_REL_SE and moving >= MIN_MANOEUVRE_MS):
        if prior is None:
            why = ("the log hovers too much to tell the tilt scale from the wind" if c1 > 0 or moving < MIN_MANOEUVRE_MS
                   else "the tilt does not follow the air velocity the GNSS implies")
            raise AttitudeUnfit(f"{why} (slope {c1:.1f} m/s, relative error {rel_se:.0%}), and no airframe prior "
                                "is known for this aircraft")
        # the scale from the prior; the quadratic term dropped, the offset and the wind refitted
        scale = f"prior ({airframe})" if airframe else "prior"
        y2 = y - prior * np.concatenate([qn, qe])
        a2 = np.vstack([np.column_stack([a_n[:, 2:], basis, zeros]), np.column_stack([a_e[:, 2:], zeros, basis])])
        sol2 = np.linalg.pinv(a2.T @ a2) @ (a2.T @ y2)
        res = y2 - a2 @ sol2
        sol = np.concatenate([[prior, 0.0], sol2])  # the offset columns already hold c1·δ
        c1 = prior
    c2 = float(sol[1])
    d_f, d_r = float(sol[2] / c1), float(sol[3] / c1)
    u_n, u_e = a_n @ sol[:4], a_e @ sol[:4]
    w_n, w_e = basis @ sol[4:4 + basis.shape[1]], basis @ sol[4 + basis.shape[1]:]
    speed_air = np.hypot(s["vn"][sel] - w_n, s["ve"][sel] - w_e)
    speed_fit = np.hypot(u_n, u_e)
    ss = float(np.sum((speed_air - speed_air.mean()) ** 2))
    r2 = 1.0 - float(np.sum((speed_air - speed_fit) ** 2)) / ss if ss > 0 else float("nan")
    return AttitudeFit(c1, c2, d_f, d_r, r2, float(np.sqrt(res @ res / y.size)), scale, n, rel_se, offset_known)


def air_velocity(flight: Flight, fit: AttitudeFit, signals: dict | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """u (north, east) [m/s] of every sample from the tilt law, and its validity (airborne, attitude usable).

    Computed on the fit's grid and interpolated to the samples (the law's input is low-passed).
    """
    s = _signals(flight) if signals is None else signals
    every = np.ones(s["t"].size, dtype=bool)
    a_n, a_e, _, _ = _design(s, every)
    coef = np.array([fit.c1, fit.c2, fit.c1 * fit.offset_forward, fit.c1 * fit.offset_right])
    g = s["t"]
    u_n, u_e = np.interp(flight.t, g, a_n @ coef), np.interp(flight.t, g, a_e @ coef)
    # a sample is valid when it is usable itself and both grid points around it are (the
    # interpolated 0/1 flag is 1 only between two usable points)
    ok = s["sample_ok"] & (np.interp(flight.t, g, s["ok"].astype(float)) > 1.0 - 1e-9)
    return u_n, u_e, ok


def with_attitude_airflow(flight: Flight) -> tuple[Flight, str | None]:
    """The flight with the virtual airflow a = −u from its attitude, or unchanged with the reason why not.

    Only for a flight without anemometer airflow; the fit uses the whole log (a calibration of
    the virtual sensor, as a factory calibration would be; the rescue still fits its own k on
    the forward phase). The airframe prior applies when the export names a known aircraft.
    Returns (flight, None) when the airflow was attached, (flight, reason) otherwise.
    """
    if flight.has_airflow:
        return flight, None
    if not flight.has_attitude:
        return flight, ("the log has no usable attitude (pitch/roll absent, empty or all zero: its warnings say "
                        "which)")
    known = airframe.lookup(flight.aircraft)  # "M100", "DJI Matrice 100"...: the airframe table's matching
    prior = AIRFRAME_PRIORS.get(known.model) if known is not None else None
    signals = _signals(flight)
    try:
        fit = fit_attitude(flight, prior=prior, airframe=flight.aircraft, signals=signals)
    except AttitudeUnfit as exc:
        return flight, str(exc)
    u_n, u_e, ok = air_velocity(flight, fit, signals)
    a_n = np.where(ok, -u_n, np.nan)
    a_e = np.where(ok, -u_e, np.nan)
    n_ok = int(np.count_nonzero(ok))
    meta = AirflowMeta(source="attitude", samples_valid=n_ok, samples_invalid=flight.samples - n_ok, lag_s=0.0,
                       lag_score=float("nan"), aligned_by="attitude", kind="attitude", fit=fit.to_dict())
    return flight.replace(airflow_north=a_n, airflow_east=a_e, airflow_valid=ok, airflow_meta=meta), None


def compare_winds(flight: Flight, k: float, window_s: float = 30.0) -> dict | None:
    """The attitude wind against the anemometer wind v + k·a on ``window_s`` means (DESIGN §3.4 validation).

    {"rms_diff_m_s", "corr_north", "corr_east", "windows", "fit"}, or None when the flight has no
    anemometer or the tilt law cannot be fitted (the fit's reason is then under "reason").
    """
    if not flight.has_airflow or flight.airflow_from_attitude:
        return None
    bare = flight.without_airflow()
    virtual, reason = with_attitude_airflow(bare)
    if reason is not None:
        return {"reason": reason}
    m = virtual.airflow_valid & flight.airflow_valid
    if np.count_nonzero(m) < MIN_SAMPLES:
        return {"reason": "too few samples with both airflows"}
    w_att = (flight.v_north - (-virtual.airflow_north), flight.v_east - (-virtual.airflow_east))
    w_ane = (flight.v_north + k * flight.airflow_north, flight.v_east + k * flight.airflow_east)
    t = flight.t[m]
    idx = np.floor((t - t[0]) / window_s).astype(int)
    counts = np.bincount(idx)
    keep = counts > 0
    means = [np.bincount(idx, weights=x[m])[keep] / counts[keep] for x in (*w_att, *w_ane)]
    full = counts[keep] >= max(3, 0.5 * np.median(counts[keep]))  # drop windows cut short by gaps
    means = [x[full] for x in means]
    if means[0].size < 2:
        return {"reason": f"the log spans fewer than two {window_s:g} s windows with both airflows"}
    d2 = (means[0] - means[2]) ** 2 + (means[1] - means[3]) ** 2
    corr = [float(np.corrcoef(a, b)[0, 1]) if np.std(a) > 0 and np.std(b) > 0 else float("nan")
            for a, b in ((means[0], means[2]), (means[1], means[3]))]
    return {"rms_diff_m_s": float(np.sqrt(np.mean(d2))), "corr_north": corr[0], "corr_east": corr[1],
            "windows": int(means[0].size), "fit": virtual.airflow_meta.fit}
